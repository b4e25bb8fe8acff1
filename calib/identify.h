#pragma once
// Identification of an as-built head (issues 4, 13): the dθ, dd, dr, dα of every link, each
// camera's mount, each target's pose and optionally the intrinsics, from corner observations, by
// a bundle problem whose analytic derivative is the M1..M4 error Jacobian, solved by Ceres'
// Levenberg-Marquardt algorithm with the frames' blocks eliminated (calib/identify.cc SchurSolves)
// (calib/identify_cost.h). One problem for every arrangement: cameras on links or on the base
// (static), targets fixed in the base, carried by a link (eye-to-hand) or moved by hand (free),
// any number of targets; a head with no joints is a camera or a stereo rig (`avs calibrate`).
//
// Parameter vector of a result (IdentifyLayout), in this order:
//   link errors  4 per link, model/head.h order            "dtheta[2L]" ... (rad, mm)
//   mounts       6 per camera: (t; ω) correction D(δ) right-multiplied to the nominal mount,
//                in the camera frame                        "mount[left].tx" ... "mount[left].rz" (mm, rad)
//   targets      6 per target that is static or on a link (CaptureData::Targets() order):
//                static: (t; ω) left-multiplied to the start pose, in the base frame;
//                on a link: right-multiplied to the start mount, in the target frame
//                                                           "target.tx" ... (one default target)
//                                                           "target[far].tx" ... (named targets)
//   intrinsics   9 per camera, only with estimate_intrinsics "intrinsics[left].fx" ... (px, -)
//   pose blocks  6 per device and per tool of pose measurements (AddPoseMeasurements) that is not
//                `known`, devices first (the file's order), then tools: (t; ω) right-multiplied to
//                the start pose in the frame itself on a link, left-multiplied in the base frame on
//                the base (a tracker in the world; calib/pose_measurements.h PoseResidualFor)
//                                                           "device[tracker].tx", "tool[nest].rz" (mm, rad)
//   per frame    the frame's local parameters are solved for too but eliminated per frame and not
//                part of the vector: its joint-reading offsets δq_f (num_joints, errors in
//                variables, below), then a 6-block per free target seen in the frame (its pose,
//                left-multiplied to that frame's solvePnP start, base frame). IdentifyProblem::
//                LocalSize(f) is their number; a frame's local vector is [δq_f; free poses].
//
// Errors in variables. Every corner of a frame shares that frame's joint-reading errors, so the
// corners are not independent. Each frame gets a block δq_f of joint-reading offsets (true joint =
// reading + δq_f) with the prior δq_f,j / σ_j; corner residuals are whitened by the pixel σ. Both
// σ come from IdentifyOptions or are estimated by variance-component estimation (Förstner): for
// each group, σ² = (sum of its squared residuals) / (its share of the redundancy). The covariance
// of the parameters is then (JᵀWJ)⁺ of the whitened problem, with the frame-local parameters
// eliminated (Schur complement in square-root form): honest at any number of frames, with or
// without intrinsics, and cheap with a free target (6 more columns per frame, never global).
//
// How a residual kind joins the problem (the hook for pose measurements, calib/pose_cost.h). A
// residual is an IdentifyProblem::ResidualTerm: its frame, its rows (already whitened), where each
// of its parameter blocks lives (BlockRef: in x, in the frame's local vector, or constant; the
// corner's are CornerBlockRefs, in identify_cost.h's order) and an evaluate function. Terms added
// to IdentifyProblem::extra_terms after BuildIdentifyProblem enter the solve (its frame's local
// block is eliminated with the frame's, the globals kept), the per-frame elimination
// (ComputeFrameInformation: their rows are stacked under the frame's corners, before the QR) and
// so the covariance and estimability, through the same code as the corners. Their σ is given
// (not estimated); the redundancy they add is shared with the corners' in proportion to rows.
//
// Estimability, not gauge (calib/identifiability.h). The data never fix every direction (the base
// frame exists only through the target, a last link's errors trade with its mount, on heads with
// skew axes a null direction mixes link errors of several links, a static camera's pose absorbs
// the first link's dθ and dd). A linear functional cᵀx is MEASURED only if its component in the
// weak subspace of the whitened, column-scaled information is negligible against its σ; a single
// parameter is reported with value and σ only then. The others are reported through the
// estimable combinations of link errors they enter. The gauge (fix / prior) is resolved after
// that, and changes only the presentation of the rest. When every camera is static and every
// target free (camera calibration), nothing defines the world: the first camera's mount is held
// at its nominal value as the reference (IdentifyProblem::reference) and reported as such.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "calib/identifiability.h"
#include "calib/identify_cost.h"
#include "calib/observation.h"
#include "calib/pose_measurements.h"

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
  // Covariance: false, the model's (corner errors independent, (JᵀWJ)⁺); true, cluster-robust
  // by feature (ClusterRobustCovariance below: the corners of one tag in one image may be
  // correlated, as libapriltag's edge fits make them).
  bool cluster_robust_covariance = false;
  int max_iterations = 100;
  int num_threads = 1;        // the solve's and the analysis's frames; the result does not depend on it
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
  enum class Kind { kLinkError, kMount, kTarget, kIntrinsics, kDevice, kTool };
  int num_links = 0, num_cameras = 0;
  int num_target_blocks = 0;       // targets with a global block (static or on a link)
  std::vector<int> target_block;   // per target: index of its global block, -1 for a free target
  bool intrinsics = false;
  // The blocks of pose measurements' devices and tools (after everything else), in block order.
  struct PoseBlock {
    Kind kind = Kind::kDevice;  // kDevice or kTool
    std::string name;           // the device's or tool's name in the pose file
    int link = -1;              // the link it hangs from, -1: the base
  };
  std::vector<PoseBlock> pose_blocks;
  std::vector<std::string> labels;

  IdentifyLayout() = default;
  IdentifyLayout(const Head& head, bool estimate_intrinsics);  // one static target
  IdentifyLayout(const Head& head, const std::vector<TargetMount>& targets, bool estimate_intrinsics);
  int size() const { return static_cast<int>(labels.size()); }
  int LinkOffset(int link) const { return 4 * link; }
  int MountOffset(int camera) const { return 4 * num_links + 6 * camera; }
  // Offset of a target's global block; -1 for a free target (its poses are frame-local).
  int TargetOffset(int target = 0) const {
    return target_block[target] < 0 ? -1 : 4 * num_links + 6 * num_cameras + 6 * target_block[target];
  }
  int IntrinsicsOffset(int camera) const {
    return 4 * num_links + 6 * (num_cameras + num_target_blocks) + kIntrinsicsSize * camera;
  }
  // Offset of pose block k (pose_blocks order).
  int PoseBlockOffset(int k) const { return IntrinsicsOffset(intrinsics ? num_cameras : 0) + 6 * k; }
  // Appends a device or tool block ("device[name].tx" ...); returns its offset.
  int AddPoseBlock(Kind kind, const std::string& name, int link);
  bool IsLinkError(int i) const { return i < 4 * num_links; }
  Kind KindOf(int i) const;
  // The block parameter i is in: its first index and size (4, 6 or 9).
  int BlockStart(int i) const;
  int BlockSize(int i) const;
  // The target whose global block holds parameter i (KindOf(i) == kTarget).
  int TargetOf(int i) const;
  // The pose block holding parameter i (KindOf(i) is kDevice or kTool), pose_blocks index.
  int PoseBlockOf(int i) const { return (i - PoseBlockOffset(0)) / 6; }
};

