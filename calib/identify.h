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
//   joint offsets  num_joints per frame are solved for too (errors in variables, below) but are
//                  eliminated per frame and not part of the vector.
//
// Errors in variables. Every corner of a frame shares that frame's joint-reading errors, so the
// corners are not independent. Each frame gets a block δq_f of joint-reading offsets (true joint =
// reading + δq_f) with the prior δq_f,j / σ_j; corner residuals are whitened by the pixel σ. Both
// σ come from IdentifyOptions or are estimated by variance-component estimation (Förstner): for
// each group, σ² = (sum of its squared residuals) / (its share of the redundancy). The covariance
// of the parameters is then (JᵀWJ)⁺ of the whitened problem, with the δq eliminated (Schur
// complement in square-root form): honest at any number of frames, with or without intrinsics.
//
// Estimability, not gauge (calib/identifiability.h). The data never fix every direction (the base
// frame exists only through the target, a last link's errors trade with its mount, on heads with
// skew axes a null direction mixes link errors of several links). A linear functional cᵀx is
// MEASURED only if its component in the weak subspace of the whitened, column-scaled information
// is negligible against its σ; a single parameter is reported with value and σ only then. The
// others are reported through the estimable combinations of link errors they enter. The gauge
// (fix / prior) is resolved after that, and changes only the presentation of the rest.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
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
// How the directions the data cannot determine are presented (never what counts as measured).
enum class GaugeMode {
  kFix,    // hold one parameter per null direction at its start value (0 for link errors)
  kPrior,  // along the weak directions only: the representative of least Σ(x/tolerance)² over
           // the link errors (IdentifyOptions::link_error_tolerance)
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
  double assumed_pixel_noise = 0.3;   // px: pre-solve predicted σ and the first solve's weight
  // σ of each joint READING (rad revolute, mm prismatic), one per joint; empty: estimated from
  // the data (variance-component estimation, reported as such).
  Eigen::VectorXd joint_noise;
  double rank_tolerance = 1e-8;       // relative singular value of the column-scaled information
  // A variance component estimated from less redundancy than this is not trusted: no verdicts.
  double min_redundancy = 8;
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

// What Ceres did, without Ceres in the interface.
struct SolverSummary {
  int iterations = 0;           // successful and unsuccessful steps (0 when none was taken)
  std::string termination;      // Ceres' message
  double initial_cost = 0, final_cost = 0;  // Ceres cost (½Σ whitened, robustified)
  bool converged = false, usable = false;
  int solves = 0;               // re-weighted solves (variance-component iterations)
};

// The noise the covariance is computed for (errors in variables, see the top of this file).
struct NoiseModel {
  double pixel_sigma = 0;                    // px per axis, estimated from the inlier residuals
  Eigen::VectorXd joint_sigma;               // per joint (rad, mm)
  std::vector<bool> joint_sigma_estimated;   // per joint: from the data (else given)
  double pixel_redundancy = 0;               // the corners' share of the redundancy
  Eigen::VectorXd joint_redundancy;          // each joint prior's share
  bool trusted = true;                       // false: σ cannot be trusted, no PASS/FAIL
  std::string note;                          // one line: where the σ come from
};

// The identification's information about the global parameters (δq eliminated): R with RᵀR the
// whitened normal matrix, plus what variance-component estimation needs.
struct WhitenedInformation {
  Eigen::MatrixXd r_factor;        // n × n upper triangular
  int rows = 0;                    // whitened residual rows (corners ×2 + joint priors)
  Eigen::VectorXd joint_square;    // per joint: Σ_f δq_f,j² at x (rad², mm²)
  int joint_rows_per_joint = 0;    // frames with corners
  double pixel_square = 0;         // Σ |r|² over the included corners (px²)
  int pixel_rows = 0;
  // Per frame with corners: A = R_qq⁻¹ and X = R_qq⁻¹·R_qg of its δq elimination.
  std::vector<Eigen::MatrixXd> frame_a, frame_x;
};

struct IdentificationResult {
  bool converged = false;
  std::string message;                 // one line: what happened
  IdentifyLayout layout;
  Eigen::VectorXd start, estimate;     // parameter vectors (layout order), estimate as presented
                                       // in the gauge of IdentifyOptions::gauge
  Eigen::VectorXd sigma;               // NaN where not measured
  std::vector<bool> measured;          // per parameter: estimable on its own (value, σ, verdict)
  // Gauge-free covariance (layout order, the pseudo-inverse of the whitened information): cᵀΣc
  // is the variance of any estimable functional c, and means nothing for others.
  Eigen::MatrixXd covariance;
  Eigen::MatrixXd correlation;         // of the measured parameters (0 elsewhere)
  Estimability estimability;           // at the solution: weak subspace, combinations
  std::vector<EstimableCombination> combinations;  // link-error combinations measured only jointly
  NoiseModel noise;
  std::vector<Eigen::VectorXd> joint_offsets;  // per frame δq_f (rad, mm)
  double residual_sigma = 0;           // = noise.pixel_sigma (px per axis)
  std::string covariance_method;
  int num_corners = 0;

  // The identified head, in model units.
  Eigen::VectorXd link_errors;                    // = estimate.head(4·links)
  std::vector<Eigen::Isometry3d> link_from_camera;  // identified mounts
  Eigen::Isometry3d base_from_target = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d start_base_from_target = Eigen::Isometry3d::Identity();
  std::vector<CameraIntrinsics> intrinsics;

