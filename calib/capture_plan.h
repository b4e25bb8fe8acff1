#pragma once
// Capture planning (`avs plan-capture`, issue 14): which joint positions, how many frames, and
// which tolerances a capture can verify, before a single image is taken.
//
// One model. A candidate joint position becomes a frame of a CaptureData whose corners are the
// ones the cameras would see (calib/simulate.h VisibleTags: the rule `avs simulate` selects
// frames by, at the nominal head and the designed target placement), and its information is
// `avs identify`'s own: BuildIdentifyProblemAt + ComputeFrameInformation (calib/identify.h),
// i.e. the M1..M4 residual Jacobian, whitened by the pixel σ, with the frame's joint-reading
// offsets eliminated against their prior (errors in variables). Frames add information
// (Σ_f r_fᵀ r_f), so any subset of candidates is judged exactly as identify would judge the
// same frames: AnalyseEstimability with identify's gauge bound decides what is measured, its
// pseudo-inverse gives σ, EstimableCombinations the combinations, UpdateNoise the redundancy
// the variance components would rest on.
//
// Decidable. A part's verdict (calib/as_built.h) can be PASS only if every toleranced error of
// the part is measured on its own and |x̂| + kσ ≤ tol, k the two-sided normal quantile of the
// confidence; FAIL needs no σ bound (a large enough error always fails). So an error is
// DECIDABLE when it is measured on its own and k·σ < tol (some estimate passes), a part when
// all its toleranced errors are and the noise model would be trusted; otherwise the verdict can
// only be FAIL or UNDETERMINED whatever the head. The planning target is therefore
// max_i σ_i / tol_i < 1/k (0.51 at 95 %).
//
// Selection (SelectFrames): minimise max_i σ_i²/tol_i² over the toleranced errors that every
// candidate together measures. Relaxation: each candidate gets a weight w_f ∈ [0, 1], Σ w_f = N,
// information M(w) = Σ w_f A_f (reduced to the estimable subspace, plus a ridge ε·I that only
// lowers σ); g_i(w) = a_iᵀ M(w)⁻¹ a_i / tol_i² is convex in w (a matrix-fractional function), so
// is max_i g_i. Frank-Wolfe on the smooth p-norm (Σ g_i^p)^{1/p} (p = 32). Lower bound: for any
// λ in the simplex, Σ λ_i g_i ≤ max_i g_i and is convex, so min max g ≥ Σλ_i g_i(w) +
// min_s ⟨∇Σλg(w), s − w⟩ (s a vertex: N candidates); every integer N-subset is a feasible w,
// hence sqrt of the best such bound is a lower bound on max σ/tol of ANY N frames of the
// candidates. Rounding: greedy on the relaxed weights' support, then 1-swaps; the achieved max
// σ/tol is recomputed exactly (identify's rule, no ridge) and reported beside the bound.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <string>
#include <vector>

#include "calib/identify.h"
#include "calib/simulate.h"
#include "calib/target.h"
#include "model/head.h"
#include "model/progress.h"
#include "model/tolerance_plan.h"

