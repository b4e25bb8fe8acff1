#pragma once
// From an optimum of the first-order problem to a plan a drawing can carry that provably meets the
// requirement on the study grid (issue 11 §2): the verify → refine → correct → round loop that
// `avs optimize` runs, and the cost-versus-accuracy curve. Method: docs/optimization.md.
//
// The optimiser (tolerance_optimizer.h) solves the first-order model on a coarse grid. A plan is
// accepted only when, on the study's (verification) grid, (a) the first-order model, (b) the exact
// perturbed kinematics and (c) the chosen --model all keep error / requirement ≤ 1 + 1e-6 at every
// evaluated point, for the ROUNDED tolerances. Each round that fails:
//   refine   every study-grid point that violates (a) is added to the optimisation points;
//   correct  every study-grid point where (b) or (c) exceeds the requirement is added (or kept)
//            with its first-order bound scaled by s_i = min(s_i, e1_i / em_i · (1 − 1e-4)), e1 and
//            em its first-order and model errors at the current plan: the first-order constraint
//            then stands in for the model's at that point. s_i only decreases, so the rounds
//            tighten monotonically; they stop when the study grid holds (verified) or after
//            max_rounds (not verified: no plan file is written).
//   round    the optimum is rounded down to the drawing steps within its machining branch
//            (RoundTolerances), and the rounded plan is what is verified, reported and written.
//   tighten  when nothing above applies (only rounding breaks it), every bound is scaled by
//            1 / violation and the problem solved again.
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "model/optimize/tolerance_optimizer.h"
#include "model/sweep.h"

namespace avs::optimize {

// Tolerances a drawing can carry: multiples of a step per kind (rad, mm; 0: not rounded).
struct Rounding {
  double angle_step = 0;   // rad
  double length_step = 0;  // mm
};

// The optimum's values rounded down to multiples of the steps, within each variable's branch
// (VariableReport::branch: below a δb the fine-machining cost would start). When rounding down
// leaves the branch, the next multiple up inside it (looser: the verification loop then corrects
// the others); when the branch holds no multiple, the value itself.
Eigen::VectorXd RoundTolerances(const ToleranceProblem& problem, const OptimizeResult& optimum, const Rounding& rounding);

// A sweep of link-error tolerances t in the mode: paper (+ signs), worst, or statistical (Monte
// Carlo with normal errors, σ = t/3, the given percentile). The worst-sign search runs only in the
// worst mode.
SweepResult ModeSweep(const Head& head, const SweepDomain& domain, const Eigen::VectorXd& t, StudyMode mode,
                      ErrorModel model, const MonteCarloOptions& monte_carlo, int threads,
                      const ProgressFn& progress = {});
// The mode's per-record error (mm): |E| of the + signs, worst, or the Monte Carlo percentile.
double ModeError(const ConfigurationRecord& record, StudyMode mode);
// max over evaluated records of ModeError / requirement bound (argmax: its record index).
double SweepRatio(const SweepResult& result, StudyMode mode, const Requirement& requirement,
                  size_t* argmax = nullptr);
// max over the problem's points of the first-order error / requirement bound (bound_scale ignored).
double MaxRatio(const ToleranceProblem& problem, const Requirement& requirement, const Eigen::VectorXd& tolerances,
                int threads, size_t* argmax = nullptr);

inline constexpr double kAcceptRatio = 1 + 1e-6;  // cutting planes stop at 1e-7, solves at ~1e-8

struct PlanSearchOptions {
  ErrorModel model = ErrorModel::kFirstOrder;  // the model the user asked for (exact is always checked)
  MonteCarloOptions monte_carlo;               // statistical mode: samples (> 0), percentile, seed
  OptimizeOptions optimize;
  Rounding rounding;
  int max_rounds = 25;
  std::function<void(const std::string&)> log;                    // one line per round (optional)
  std::function<ProgressFn(const std::string&)> progress_for;     // a progress callback per sweep (optional)
};

struct Verification {
  double first_order = 0, model = 0, exact = 0;  // max error / requirement on the study grid
  size_t argmax_exact = 0;                       // record of exact_sweep
  SweepResult exact_sweep;
  double Worst() const { return std::max({first_order, model, exact}); }
  bool Holds() const { return Worst() <= kAcceptRatio; }
};

struct PlanSearchResult {
  bool feasible = false;        // the first solve found a plan within the variables' ranges
  bool verified = false;        // the final plan holds on the study grid (Verification::Holds)
  ToleranceProblem problem;     // the optimisation problem, with the points the rounds added
  size_t coarse_points = 0;     // problem.points[0, coarse_points) are the optimisation grid's
  ToleranceProblem study;       // the study grid's first-order points
  OptimizeResult optimum;       // the last solve (unrounded)
  Eigen::VectorXd x;            // the plan's variable values: rounded, verified when `verified`
  double cost = 0;              // problem.Cost(x)
  Verification verification;    // of x
  int rounds = 0, refinements = 0, corrections = 0;
  size_t added_points = 0, corrected_points = 0;
};

PlanSearchResult FindVerifiedPlan(const Head& head, const SweepDomain& optimisation, const SweepDomain& study,
                                  const TolerancePlan& plan, const Requirement& requirement,
                                  const PlanSearchOptions& options);

// The cost-accuracy curve: the cheapest plan (first order, the problem's points) for the
// requirement scaled by each factor, with its error on the problem and on `study` (first order).
struct CurvePoint {
  double scale = 1;  // of the requirement
  bool feasible = false;
  OptimizeResult optimum;
  double ratio_optimisation = 0, ratio_study = 0;  // error / scaled requirement
};
// optimum_at_1 (optional): OptimizeTolerances(problem, requirement, options), already computed
// (avs optimize's search ends with it): the point of scale 1 takes it instead of solving again.
std::vector<CurvePoint> CostAccuracyCurve(const ToleranceProblem& problem, const ToleranceProblem& study,
                                          const Requirement& requirement, const std::vector<double>& scales,
                                          const OptimizeOptions& options, const ProgressFn& progress = {},
                                          const OptimizeResult* optimum_at_1 = nullptr);
// Factors for `points` curve points from just above the best reachable ratio to the cheapest
// plan's ratio (capped), plus 1, sorted.
std::vector<double> CurveScales(const ToleranceProblem& problem, const Requirement& requirement, double best_ratio,
                                int points, int threads);

}  // namespace avs::optimize
