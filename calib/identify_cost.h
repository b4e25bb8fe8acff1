#pragma once
// The reprojection residual of the identification (issue 4) and its three derivatives.
//
// One residual per detected corner: pixel − Project(K, camera_from_base · base_from_target · X).
// Its parameter blocks, in this order (one block per physical quantity):
//   [ chain link 0 errors (4), ..., chain link n−1 errors (4),     dθ, dd, dr, dα (rad, mm, mm, rad)
//     mount correction (6), target pose correction (6), intrinsics (9),
//     joint-reading offsets of the corner's frame (head.num_joints()) ]
// where the chain is head.chain(camera), base to the camera's link. The joint offsets δq are the
// errors in variables of the identification (calib/identify.h): the true joint value is the
// reading plus δq, so δq_j enters every link joint j drives as a dθ (revolute) or a dd
// (prismatic), and its derivative is that link's dθ or dd column of the M1..M4 block.
//
// Pose blocks are 6-vectors δ = (t; ω): translation t in mm, rotation ω as an angle-axis vector
// in rad, turned into the rigid transform D(δ) = [R(ω) | t]. They correct a start pose:
//   mount   link_from_camera = A_c · D(δ_m)      right-multiplied: t, ω in the camera frame
//   target  base_from_target = D(δ_t) · T_0      left-multiplied:  t, ω in the base frame
// so a mount label "mount[left].tz" is along the camera's optical axis and "target.rz" is a
// rotation of the target about the base z axis (the pan axis of a pan/tilt head). T_0 is the
// start estimate of the target pose; a residual holds the corner as y = T_0 · X (base frame).
//
// Derivatives. With p the camera-frame point and T → T·(I + Δ(ξ)) a camera-pose twist
// ξ = (translation; rotation), dp/dξ = [−I | [p]×]. The link-error part of ξ is the M1..M4
// error Jacobian (model/kinematics.h ChainErrorJacobian), evaluated at the current errors,
// where it is exact; the mount's is ξ = (R(ω)ᵀ dt; J_r(ω) dω); the target's moves the base
// point by dP = dt − [R(ω)y]× J_l(ω) dω. Chained with ProjectWithJacobians' 2×3 and 2×9.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>

#include "calib/camera_model.h"
#include "model/head.h"

namespace ceres {
class CostFunction;
}

namespace avs {

inline constexpr int kPoseBlockSize = 6;

enum class JacobianKind { kAnalytic, kAutodiff, kNumeric };
const char* JacobianKindName(JacobianKind kind);

// R(ω) of an angle-axis vector, and the right Jacobian J_r(ω): R(ω + dω) ≈ R(ω)·Exp(J_r(ω)·dω).
// J_l(ω) = J_r(ω)ᵀ. Small angles take a Taylor branch.
Eigen::Matrix3d AngleAxisToMatrix(const Eigen::Vector3d& w);
Eigen::Matrix3d SO3RightJacobian(const Eigen::Vector3d& w);
// D(δ) for a pose block (t; ω).
Eigen::Isometry3d PoseFromBlock(const double* block);

// Everything a residual needs, copied (the head is referenced and must outlive the cost).
struct CornerResidualData {
  const Head* head = nullptr;
  int camera = 0;
  Eigen::VectorXd joints;                           // internal units
  Eigen::Vector3d start_base_point = Eigen::Vector3d::Zero();  // y = T_0 · X, mm
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // observed, px
};

// The residual with the chosen derivative; parameter blocks as documented above. The caller
// owns the returned cost function. A point on or behind the camera's centre plane makes
// Evaluate return false.
std::unique_ptr<ceres::CostFunction> MakeCornerCost(JacobianKind kind, CornerResidualData data);

// The analytic residual and derivative without a ceres::CostFunction (same code): params and
// jacobians as in MakeCornerCost; any jacobians[k] may be null. False behind the camera.
bool EvaluateCornerAnalytic(const CornerResidualData& data, double const* const* params, double* residuals,
                            double** jacobians);

// Number of parameter blocks (chain links + 4) of a camera's residual.
inline int CornerCostBlocks(const Head& head, int camera) {
  return static_cast<int>(head.chain(camera).size()) + 4;
}

}  // namespace avs
