#include "model/kinematics.h"

namespace avs {

void ForwardKinematics(const Head& head, const Eigen::VectorXd& q, const Eigen::VectorXd* errors,
                       KinematicsData* data) {
  for (int i = 0; i < head.num_links(); ++i) {
    const DhParameters p = head.LinkParameters(i, q, errors);
    data->params[i] = p;
    const int parent = head.links()[i].parent;
    const double ct = std::cos(p.theta), st = std::sin(p.theta);
    const double ca = std::cos(p.alpha), sa = std::sin(p.alpha);
    data->cos_alpha[i] = ca;
    data->sin_alpha[i] = sa;
    Eigen::Isometry3d a;
    a.matrix() << ct, -st * ca, st * sa, p.r * ct,  //
        st, ct * ca, -ct * sa, p.r * st,            //
        0, sa, ca, p.d,                             //
        0, 0, 0, 1;
    data->base_from_link[i] = parent < 0 ? a : data->base_from_link[parent] * a;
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

WuMatrices ComputeWuMatrices(const Head& head, const KinematicsData& data, int camera) {
  WuMatrices wu;
  wu.links = head.chain(camera);
  const int n = static_cast<int>(wu.links.size());
  const int end = head.cameras()[camera].link;
  Matrix6Xd jac(6, head.num_errors());
  ChainErrorJacobian(head, data, wu.links, data.base_from_link[end], jac);
  wu.m1.resize(3, n);
  wu.m2.resize(3, n);
  wu.m3.resize(3, n);
  wu.m4.resize(3, n);
  for (int j = 0; j < n; ++j) {
    const int k = 4 * wu.links[j];
    wu.m1.col(j) = jac.block<3, 1>(0, k + kTheta);
    wu.m2.col(j) = jac.block<3, 1>(0, k + kD);
    wu.m3.col(j) = jac.block<3, 1>(0, k + kR);
    wu.m4.col(j) = jac.block<3, 1>(0, k + kAlpha);
  }
  return wu;
}

Vector6d EndLinkError(const WuMatrices& wu, const Eigen::VectorXd& errors) {
  Vector6d e = Vector6d::Zero();
  for (size_t j = 0; j < wu.links.size(); ++j) {
    const int k = 4 * wu.links[j];
    const double dth = errors[k + kTheta], dd = errors[k + kD], dr = errors[k + kR],
                 dal = errors[k + kAlpha];
    e.head<3>() += wu.m1.col(j) * dth + wu.m2.col(j) * dd + wu.m3.col(j) * dr + wu.m4.col(j) * dal;
    e.tail<3>() += wu.m2.col(j) * dth + wu.m3.col(j) * dal;
  }
  return e;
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
