#pragma once
// Identification of an as-built head (issue 4): the dθ, dd, dr, dα of every link, each camera's
// mount, the target's pose and optionally the intrinsics, from corner observations, by a Ceres
// bundle problem whose analytic derivative is the M1..M4 error Jacobian (calib/identify_cost.h).
//
// Parameter vector of a result (IdentifyLayout), in this order:
//   link errors  4 per link, model/head.h order            "dtheta[2L]" ... (rad, mm)
//   mounts       6 per camera: (t; ω) correction D(δ) right-multiplied to the nominal mount,
//                in the camera frame                        "mount[left].tx" ... "mount[left].rz" (mm, rad)
//   target       6: (t; ω) correction left-multiplied to the start pose, in the base frame
//                                                           "target.tx" ... "target.rz" (mm, rad)
//   intrinsics   9 per camera, only with estimate_intrinsics "intrinsics[left].fx" ... (px, -)
// The data alone never fixes the gauge of a head (the base frame exists only through the target,
// a last link's errors trade with its camera's mount): calib/identifiability.h finds those
// directions numerically and IdentifyOptions::gauge says how they are resolved. A parameter that
// resolves a null direction is UNDETERMINED: it has no σ and reports never show it as measured.
#include <ceres/ceres.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <stdexcept>
#include <string>
#include <vector>

#include "calib/identifiability.h"
#include "calib/identify_cost.h"
#include "calib/observation.h"

namespace avs {

enum class LossKind { kNone, kHuber, kCauchy };
const char* LossKindName(LossKind kind);
// How directions the data cannot determine are resolved.
enum class GaugeMode {
  kFix,    // hold one parameter per null direction at its start value (0 for link errors)
  kPrior,  // a prior x/tolerance on every link error (IdentifyOptions::link_error_tolerance)
};
const char* GaugeModeName(GaugeMode mode);

struct IdentifyOptions {
  JacobianKind jacobian = JacobianKind::kAnalytic;
  LossKind loss = LossKind::kHuber;
  double loss_scale = 1.0;            // px: residuals above it are down-weighted
  bool estimate_intrinsics = false;   // else intrinsics are held at CaptureData::intrinsics
  GaugeMode gauge = GaugeMode::kFix;
  // Per link error (rad, mm): the design tolerance, for kPrior (required then, all > 0).
  Eigen::VectorXd link_error_tolerance;
  double assumed_pixel_noise = 0.3;   // px: pre-solve predicted σ, and the prior's weight
  double rank_tolerance = 1e-8;       // relative singular value of the column-scaled Jacobian
  int max_iterations = 100;
  int num_threads = 1;
  bool compute_covariance = true;

  bool IsValid(std::string* why) const;
};

// Bad input: the message names what is wrong or what cannot be determined.
class IdentifyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where each quantity lives in a parameter vector, and its label.
struct IdentifyLayout {
  int num_links = 0, num_cameras = 0;
  bool intrinsics = false;
  std::vector<std::string> labels;

  IdentifyLayout() = default;
  IdentifyLayout(const Head& head, bool estimate_intrinsics);
  int size() const { return static_cast<int>(labels.size()); }
  int LinkOffset(int link) const { return 4 * link; }
  int MountOffset(int camera) const { return 4 * num_links + 6 * camera; }
  int TargetOffset() const { return 4 * num_links + 6 * num_cameras; }
  int IntrinsicsOffset(int camera) const { return TargetOffset() + 6 + kIntrinsicsSize * camera; }
  bool IsLinkError(int i) const { return i < 4 * num_links; }
};

struct ReprojectionRms {
  std::string name;  // camera or frame name
  int corners = 0;
  double before = 0, after = 0;  // px, per image axis: sqrt(Σ|r|² / (2·corners))
};

struct ObservationFlag {
  int observation = 0;  // index into CaptureData::observations
  int frame = 0, camera = 0, tag_id = 0, corner = 0;
  double residual = 0;  // px, |r| at the solution
};

struct IdentificationResult {
  bool converged = false;
  std::string message;                 // one line: what happened
  IdentifyLayout layout;
  Eigen::VectorXd start, estimate;     // parameter vectors (layout order)
  Eigen::VectorXd sigma;               // NaN where not determined
  std::vector<bool> determined;        // per parameter
  Eigen::MatrixXd covariance;          // layout order, scaled by residual_sigma²; 0 rows/cols
                                       // for undetermined parameters (empty without covariance)
  Eigen::MatrixXd correlation;         // same, unit diagonal on determined parameters
  double residual_sigma = 0;           // px per axis, from the inlier residuals at the solution
  // How the covariance was estimated (independent corners scaled by σ̂², or cluster-robust).
  std::string covariance_method = "independent corners, scaled by the residual variance";
  int num_corners = 0;

  // The identified head, in model units.
  Eigen::VectorXd link_errors;                    // = estimate.head(4·links)
  std::vector<Eigen::Isometry3d> link_from_camera;  // identified mounts
  Eigen::Isometry3d base_from_target = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d start_base_from_target = Eigen::Isometry3d::Identity();
  std::vector<CameraIntrinsics> intrinsics;

  IdentifiabilityAnalysis before;   // at the start (nominal head, solvePnP target), assumed noise
  IdentifiabilityAnalysis after;    // at the solution, residual_sigma
  std::string gauge_resolution;     // what was done about `before.null_directions`

  double cost_before = 0, cost_after = 0;  // Ceres cost per corner (robustified)
  double rms_before = 0, rms_after = 0;    // px per axis, every corner
  std::vector<ReprojectionRms> rms_per_camera, rms_per_frame;
  std::vector<ObservationFlag> down_weighted;  // |r| > loss_scale at the solution
  std::vector<std::string> warnings;           // e.g. frames where a camera sees no tag
  ceres::Solver::Summary summary;

  Head CompensatedHead(const Head& nominal) const { return nominal.WithErrors(link_errors, link_from_camera); }
};

// Throws IdentifyError for data that cannot determine the unknowns (naming them) or is
// inconsistent; a solve that does not converge returns converged = false.
IdentificationResult IdentifyHead(const CaptureData& data, const IdentifyOptions& options);

// The start pose of the target: cv::solvePnP in the (frame, camera) with the most corners,
// through the nominal kinematics. Throws IdentifyError when no view has 4 corners.
Eigen::Isometry3d StartTargetPose(const CaptureData& data);

}  // namespace avs
