#pragma once
// The reprojection residual of the identification (issues 4, 13) and its three derivatives.
//
// One residual per detected corner: pixel − Project(K, camera_from_base · base_from_target · X).
// The camera (sensor) hangs from a link or from the base (a static camera: empty chain); the
// target is a base-frame target (fixed in the base, or moved by hand: one pose per frame) or is
// carried by a link (eye-to-hand). Its parameter blocks, in this order (one per quantity):
//   [ union link 0 errors (4), ..., union link n−1 errors (4),     dθ, dd, dr, dα (rad, mm, mm, rad)
//     sensor mount correction (6), target pose correction (6), intrinsics (9),
//     joint-reading offsets of the corner's frame (head.num_joints()) ]
// where the union is head.chain(camera) (base to the camera's link) followed by the links of the
// target's chain that are not on it, base to tip (ResidualLinks). A link on both chains appears
// once. The joint offsets δq are the errors in variables of the identification (calib/identify.h):
// the true joint value is the reading plus δq, so δq_j enters every union link joint j drives as
// a dθ (revolute) or a dd (prismatic), and its derivative is that link's dθ or dd column.
//
// Pose blocks are 6-vectors δ = (t; ω): translation t in mm, rotation ω as an angle-axis vector
// in rad, turned into the rigid transform D(δ) = [R(ω) | t]. They correct a start pose:
//   mount          link_from_camera = A_c · D(δ_m)       right-multiplied: t, ω in the camera frame
//                  (a static camera: A_c is base_from_camera)
//   base target    base_from_target = D(δ_t) · T_0        left-multiplied: t, ω in the base frame
//   target on link link_from_target = A_t · D(δ_t)        right-multiplied: t, ω in the target frame
// so a mount label "mount[left].tz" is along the camera's optical axis and "target.rz" is a
// rotation of a base target about the base z axis (the pan axis of a pan/tilt head). A residual
// holds the corner as y, in the frame G where the target correction acts: y = T_0 · X (G = the
// base) for a base target, y = X (G = the frame F_t·A_t, F_t the carrying link's frame) on a link.
// With q = R(ω_t)·y + t_t the corrected point in G, the corner in the base frame is P = T_bG·q.
//
// Derivatives. With p the camera-frame point and T → T·(I + Δ(ξ)) a camera-pose twist
// ξ = (translation; rotation), dp/dξ = [−I | [p]×]. A twist ζ of T_bG (in G) moves the base point
// by dP = R_bG·[I | −[q]×]·ζ, i.e. dp = R_bcᵀ·R_bG·[I | −[q]×]·ζ (R_bc the camera's rotation). The link-error part of
// ξ and of ζ is the M1..M4 error Jacobian (model/kinematics.h LinkErrorJacobian), evaluated at
// the current errors, where it is exact: a union link contributes through the camera's pose when
// it is on the sensor chain, through the target's pose when it is on the target chain, and the
// sum of both when it is on both (the shared prefix of an eye-in-hand/eye-to-hand pair: moving
// it moves camera and target together, and the two terms cancel to the extent they do). The
// mount's ξ = (R(ω)ᵀ dt; J_r(ω) dω); the target's moves q by dq = dt − [R(ω)y]× J_l(ω) dω.
// Chained with ProjectWithJacobians' 2×3 and 2×9.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>

#include "calib/camera_model.h"
#include "model/head.h"
#include "model/kinematics.h"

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
  // The link carrying the target (eye-to-hand), with its start mount A_t; -1: a base target.
  int target_link = -1;
  Eigen::Isometry3d link_from_target = Eigen::Isometry3d::Identity();
  Eigen::VectorXd joints;                           // internal units
  // y, mm: T_0 · X for a base target (its start pose folded in), X (target frame) on a link.
  Eigen::Vector3d start_base_point = Eigen::Vector3d::Zero();
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // observed, px
};

// The union of a sensor's chain (from sensor_link, -1 = the base) and a target's chain (from
// target_link), in block order: the sensor chain base to tip, then the target-chain links not on
// it, base to tip. `on_sensor`/`on_target` (optional) say which chain(s) each link is on. The
// pose residual (calib/pose_cost.h) uses the same union.
std::vector<int> ResidualLinks(const Head& head, int sensor_link, int target_link,
                               std::vector<bool>* on_sensor = nullptr, std::vector<bool>* on_target = nullptr);
