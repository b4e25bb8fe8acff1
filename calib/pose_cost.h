#pragma once
// The residual of a 6-DOF pose measurement (issue 13) and its analytic derivative from M1..M4.
//
// A device (laser tracker, motion-capture system, a camera doing PnP) measures the pose of a
// tool or target frame in the device's own frame, at a frame with joint readings q:
//   measured  device_from_tool = T_m          (position mm, orientation; stated σ_pos mm, σ_ang rad)
//   predicted device_from_tool = T_p = base_from_device⁻¹ · base_from_tool
//   base_from_device = base_from_link[device link] · P_d (δ_d)     (device link −1: the base)
//   base_from_tool   = base_from_link[tool link]   · P_t (δ_t)     (tool link −1: the base)
// where each link frame comes from the exact perturbed DH chain (link errors + joint offsets δq
// added to the readings, as in calib/identify_cost.h) and P(δ) is the start pose P₀ corrected by a
// pose block δ = (t; ω) (mm, rad) either on the right, P₀·D(δ) (t, ω in the frame itself: the
// convention of a camera mount), or on the left, D(δ)·P₀ (in the parent frame: the convention of
// identify's static target), PoseCorrection below.
//
// The residual, in the MEASURED tool frame. E = T_m⁻¹ · T_p = (R_E, t_E) is the predicted tool
// frame seen from the measured one, and
//   r = ( t_E / σ_pos ; Log(R_E) / σ_ang ),   t_E = R_mᵀ (p_p − p_m),   R_E = R_mᵀ R_p,
// translation first, like the pose blocks. This is SO(3)×R³, not the SE(3) logarithm: a tracker's
// position error is an error of the tool origin's position, independent of its orientation error,
// and SE(3)'s Log would rotate the translation by V(ω)⁻¹, mixing the angle error into what σ_pos
// describes. With isotropic σ_pos, writing t_E in the measured tool axes rather than the device's
// changes nothing statistically, and it keeps the residual independent of where the device stands.
//
// Parameter blocks, in the order fixed for issue 13 (OWNERS.md, the same as identify_cost.h's):
//   [ link errors (4: dθ, dd, dr, dα) of every link in the UNION of the device's and the tool's
//     chains, base to tip, device chain first (PoseCostLinks = identify_cost.h's ResidualLinks),
//     device pose block (6), tool pose block (6), joint-reading offsets δq of the frame (num_joints) ]
// No intrinsics: nothing is projected.
//
// Derivative. With ξ a right-multiplied twist of base_from_tool (Paul's T → T·(I + Δ(ξ)), the
// frame of model/kinematics.h), E → E·Exp(ξ), so dr/dξ = W·diag(R_E, J_r⁻¹(Log R_E)) with W the
// whitening. A twist ζ of base_from_device moves T_p to Exp(−ζ)·T_p = T_p·Exp(−Ad(T_p⁻¹)·ζ). The
// link-error columns are the M1..M4 error Jacobian of each chain (LinkErrorJacobian at the current
// errors, where it is exact), a link on both chains receiving both; a pose block's twist is
// (R(ω)ᵀ dt; J_r(ω) dω) on the right, Ad(P₀⁻¹) of it on the left; δq_j adds the dθ (revolute) or dd
// (prismatic) columns of the links joint j drives.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "calib/identify_cost.h"
#include "model/head.h"

namespace ceres {
class CostFunction;
}

namespace avs {

inline constexpr int kPoseResiduals = 6;

// Where a pose block's correction D(δ) acts on its start pose P₀.
enum class PoseCorrection {
  kRight,  // P₀·D(δ): t, ω in the frame itself (a mount on a link)
  kLeft,   // D(δ)·P₀: t, ω in the parent frame (a pose in the base frame)
};

// Everything a pose residual needs, copied (the head is referenced and must outlive the cost).
struct PoseResidualData {
  const Head* head = nullptr;
  int device_link = -1;                                            // −1: the base (world)
  Eigen::Isometry3d parent_from_device = Eigen::Isometry3d::Identity();  // P₀ of the device, mm
  PoseCorrection device_correction = PoseCorrection::kRight;
  int tool_link = -1;                                              // −1: the base (world)
  Eigen::Isometry3d parent_from_tool = Eigen::Isometry3d::Identity();    // P₀ of the tool, mm
  PoseCorrection tool_correction = PoseCorrection::kRight;
  Eigen::VectorXd joints;                                          // readings, rad / mm
  Eigen::Isometry3d device_from_tool = Eigen::Isometry3d::Identity();    // measured T_m, mm
  double sigma_position = 0;                                       // mm, > 0
  double sigma_angle = 0;                                          // rad, > 0
};

// The links of the residual's link-error blocks, in block order: the device's chain base to tip,
// then the tool chain's links not on it, base to tip (ResidualLinks of identify_cost.h, whose
// ComputeArrangementFrames also composes both chains for this residual).
std::vector<int> PoseCostLinks(const Head& head, int device_link, int tool_link);
// Number of parameter blocks: links + 3.
int PoseCostBlocks(const Head& head, int device_link, int tool_link);

// The un-whitened residual (t_E; Log R_E) of a prediction against a measurement (mm, rad).
Vector6d PoseError(const Eigen::Isometry3d& measured, const Eigen::Isometry3d& predicted);
// Log of a rotation (angle-axis vector, angle in [0, π]; a Taylor branch near the identity).
Eigen::Vector3d RotationLog(const Eigen::Matrix3d& r);
// J_r(ω)⁻¹: Log(R(ω)·Exp(δ)) ≈ ω + J_r(ω)⁻¹·δ. Small angles take a Taylor branch.
Eigen::Matrix3d SO3RightJacobianInverse(const Eigen::Vector3d& w);
// Ad(T) acting on a twist (translation; rotation): the twist T·Δ·T⁻¹ of the parent frame.
Eigen::Matrix<double, 6, 6> TwistAdjoint(const Eigen::Isometry3d& t);

// The predicted device_from_tool at the parameter blocks (the exact model of the residual).
Eigen::Isometry3d PredictDeviceFromTool(const PoseResidualData& data, double const* const* params);

// The analytic residual and derivative without a ceres::CostFunction (same code); any
// jacobians[k] may be null. Row-major 6 × block size, like Ceres. Always succeeds.
void EvaluatePoseAnalytic(const PoseResidualData& data, double const* const* params, double* residuals,
                          double** jacobians);

// The residual as a ceres::CostFunction: kAnalytic (the code above) or kNumeric (central
// differences of the same exact model, for cross-checks); kAutodiff is refused (the model is
// written once, in double). Throws std::invalid_argument for inconsistent data (no head, a link
// out of range, a joint vector of the wrong size, σ not finite and > 0). The caller owns the cost.
std::unique_ptr<ceres::CostFunction> MakePoseCost(JacobianKind kind, PoseResidualData data);

}  // namespace avs