namespace avs::calib {

// What the planner knows before the head is built: the nominal head, the target and where it
// stands, the cameras, and when a tag counts as seen.
struct PlanScene {
  const Head* head = nullptr;  // nominal; not owned, must outlive everything made from the scene
  Target target;
  Eigen::Isometry3d base_from_target = Eigen::Isometry3d::Identity();  // mm
  std::vector<CameraIntrinsics> intrinsics;  // per camera
  VisibilityRule visibility;
  int min_tags = 1;   // a candidate is kept only when every camera sees at least this many tags
  std::string name;   // the placement, for reports (e.g. its file)
};
// The scene of a simulation configuration (its head, target, placement, cameras, selection rule).
PlanScene SceneFromSimulation(const SimulationConfig& config);

// The noise identify would model: pixel σ per axis (px) and each joint reading's σ (rad, mm).
struct PlanNoise {
  double pixel_sigma = 0.1;
  Eigen::VectorXd joint_sigma;
};

// Every candidate frame's share of the identification's information.
struct CandidateInformation {
  IdentifyLayout layout;
  Eigen::VectorXd gauge_bound;              // identify's (GaugeBound)
  PlanNoise noise;
  std::vector<Eigen::VectorXd> joints;      // per kept candidate (rad, mm)
  std::vector<int> source;                  // per kept candidate: its index in the list given
  std::vector<int> corners;                 // per kept candidate: corners seen, all cameras
  std::vector<FrameInformation> frames;     // per kept candidate: r (n × n), a, x
  int rejected = 0;                         // candidates the visibility rule dropped
  int size() const { return static_cast<int>(frames.size()); }
};

// The linearisation point of a scene: the layout's start vector (nominal head: link errors,
// mount and target corrections 0, intrinsics the scene's).
Eigen::VectorXd NominalPoint(const PlanScene& scene, bool estimate_intrinsics);

// The corners each candidate shows at the linearisation point x (layout order: link errors and
// mount corrections applied, target D(δ)·base_from_target), as a CaptureData whose pixels are the
// exact projections (no noise). kept[i] = index in `joints` of frame i.
CaptureData PredictedObservations(const PlanScene& scene, const std::vector<Eigen::VectorXd>& joints,
                                  const Eigen::VectorXd& x, bool estimate_intrinsics, std::vector<int>* kept);

// The information of every frame of `data` (its observations as given), linearised at x with
// the target's start pose `base_from_target`: identify's Jacobian, nothing else.
CandidateInformation InformationOfCapture(const CaptureData& data, const Eigen::Isometry3d& base_from_target,
                                          const Eigen::VectorXd& x, const PlanNoise& noise, bool estimate_intrinsics);

// PredictedObservations + InformationOfCapture (x empty: NominalPoint). Progress per candidate.
// max_kept > 0: stop once that many candidates are kept (in the order given; memory is n² per kept one).
CandidateInformation EvaluateCandidates(const PlanScene& scene, const std::vector<Eigen::VectorXd>& joints,
                                        const PlanNoise& noise, bool estimate_intrinsics,
                                        const Eigen::VectorXd& x = Eigen::VectorXd(), const ProgressFn& progress = {},
                                        int max_kept = 0);

// Candidate joint positions: a full grid with levels[j] values per joint, evenly over the joint's
// range (ends included; 1 level: the middle). Throws std::invalid_argument for a level < 1.
std::vector<Eigen::VectorXd> GridCandidates(const Head& head, const std::vector<int>& levels);

// `count` positions drawn uniformly over the joint ranges, the draws of `avs simulate` for the
// same seed (model/random.h CounterUniform, stream kStreamCandidates): what a head whose cameras
// see the target only from a thin region of joint space (TRICLOPS' converging vergences) needs.
std::vector<Eigen::VectorXd> RandomCandidates(const Head& head, int count, uint64_t seed);
// A grid with explicit ranges: levels[j] values over [lower[j], upper[j]] (rad, mm; clamped to
// the joint limits by the caller's check).
std::vector<Eigen::VectorXd> GridCandidates(const Head& head, const std::vector<int>& levels,
                                            const Eigen::VectorXd& lower, const Eigen::VectorXd& upper);

struct PlanOptions {
  double confidence = 0.95;
  // Will identify be given the joint-reading σ (--joint_noise)? If not it estimates them, and
  // a σ estimated from a redundancy below min_redundancy is not trusted (no verdict at all).
  bool joint_noise_given = false;
  double rank_tolerance = 1e-8;  // identify's
  double min_redundancy = 8;     // identify's
};

struct ErrorPrediction {
  int index = 0;               // link error (model/head.h order)
  std::string label;
  double tolerance = 0;        // rad, mm; 0: not toleranced
  bool measured = false;       // estimable on its own (identify's rule)
  double sigma = std::numeric_limits<double>::quiet_NaN();
  double ratio = std::numeric_limits<double>::infinity();  // σ / tol (toleranced, measured)
  bool decidable = false;      // toleranced, measured and k·σ < tol
  std::string weak;            // unmeasured: what it trades with and what would close it
};

struct PartPrediction {
  std::string name;
  bool decidable = false;
  double worst_ratio = 0;      // max σ/tol over the part's toleranced errors (inf: one unmeasured)
  std::string reason;          // why not decidable, one line ("" when decidable)
};

struct CapturePrediction {
  std::vector<int> frames;     // candidate indices
  int corners = 0;
  double k = 0;                // two-sided normal quantile of the confidence
  std::vector<ErrorPrediction> errors;           // every link error
  std::vector<EstimableCombination> combinations;  // value 0 (no data yet), σ predicted
  std::vector<PartPrediction> parts;             // with a plan
  NoiseModel noise;            // the redundancies identify's variance components would rest on
  bool trusted = true;         // the noise model would be trusted (see PlanOptions)
  double max_ratio = 0;        // over `targets` (see SelectFrames); inf when one is unmeasured
  int decidable_parts = 0;
  bool all_decidable = false;  // every part that some capture of this kind could decide is decided
};

// The prediction for the frames `frames` (indices into info), with the tolerances of `plan`
// (nullptr: no tolerances, σ only). `targets`: link errors whose σ/tol enter max_ratio (empty:
// every toleranced one).
CapturePrediction PredictCapture(const CandidateInformation& info, const std::vector<int>& frames, const Head& head,
                                 const TolerancePlan* plan, const PlanOptions& options,
                                 const std::vector<int>& targets = {});

struct SelectOptions {
  int iterations = 300;        // Frank-Wolfe iterations
  double p = 32;               // the smooth max
  int swap_passes = 3;
  double ridge = 1e-9;         // relative to one average candidate's information
};

// What every candidate together can and cannot measure, for a plan's tolerances.
struct Reach {
  std::vector<int> targets;    // toleranced link errors measured by all candidates together
  std::vector<int> never;      // toleranced link errors no subset of the candidates measures, and
                               // those toleranced at 0 (no measurement shows an error is exactly 0)
  std::vector<std::string> never_why;  // per `never`: what it trades with, what would close it
  Eigen::VectorXd best_sigma;  // per link error: σ with every candidate (NaN: unmeasured)
};
Reach AnalyseReach(const CandidateInformation& info, const Eigen::VectorXd& tolerance, const PlanOptions& options);

struct Selection {
  std::vector<int> chosen;     // candidate indices, ascending
  double achieved = 0;         // exact max σ_i/tol_i over reach.targets at `chosen`
  double bound = 0;            // no N candidates give a max σ/tol below this (relaxation)
  double relaxed = 0;          // the relaxation's max σ/tol at its last iterate (>= bound)
  int iterations = 0;
};
// N candidates minimising max σ_i/tol_i over `targets` (method and guarantee: top of the file).
// Throws std::invalid_argument when n is not in [1, info.size()] or targets is empty.
Selection SelectFrames(const CandidateInformation& info, const Eigen::VectorXd& tolerance,
                       const std::vector<int>& targets, int n, const PlanOptions& options,
                       const SelectOptions& select = {});

// The exact max σ/tol (identify's rule) of a subset, over `targets` (inf when one is unmeasured).
double MaxSigmaRatio(const CandidateInformation& info, const std::vector<int>& frames, const Eigen::VectorXd& tolerance,
                     const std::vector<int>& targets, const PlanOptions& options);

// The inverse question: the smallest N whose plan decides every error of reach.targets (k·σ <
// tol, noise trusted), and the smallest N the relaxation bound does not exclude.
struct SmallestCapture {
  bool possible = false;       // false: even every candidate together does not decide them all
  int frames = 0;              // the smallest N found (a plan exists: `plan`)
  int lower_bound = 0;         // no capture of fewer frames from these candidates can (bound)
  Selection plan;
  std::string why;             // when not possible: which errors stay open and why
};
SmallestCapture FindSmallestCapture(const CandidateInformation& info, const Head& head, const TolerancePlan& plan,
                                    const PlanOptions& options, const SelectOptions& select = {},
                                    const ProgressFn& progress = {});

// Baselines a plan is compared with (docs/capture-planning.md, the report):
// avs simulate's choice: farthest-point sampling in joint space scaled by each joint's range,
// starting from the candidate with the most corners (calib/simulate.cc).
std::vector<int> FarthestPointSubset(const CandidateInformation& info, const Head& head, int n);
// A regular grid of n positions: the coarsest full grid (k levels per joint) with at least n
// positions the cameras see, thinned to n evenly by index. Throws std::runtime_error when even
// 12 levels per joint do not give n.
std::vector<Eigen::VectorXd> RegularGridPositions(const PlanScene& scene, int n);

// The joint list: the plan as a capture script reads it, and what --joints_file reads.
//   # comment lines
//   frame pan tilt left_vergence right_vergence      <- header: `frame`, then joint names
//   f000 -12.5 3 0.25 -0.25                          <- deg (revolute), mm (prismatic)
// The header may list the joints in any order; every joint of the head once. Values inside the
// joint limits. Errors name the file, line and what was expected (io::InputError).
std::string FormatJointList(const Head& head, const std::vector<Eigen::VectorXd>& joints, const std::string& comment);
std::vector<Eigen::VectorXd> ParseJointList(const std::string& text, const std::string& name, const Head& head);
std::vector<Eigen::VectorXd> LoadJointList(const std::string& path, const Head& head);

// The manifest skeleton: a simulation configuration (calib/simulate.h) of the placement with the
// planned frames as `joints:` and the truth drawn within plan `plan_name` of `plan_path`, which
// `avs simulate --sim_config=<it>` renders as it stands. Paths are written relative to out_dir.
// encoder_noise_sigma: rad, added to revolute readings by the simulation.
std::string FormatSimulationSkeleton(const SimulationConfig& placement, const std::string& head_path,
                                     const std::string& plan_path, const std::string& plan_name,
                                     const std::vector<Eigen::VectorXd>& joints, double encoder_noise_sigma,
                                     const std::string& out_dir, const std::string& description);

}  // namespace avs::calib