  IdentifiabilityAnalysis before;   // at the start (nominal head, solvePnP target), assumed noise
  IdentifiabilityAnalysis after;    // at the solution, estimated noise
  std::string gauge_resolution;     // what was done about `before.null_directions`

  double cost_before = 0, cost_after = 0;  // Ceres cost per corner (robustified)
  double rms_before = 0, rms_after = 0;    // px per axis, every corner
  std::vector<ReprojectionRms> rms_per_camera, rms_per_frame;
  std::vector<ObservationFlag> down_weighted;  // |r| > loss_scale at the solution (or no residual)
  std::vector<std::string> warnings;           // e.g. frames where a camera sees no tag
  SolverSummary summary;
  // Seconds spent, for the benchmark: the Ceres solves, and the estimability + covariance work.
  double solve_seconds = 0, analysis_seconds = 0;

  Head CompensatedHead(const Head& nominal) const { return nominal.WithErrors(link_errors, link_from_camera); }
};

// Above this share of down-weighted corners, IdentifyHead adds a warning (issue 16): a robust fit
// may hold with 40 % of the corners moved by 5-50 px, and its RMS then looks merely high, but data
// with that many gross errors (wrong tag ids, a board that moved, a second board, blur) should be
// checked before the result is trusted. With the default 1 px loss scale and a pixel noise of
// 0.3 px, a clean capture has about 0.4 % of its corners above the scale.
inline constexpr double kDownWeightedShareWarning = 0.20;

// Throws IdentifyError for data that cannot determine the unknowns (naming them) or is
// inconsistent; a solve that does not converge returns converged = false. The steps below, in
// this order; each is usable alone (tests, tools).
IdentificationResult IdentifyHead(const CaptureData& data, const IdentifyOptions& options);

// Step 1: the problem (layout, start vector, per-corner residual data, coverage warnings).
struct IdentifyProblem {
  const CaptureData* data = nullptr;
  IdentifyLayout layout;
  Eigen::VectorXd start;                             // layout order
  Eigen::Isometry3d start_base_from_target = Eigen::Isometry3d::Identity();
  std::vector<CornerResidualData> corners;           // per observation
  std::vector<std::array<double, kIntrinsicsSize>> fixed_intrinsics;  // per camera
  std::vector<std::string> warnings;
};
IdentifyProblem BuildIdentifyProblem(const CaptureData& data, const IdentifyOptions& options);
// The same problem around a given start pose of the target (no solvePnP, no coverage checks):
// what a planner uses before any image exists, the target placement being designed.
IdentifyProblem BuildIdentifyProblemAt(const CaptureData& data, const IdentifyOptions& options,
                                       const Eigen::Isometry3d& start_base_from_target);

// Step 2: the whitened information at x (layout order) and joint offsets dq (per frame), from the
// corners with include[i] (all when null). Throws IdentifyError when a corner falls behind its camera.
WhitenedInformation ComputeWhitenedInformation(const IdentifyProblem& p, const Eigen::VectorXd& x,
                                               const std::vector<Eigen::VectorXd>& dq, double pixel_sigma,
                                               const Eigen::VectorXd& joint_sigma, const std::vector<bool>* include);

// Step 2, one frame: its corners `corners` (indices into data.observations, all of frame f) and
// the frame's joint-reading prior, with δq_f eliminated. r (n × n) are the rows the frame adds to
// the reduced system in square-root form: the information of frames is additive, Σ_f rᵀr, so a
// capture planner (calib/capture_plan.h) can weigh candidate frames with the identification's
// own Jacobian. a = R_qq⁻¹ and x = R_qq⁻¹·R_qg are what variance-component estimation needs.
struct FrameInformation {
  Eigen::MatrixXd r, a, x;
  double pixel_square = 0;  // Σ |r|² over the corners (px²)
  int pixel_rows = 0;
};
FrameInformation ComputeFrameInformation(const IdentifyProblem& p, int frame, const std::vector<int>& corners,
                                         const Eigen::VectorXd& x, const Eigen::VectorXd& dq_frame, double pixel_sigma,
                                         const Eigen::VectorXd& joint_sigma);

// The physical range b of every parameter (Estimability::gauge_bound): 5° and 10 mm for link
// errors, 10° and 20 mm for mounts, 20° and 200 mm for the target, 100 px / 1 for intrinsics.
Eigen::VectorXd GaugeBound(const IdentifyLayout& layout);

// Residuals of every corner at x, dq (px; ok[i] false where the point is behind the camera).
struct CornerResiduals {
  std::vector<Eigen::Vector2d> residuals;
  std::vector<bool> ok;
};
CornerResiduals EvaluateCorners(const IdentifyProblem& p, const Eigen::VectorXd& x, const std::vector<Eigen::VectorXd>& dq);

// Variance-component estimation: updates the σ not given in `options` from `info` (computed with
// `noise`'s current σ); returns the largest relative change of a σ.
double UpdateNoise(const WhitenedInformation& info, const Estimability& estimability, const IdentifyOptions& options,
                   NoiseModel* noise);

// The start pose of the target: cv::solvePnP in the (frame, camera) with the most corners,
// through the nominal kinematics. Throws IdentifyError when no view has 4 corners.
Eigen::Isometry3d StartTargetPose(const CaptureData& data);

}  // namespace avs