// Pose measurements' errors of one device (t_E, Log R_E of calib/pose_cost.h): RMS per axis.
struct PoseRms {
  std::string device;
  int measurements = 0;
  double position_before = 0, position_after = 0;  // mm per axis: sqrt(Σ|t_E|² / (3·measurements))
  double angle_before = 0, angle_after = 0;        // rad per axis: sqrt(Σ|Log R_E|² / (3·measurements))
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

// What the Levenberg-Marquardt solve did (Ceres' algorithm and terms, calib/identify.cc).
struct SolverSummary {
  int iterations = 0;           // successful and unsuccessful steps (0 when none was taken)
  std::string termination;      // why it stopped, in Ceres' words
  double initial_cost = 0, final_cost = 0;  // ½Σρ of the whitened residuals (Ceres' cost)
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
  int extra_rows = 0;              // rows of extra terms (given σ)
  double extra_square = 0;         // Σ of their whitened squared residuals (checks the given σ)
  int local_parameters = 0;        // Σ_f local parameters beyond δq (free-target poses)
  // Per frame with corners: A = R_qq⁻¹ and X = R_qq⁻¹·R_qg of its local elimination (rows and
  // columns: [δq_f; free poses]).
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
  std::vector<Eigen::VectorXd> frame_local;    // per frame [δq_f; free-target poses] (EvaluateCorners)
  std::vector<TargetMount> targets;            // the capture's targets (CaptureData::Targets())
  // Per target: static: base_from_target identified; on a link: link_from_target identified;
  // free: identity (see free_target_poses). Target 0's static pose is also base_from_target.
  std::vector<Eigen::Isometry3d> target_poses;
  // Per free target, per frame: base_from_target identified (frames that saw it; else absent).
  std::vector<std::map<int, Eigen::Isometry3d>> free_target_poses;
  // One line per null direction group: which pose absorbs which link errors, e.g. "the pose of
  // static camera 'cam' (mount[cam]) absorbs dtheta[pan], dd[pan]".
  std::vector<std::string> absorbed;
  std::vector<std::string> skipped;            // observations left out, with why (listed skips)
  std::string reference;                       // what defines the world frame when nothing else does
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

