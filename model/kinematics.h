#pragma once
// Forward kinematics through the head's tree, and Wu's first-order error model (paper
// Section 2.2, eq. 18-20, with the M1..M4 pairing corrected in ERRATA.md).
//
// Frames: base_from_link[i] maps coordinates in link frame i to the base (world) frame 0;
// base_from_camera = base_from_link[camera.link] · A_c. A "twist" is a 6-vector
// (translation d; rotation δ) of a small right-multiplied change T → T·(I + Δ), expressed in
// the frame of T itself (Paul's differential transformation, eq. 5).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "model/head.h"

namespace avs {

using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;

// Mutable buffers for one evaluation (one per thread). Sized from the head once.
struct KinematicsData {
  explicit KinematicsData(const Head& head)
      : base_from_link(head.num_links()), params(head.num_links()), cos_alpha(head.num_links()),
        sin_alpha(head.num_links()) {}
  std::vector<Eigen::Isometry3d> base_from_link;  // frame i in the base frame
  std::vector<DhParameters> params;               // DH parameters in use (joints + errors)
  std::vector<double> cos_alpha, sin_alpha;       // of params[i].alpha, reused by the Jacobian
};

// Records one link's DH parameters and frame (with the cosines the Jacobian reuses). For callers
// that compose a chain themselves (e.g. the identification residual); ForwardKinematics uses it.
inline void SetLinkFrame(KinematicsData* data, int link, const DhParameters& p, double cos_alpha,
                         double sin_alpha, const Eigen::Isometry3d& base_from_link) {
  data->params[link] = p;
  data->cos_alpha[link] = cos_alpha;
  data->sin_alpha[link] = sin_alpha;
  data->base_from_link[link] = base_from_link;
}
inline void SetLinkFrame(KinematicsData* data, int link, const DhParameters& p,
                         const Eigen::Isometry3d& base_from_link) {
  SetLinkFrame(data, link, p, std::cos(p.alpha), std::sin(p.alpha), base_from_link);
}

// Every link frame at joint values q, optionally with link errors added to the DH parameters
// (the exact perturbed kinematics).
void ForwardKinematics(const Head& head, const Eigen::VectorXd& q, const Eigen::VectorXd* errors,
                       KinematicsData* data);

// Frame of `link` in the base frame; the identity for -1 (the base itself: a static camera or target).
inline Eigen::Isometry3d BaseFromLink(const KinematicsData& data, int link) {
  return link < 0 ? Eigen::Isometry3d::Identity() : data.base_from_link[link];
}

// Camera pose in the base frame from computed link frames (eq. 34-35).
inline Eigen::Isometry3d BaseFromCamera(const Head& head, const KinematicsData& data, int camera) {
  const Camera& c = head.cameras()[camera];
  return BaseFromLink(data, c.link) * c.link_from_camera;
}

// The one place where link-parameter changes are carried along a chain. For one link, the
// twist ξ in the frame `base_from_end` per unit of (dθ, dd, dr, dα) of that link is
// ξ = Ad(end_from_link)·δA (DhLocalTwists); with (R, p) = link_from_end (U_{i+1} of eq. 18),
//   translation = Rᵀ·t − Rᵀ[p]×·ω,   rotation = Rᵀ·ω.
// Callers that only need D·ξ for some Rows×6 matrix D (the triangulation's or the projection's
// derivative) get it directly, as D_t·Rᵀ·t + (D_ω·Rᵀ − D_t·Rᵀ[p]×)·ω, without forming ξ.
template <int Rows>
Eigen::Matrix<double, Rows, 4> LinkErrorJacobian(const Eigen::Matrix<double, Rows, 6>& d,
                                                 const KinematicsData& data, int link,
                                                 const Eigen::Isometry3d& base_from_end) {
  const Eigen::Isometry3d& base_from_link = data.base_from_link[link];
  const Eigen::Matrix3d r = base_from_link.linear().transpose() * base_from_end.linear();
  const Eigen::Vector3d p =
      base_from_link.linear().transpose() * (base_from_end.translation() - base_from_link.translation());
  const Eigen::Matrix<double, Rows, 3> m = d.template leftCols<3>() * r.transpose();
  const Eigen::Matrix<double, Rows, 3> n = d.template rightCols<3>() * r.transpose() - m * Skew(p);
  const Matrix6x4d local = DhLocalTwists(data.params[link].r, data.cos_alpha[link], data.sin_alpha[link]);
  Eigen::Matrix<double, Rows, 4> out;
  for (int c = 0; c < 4; ++c) out.col(c) = m * local.col(c).head<3>() + n * local.col(c).tail<3>();
  return out;
}

// The 6×4 block itself (D = I).
Matrix6x4d LinkErrorTwists(const KinematicsData& data, int link, const Eigen::Isometry3d& base_from_end);

// The chain's blocks assembled into a full Jacobian. Column 4·i + p of
// `jacobian` (p in dθ, dd, dr, dα order) receives the twist, in the frame `base_from_end`,
// caused by a unit change of parameter p of chain link i; columns of links off the chain are
// set to zero. jacobian must be 6 × head.num_errors().
//
// This is Wu's model: for the end link's own frame the columns are exactly eq. 18's
//   d^N = M1·dθ + M2·dd + M3·dr + M4·dα,   δ^N = M2·dθ + M3·dα,
// with, for link i and (R, p) the rotation and translation of U_{i+1} = A_{i+1}…A_N,
//   M1 = Rᵀ(k1 + k2 × p), M2 = Rᵀk2, M3 = Rᵀk3, M4 = Rᵀ(k3 × p).
// Evaluated at the current (perturbed) parameters it is the exact partial derivative of the
// pose, which is why the identification's analytic Jacobian calls it too.
void ChainErrorJacobian(const Head& head, const KinematicsData& data, const std::vector<int>& chain,
                        const Eigen::Isometry3d& base_from_end, Eigen::Ref<Matrix6Xd> jacobian);

// The camera pose's error Jacobian, 6 × num_errors: column k is the camera-frame twist per unit
// of link error k (the camera's A_c folded in).
void CameraErrorJacobian(const Head& head, const KinematicsData& data, int camera,
                         Eigen::Ref<Matrix6Xd> jacobian);

// Eq. 19: dT_N = T_N · Δ, Δ the differential transformation built from (d^N; δ^N) (eq. 18's
// end-link error: ChainErrorJacobian for the end link's frame times the link errors).
Eigen::Matrix4d DifferentialTransform(const Eigen::Isometry3d& base_from_end,
                                      const Vector6d& end_error);

// Eq. 20: T^R = T_N + dT_N. First order: its rotation block is not exactly orthonormal.
Eigen::Matrix4d FirstOrderPose(const Eigen::Isometry3d& base_from_end, const Vector6d& end_error);

}  // namespace avs
