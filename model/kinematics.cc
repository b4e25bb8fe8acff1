#include "model/kinematics.h"

#include <cmath>
#include <cstdint>
#include <cstring>

namespace avs {

namespace {
// Bit for bit the same double (so -0.0 differs from 0.0: their sines do).
bool SameBits(double a, double b) {
  std::uint64_t x, y;
  std::memcpy(&x, &a, sizeof x);
  std::memcpy(&y, &b, sizeof y);
  return x == y;
}
}  // namespace

void ForwardKinematics(const Head& head, const Eigen::VectorXd& q, const Eigen::VectorXd* errors,
                       KinematicsData* data) {
  for (int i = 0; i < head.num_links(); ++i) {
    const DhParameters p = head.LinkParameters(i, q, errors);
    const Link& link = head.links()[i];
    const int parent = link.parent;
    // The nominal angles' cosines are the head's (computed once); any other angle its own.
    double ct, st, ca, sa;
    if (link.joint < 0 && SameBits(p.theta, link.nominal.theta)) {
      ct = head.NominalThetaCosSin(i)[0], st = head.NominalThetaCosSin(i)[1];
    } else {
      ct = std::cos(p.theta), st = std::sin(p.theta);
    }
    if (SameBits(p.alpha, link.nominal.alpha)) {
      ca = head.NominalAlphaCosSin(i)[0], sa = head.NominalAlphaCosSin(i)[1];
    } else {
      ca = std::cos(p.alpha), sa = std::sin(p.alpha);
    }
    Eigen::Isometry3d a;  // eq. 1, with the cosines kept for the Jacobian
    a.matrix() = DhMatrixFromCosSin(ct, st, p.d, p.r, ca, sa);
    SetLinkFrame(data, i, p, ca, sa, parent < 0 ? a : data->base_from_link[parent] * a);
  }
}

Matrix6x4d LinkErrorTwists(const KinematicsData& data, int link, const Eigen::Isometry3d& base_from_end) {
  return LinkErrorJacobian<6>(Eigen::Matrix<double, 6, 6>::Identity(), data, link, base_from_end);
}

void ChainErrorJacobian(const Head& head, const KinematicsData& data, const std::vector<int>& chain,
                        const Eigen::Isometry3d& base_from_end, Eigen::Ref<Matrix6Xd> jacobian) {
  (void)head;
  jacobian.setZero();
  for (int link : chain) jacobian.middleCols<4>(4 * link) = LinkErrorTwists(data, link, base_from_end);
}

void CameraErrorJacobian(const Head& head, const KinematicsData& data, int camera,
                         Eigen::Ref<Matrix6Xd> jacobian) {
  ChainErrorJacobian(head, data, head.chain(camera), BaseFromCamera(head, data, camera), jacobian);
}

Eigen::Matrix4d DifferentialTransform(const Eigen::Isometry3d& base_from_end,
                                      const Vector6d& end_error) {
  // dn = o·δz − a·δy, do = −n·δz + a·δx, da = n·δy − o·δx, dp = n·dx + o·dy + a·dz.
  Eigen::Matrix4d delta = Eigen::Matrix4d::Zero();
  delta.topLeftCorner<3, 3>() = Skew(end_error.tail<3>());
  delta.topRightCorner<3, 1>() = end_error.head<3>();
  return base_from_end.matrix() * delta;
}

Eigen::Matrix4d FirstOrderPose(const Eigen::Isometry3d& base_from_end, const Vector6d& end_error) {
  return base_from_end.matrix() + DifferentialTransform(base_from_end, end_error);
}

}  // namespace avs
