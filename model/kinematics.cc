#include "model/kinematics.h"

namespace avs {

void ForwardKinematics(const Head& head, const Eigen::VectorXd& q, const Eigen::VectorXd* errors,
                       KinematicsData* data) {
  for (int i = 0; i < head.num_links(); ++i) {
    const DhParameters p = head.LinkParameters(i, q, errors);
    const int parent = head.links()[i].parent;
    const double ct = std::cos(p.theta), st = std::sin(p.theta);
    const double ca = std::cos(p.alpha), sa = std::sin(p.alpha);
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