  double cost_before = 0, cost_after = 0;  // ½Σρ per corner (robustified, Ceres' cost)
  double rms_before = 0, rms_after = 0;    // px per axis, every corner
  std::vector<ReprojectionRms> rms_per_camera, rms_per_frame;
  std::vector<ObservationFlag> down_weighted;  // |r| > loss_scale at the solution (or no residual)
  // Pose measurements (AddPoseMeasurements): per device, the RMS of the measurements' errors
  // before and after; per device and tool, its identified pose in its parent frame.
  std::vector<PoseRms> pose_rms;
  int num_poses = 0;
  std::vector<Eigen::Isometry3d> parent_from_device, parent_from_tool;  // PoseObservations order
  std::vector<std::string> warnings;           // e.g. frames where a camera sees no tag
  SolverSummary summary;
  // Seconds spent, for the benchmark: the solves, and the estimability + covariance work.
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

// Where one parameter block of a residual lives (the hook at the top of this file).
struct BlockRef {
  enum class Where { kGlobal, kLocal, kConstant };
  Where where = Where::kGlobal;
  int offset = 0;                   // into x (kGlobal) or into the frame's local vector (kLocal)
  int size = 0;
  const double* constant = nullptr; // kConstant (e.g. intrinsics held at the dataset's values)
};

// Start poses of the targets (CaptureData::Targets() order), from cv::solvePnP through the nominal
// kinematics: static, base_from_target T_0; on a link, link_from_target A_t0; free, per frame.
struct TargetStarts {
  std::vector<Eigen::Isometry3d> pose;                 // per target (identity for a free one)
  std::vector<std::map<int, Eigen::Isometry3d>> free;  // per target, frame → base_from_target
};

// Step 1: the problem (layout, start vector, per-corner residual data, coverage warnings).
struct IdentifyProblem {
  const CaptureData* data = nullptr;
  IdentifyLayout layout;
  Eigen::VectorXd start;                             // layout order
  Eigen::Isometry3d start_base_from_target = Eigen::Isometry3d::Identity();  // target 0 (static)
  std::vector<TargetMount> targets;                  // CaptureData::Targets()
  TargetStarts target_starts;
  std::vector<CornerResidualData> corners;           // per observation
  std::vector<bool> use;                             // per observation: in the problem (else skipped)
  std::vector<std::string> skipped;                  // why observations were left out (listed)
  std::vector<std::array<double, kIntrinsicsSize>> fixed_intrinsics;  // per camera
  std::vector<std::string> warnings;
  // Per frame: the free targets with a local pose block, in target order.
  std::vector<std::vector<int>> frame_free;
  // Parameters held at their start by definition (the world frame when nothing else defines it);
  // their columns are left out of the information.
  std::vector<int> reference;
  std::string reference_note;