// The union links and the target point of a residual at the given link-error blocks (one per
// union link, DH order) and joint offsets: fills `kin` for every union link and returns
// base_from_end of the sensor's link (identity for the base) and T_bG (identity for a base
// target). One place for the perturbed kinematics of both chains.
struct ArrangementFrames {
  std::vector<int> links;
  std::vector<bool> on_sensor, on_target;
  Eigen::Isometry3d base_from_sensor_link = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d base_from_target_frame = Eigen::Isometry3d::Identity();  // T_bG
};
void ComputeArrangementFrames(const Head& head, int sensor_link, int target_link,
                              const Eigen::Isometry3d& link_from_target, const Eigen::VectorXd& joints,
                              double const* const* link_blocks, const double* dq, KinematicsData* kin,
                              ArrangementFrames* out);

// What the corners of one view (frame, camera, target) share at given parameters: the camera's
// pose, the target frame G and the target correction, and per union link its 6×4 M1..M4 twist
// blocks (model/kinematics.h LinkErrorTwists) in the camera's frame and in G. A corner's residual
// is then a point transform, the projection and a few small products (EvaluateCornerInView); the
// identification's solve computes a view once per evaluation for all its corners instead of
// composing the chain per corner. EvaluateCornerAnalytic is these two steps for one corner, so
// the finite-difference tests of the residual cover both.
struct CornerView {
  ArrangementFrames frames;             // union links, which chain each is on, T_bG
  std::vector<int> joint, joint_column; // per union link: its joint (-1: fixed) and dθ/dd column
  Eigen::Matrix3d camera_from_base_rotation = Eigen::Matrix3d::Identity();  // R_bcᵀ
  Eigen::Vector3d camera_in_base = Eigen::Vector3d::Zero();                 // t_bc
  Eigen::Matrix3d target_rotation = Eigen::Matrix3d::Identity();            // R(ω_t)
  Eigen::Vector3d target_translation = Eigen::Vector3d::Zero();             // t_t
  bool jacobians = false;               // the blocks below are filled
  Eigen::Matrix3d target_jl_t = Eigen::Matrix3d::Identity();                // J_r(ω_t)ᵀ
  Eigen::Matrix<double, 6, 6> mount_twist = Eigen::Matrix<double, 6, 6>::Zero();  // ξ per δ_m
  std::vector<Matrix6x4d> sensor_twists, target_twists;  // per union link (zero off its chain)
  KinematicsData kin;
  explicit CornerView(const Head& head) : kin(head) {}
};
// The view of `data`'s (frame, camera, target) at params (identify_cost.h's block order; the
// intrinsics block is not read). jacobians: also the blocks a derivative needs.
void ComputeCornerView(const CornerResidualData& data, double const* const* params, bool jacobians, CornerView* view);
// One corner of a view: data's point and pixel, the view's pose, the intrinsics; jacobians in
// identify_cost.h's block order (any may be null; the view must have been computed with
// jacobians when any is wanted). False behind the camera.
bool EvaluateCornerInView(const CornerView& view, const CornerResidualData& data, const double* intrinsics,
                          double* residuals, double** jacobians);

// The residual with the chosen derivative; parameter blocks as documented above. The caller
// owns the returned cost function. A point on or behind the camera's centre plane makes
// Evaluate return false.
std::unique_ptr<ceres::CostFunction> MakeCornerCost(JacobianKind kind, CornerResidualData data);


// The analytic residual and derivative without a ceres::CostFunction (same code): params and
// jacobians as in MakeCornerCost; any jacobians[k] may be null. False behind the camera.
bool EvaluateCornerAnalytic(const CornerResidualData& data, double const* const* params, double* residuals,
                            double** jacobians);

// Number of parameter blocks (union links + 4) of a corner's residual.
inline int CornerCostBlocks(const CornerResidualData& d) {
  return static_cast<int>(ResidualLinks(*d.head, d.head->cameras()[d.camera].link, d.target_link).size()) + 4;
}
// The same for a camera and a base target (the arrangement before issue 13).
inline int CornerCostBlocks(const Head& head, int camera) { return static_cast<int>(head.chain(camera).size()) + 4; }

}  // namespace avs