  // A residual besides the corners (see the top of this file): rows whitened by the caller.
  struct ResidualTerm {
    int frame = 0;
    int rows = 0;
    std::vector<BlockRef> blocks;
    std::string name;  // for error messages
    // Whitened residuals (rows) and Jacobians (rows × blocks[k].size, row-major; null where not
    // wanted); false where it cannot be evaluated.
    std::function<bool(double const* const* params, double* residuals, double** jacobians)> evaluate;
  };
  std::vector<ResidualTerm> extra_terms;

  // Pose measurements added by AddPoseMeasurements (empty without).
  struct PoseObservations {
    std::vector<PoseFrameMount> devices, tools;  // the set's
    PoseStartPoses start;                        // start poses (given, else from the measurements)
    std::vector<int> device_block, tool_block;   // per device / tool: offset in x, -1 when known
    std::vector<PoseResidualData> residuals;     // per measurement (around the start poses)
    std::vector<int> device, frame, term;        // per measurement: device, frame, extra_terms index
  } poses;

  int LocalSize(int frame) const;
  // Offset of a free target's pose in frame f's local vector; -1 when it has none there.
  int LocalTargetOffset(int frame, int target) const;
  std::vector<Eigen::VectorXd> ZeroLocal() const;    // per frame, LocalSize zeros
};
IdentifyProblem BuildIdentifyProblem(const CaptureData& data, const IdentifyOptions& options);

// Pose measurements (issue 13, docs/pose-measurements.md) as observations of the same problem.
//
// Frames. A pose measurement is taken at a frame of the capture: the one whose id
// (CaptureData::frame_ids, "#i" where absent) equals the measurement's id, whose joint readings
// must then equal the measurement's (within kPoseFrameJointTolerance: the same encoder reading,
// written twice); a measurement whose id names no frame is a frame of its own, appended
// (joint readings, no images). A frame's corners and its pose measurement then share the frame's
// joint offsets δq_f, as they share the true joints. AddPoseFrames does the matching and the
// appending (before BuildIdentifyProblem: the problem refers to the data's frames); it returns
// per measurement its frame. Throws IdentifyError naming the file, line and joint that disagree.
inline constexpr double kPoseFrameJointTolerance = 1e-6;  // rad (revolute) or mm (prismatic)
std::vector<int> AddPoseFrames(const PoseMeasurementSet& poses, CaptureData* data);
// The problem of the corners of `data` plus `poses` (AddPoseFrames must have run on data). With
// no corners at all (pose measurements only) the cameras and targets take no part: their blocks
// are held at their nominal / identity start (IdentifyProblem::reference, said so in
// reference_note), the pixel σ is not estimated, and intrinsics cannot be estimated (refused).
IdentifyProblem BuildIdentifyProblem(const CaptureData& data, const IdentifyOptions& options,
                                     const PoseMeasurementSet& poses);
// Adds the devices' and tools' blocks (IdentifyLayout pose blocks, start 0: the start poses of
// StartPoses) and one 6-row ResidualTerm per measurement (calib/pose_cost.h, whitened by its σ),
// on the frame with the measurement's id, to a built problem. A `known` device or tool has no
// block: the residual holds it at its pose. Throws IdentifyError for a measurement whose frame is
// not in p->data (run AddPoseFrames first) or whose readings differ from the frame's.
void AddPoseMeasurements(const PoseMeasurementSet& poses, IdentifyProblem* p);
// Per measurement, its error (t_E mm; Log R_E rad) at x and the frames' local vectors dq.
std::vector<Vector6d> EvaluatePoses(const IdentifyProblem& p, const Eigen::VectorXd& x,
                                    const std::vector<Eigen::VectorXd>& dq);
// Steps 2.. on a built problem: what IdentifyHead does after BuildIdentifyProblem. A caller that
// adds residuals (IdentifyProblem::extra_terms, e.g. pose measurements) builds, adds, then calls this.
IdentificationResult IdentifyFromProblem(const IdentifyProblem& problem, const IdentifyOptions& options);

// The Levenberg-Marquardt solve of IdentifyFromProblem on its own (it runs one per
// variance-component iteration): x and the frames' local vectors dq (IdentifyProblem::ZeroLocal's
// shape) solved in place from where they are, the entries `held` of x and p.reference held, the
// corners whitened by noise.pixel_sigma under options.loss, the joint priors by
// noise.joint_sigma; options.num_threads threads, the same result on any number. Ceres'
// algorithm (calib/identify.cc says which parts); tests compare it with a Ceres solve.
SolverSummary SolveIdentifyProblem(const IdentifyProblem& p, const IdentifyOptions& options, const std::vector<int>& held,
                                   const NoiseModel& noise, Eigen::VectorXd* x, std::vector<Eigen::VectorXd>* dq);
// The cost that solve minimises, ½Σρ (Ceres' cost), at (x, dq), and its gradient: per entry of x
// (0 where held or not a parameter) and per frame's local vector (0 for frames without residuals).
double IdentifySolveCost(const IdentifyProblem& p, const IdentifyOptions& options, const std::vector<int>& held,
                         const NoiseModel& noise, const Eigen::VectorXd& x, const std::vector<Eigen::VectorXd>& dq,
                         Eigen::VectorXd* gradient_x = nullptr, std::vector<Eigen::VectorXd>* gradient_dq = nullptr);
// The same problem around a given start pose of the target (no solvePnP, no coverage checks):
// what a planner uses before any image exists, the target placement being designed. One static
// target (the capture planner's arrangement), or given starts for every target.
IdentifyProblem BuildIdentifyProblemAt(const CaptureData& data, const IdentifyOptions& options,
                                       const Eigen::Isometry3d& start_base_from_target);
IdentifyProblem BuildIdentifyProblemAt(const CaptureData& data, const IdentifyOptions& options,
                                       const TargetStarts& starts);
// The blocks of observation i's corner residual, identify_cost.h's order.
std::vector<BlockRef> CornerBlockRefs(const IdentifyProblem& p, int observation);

// Step 2: the whitened information at x (layout order) and joint offsets dq (per frame), from the
// corners with include[i] (all when null). Throws IdentifyError when a corner falls behind its camera.
// The frames are eliminated on `threads` threads; the result depends on their number only by rounding.
WhitenedInformation ComputeWhitenedInformation(const IdentifyProblem& p, const Eigen::VectorXd& x,
                                               const std::vector<Eigen::VectorXd>& dq, double pixel_sigma,
                                               const Eigen::VectorXd& joint_sigma, const std::vector<bool>* include,
                                               int threads = 1);

// Step 2, one frame: its corners `corners` (indices into data.observations, all of frame f) and
// the frame's joint-reading prior, with δq_f eliminated. r (n × n) are the rows the frame adds to
// the reduced system in square-root form: the information of frames is additive, Σ_f rᵀr, so a
// capture planner (calib/capture_plan.h) can weigh candidate frames with the identification's
// own Jacobian. a = R_qq⁻¹ and x = R_qq⁻¹·R_qg are what variance-component estimation needs.
struct FrameInformation {
  Eigen::MatrixXd r, a, x;
  double pixel_square = 0;  // Σ |r|² over the corners (px²)
  int pixel_rows = 0;
  int extra_rows = 0;       // rows of the frame's extra terms
  double extra_square = 0;  // Σ of their whitened squared residuals (σ given)
};
FrameInformation ComputeFrameInformation(const IdentifyProblem& p, int frame, const std::vector<int>& corners,
                                         const Eigen::VectorXd& x, const Eigen::VectorXd& dq_frame, double pixel_sigma,
                                         const Eigen::VectorXd& joint_sigma);

// The physical range b of every parameter (Estimability::gauge_bound): 5° and 10 mm for link
// errors, 10° and 20 mm for mounts and tools, 20° and 200 mm for the target and devices, 100 px / 1
// for intrinsics.
Eigen::VectorXd GaugeBound(const IdentifyLayout& layout);

// Residuals of every corner at x and the frames' local vectors dq (px; ok[i] false where the
// point is behind the camera or the observation is not used).
struct CornerResiduals {
  std::vector<Eigen::Vector2d> residuals;
  std::vector<bool> ok;
};
CornerResiduals EvaluateCorners(const IdentifyProblem& p, const Eigen::VectorXd& x, const std::vector<Eigen::VectorXd>& dq);

// One line per pose that takes up null directions of link errors (IdentificationResult::absorbed):
// "the pose of static camera 'cam' (mount[cam]) absorbs dd[pan], dtheta[pan]".
// Pose blocks: "the pose of device 'tracker' (device[tracker])", "the mount of tool 'nest' on link 'el' (tool[nest])".
std::vector<std::string> DescribeAbsorption(const Head& head, const std::vector<TargetMount>& targets,
                                            const IdentifyLayout& layout, const IdentifiabilityAnalysis& analysis);

// Cluster-robust ("sandwich") covariance of the global parameters: Σ·M·Σ, Σ = `covariance` (the
// model's, the pseudo-inverse of the whitened information at x, dq) and M = G/(G−1)·Σ_c s_c·s_cᵀ
// over G clusters, s_c = J̃_cᵀ·r_c the whitened score of cluster c with the frame's local
// parameters profiled out (J̃_c = J_g − J_l·R_ll⁻¹R_lg). A cluster is the corners of one feature
// (tag) in one image; each extra term and each frame's joint priors are clusters of their own.
// It needs no pixel σ and stays honest when errors are correlated within a cluster (not between).
Eigen::MatrixXd ClusterRobustCovariance(const IdentifyProblem& p, const Eigen::VectorXd& x,
                                        const std::vector<Eigen::VectorXd>& dq, double pixel_sigma,
                                        const Eigen::VectorXd& joint_sigma, const std::vector<bool>* include,
                                        const Eigen::MatrixXd& covariance);

// Variance-component estimation: updates the σ not given in `options` from `info` (computed with
// `noise`'s current σ); returns the largest relative change of a σ.
double UpdateNoise(const WhitenedInformation& info, const Estimability& estimability, const IdentifyOptions& options,
                   NoiseModel* noise);

// The start pose of target 0 (static): cv::solvePnP in the (frame, camera) with the most corners,
// through the nominal kinematics. Throws IdentifyError when no view has 4 corners.
Eigen::Isometry3d StartTargetPose(const CaptureData& data);
// Every target's start (see TargetStarts); a free target gets one per frame in which some camera
// sees 4 or more of its corners (the other frames' corners of it are skipped by the problem).
TargetStarts StartTargetPoses(const CaptureData& data, const std::vector<TargetMount>& targets);

}  // namespace avs
