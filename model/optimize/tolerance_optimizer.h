#pragma once
// The cheapest tolerance plan that meets a depth-accuracy requirement (issue 5; the paper's
// Section 4 step 12 done directly instead of by trial and error).
//
// Decision variables. Every free feature of the plan (Feature::free) is a variable; features
// with the same Feature::tie share one, and a part's feature applies to every link of the part
// (the symmetric branches of Section 4 step 9). A variable's range is [lower, upper]:
//   lower  the largest δa of its priced features (the tightest economic tolerance);
//   upper  the smallest Feature::rough of its features (the loosest tolerance rough machining
//          holds), or, when none gives one, the smallest δb of its priced features.
// Angular variables are in rad, their cost models see rad × CostConversion's reference length.
// A variable none of whose features is priced has nothing to trade: it is held at its upper
// bound (it needs a rough value). Non-free features keep the plan's tolerance.
//
// Cost. Σ over priced features of quantity × (angular factor) × g(δ) with g of the feature's
// cost model below δb and 0 at or above δb (ComputePlanCost's rules). Within one "branch" of a
// variable (an interval between consecutive δb's of its features) the cost is convex, so the
// problem for a fixed choice of branches is convex; the choice of branches (fine or rough
// machining per feature) is made by branch and bound (see docs/optimization.md).
//
// Constraints, first-order model, at every evaluation point i (configuration × image point of
// the optimisation domain; points behind a camera or degenerate are left out as in sweeps),
// with g_e = ∂P/∂e_e and t_e the tolerance of link-error entry e:
//   paper        |Σ_e g_e t_e| ≤ r_i                      (every error at its + sign)
//   worst        max over signs |Σ_e s_e g_e t_e| ≤ r_i    (= max over unit u of Σ_e |u·g_e| t_e,
//                                                          enforced by supporting cuts)
//   statistical  k·sqrt(Σ_e |g_e|² t_e²) ≤ r_i            (k times the RSS stack)
// where r_i = (relative·|P^N_i| + absolute) · bound_scale_i. All three are convex in t.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "model/head.h"
#include "model/progress.h"
#include "model/sweep.h"
#include "model/sweep_domain.h"
#include "model/tolerance_plan.h"

namespace avs::optimize {


struct Requirement {
  StudyMode mode = StudyMode::kPaper;
  double relative = 0;            // fraction of the range |P^N|
  double absolute_mm = 0;         // mm, added to the relative part
  double statistical_factor = 1;  // k of the statistical mode (e.g. z_p / 3 for σ = t/3)
  double Bound(double range_mm) const { return relative * range_mm + absolute_mm; }
};

struct ToleranceVariable {
  std::string label;                          // the tie name, or "dalpha[vergence]"
  std::vector<std::pair<int, int>> features;  // (part, parameter)
  bool angular = false;                       // rad (else mm)
  bool priced = false;
  double lower = 0, upper = 0;                // rad or mm
  // Branch boundaries: lower, every δb of its priced features inside (lower, upper], upper.
  // Branch b is [points[b], points[b+1]].
  std::vector<double> points;
  int NumBranches() const { return static_cast<int>(points.size()) - 1; }
};

struct EvaluationPoint {
  uint32_t configuration = 0, point = 0;  // configuration and study point of the domain
  double range = 0;            // |P^N|, mm
  Eigen::Matrix3Xd gradient;   // G = ∂P/∂e at the point, 3 × num_errors
  // The first-order constraint at this point is error ≤ bound_scale · r_i. Verification sets it
  // below 1 where the exact (or another) model exceeds the first-order error, so that the
  // first-order optimum meets the requirement in that model (optimize/plan_search.h).
  double bound_scale = 1;
};

struct ToleranceProblem {
  TolerancePlan plan;                     // the plan optimised (a copy)
  std::vector<ToleranceVariable> variables;
  std::vector<int> variable_of_error;     // per link-error entry: its variable, or -1 (fixed)
  Eigen::VectorXd fixed_tolerances;       // per entry: the plan's tolerance (0 for free entries)
  std::vector<EvaluationPoint> points;
  Coverage coverage;                      // of the domain: what was left out and why

  int num_variables() const { return static_cast<int>(variables.size()); }
  // The link-error tolerance vector (model/head.h order) for variable values x.
  Eigen::VectorXd Tolerances(const Eigen::VectorXd& x) const;
  // The plan with variable values x (name and description replaced).
  TolerancePlan PlanWith(const Eigen::VectorXd& x, const std::string& name, const std::string& description) const;
  // ComputePlanCost of that plan.
  double Cost(const Eigen::VectorXd& x) const;
};

// The variables of a plan (no sweep). Throws std::invalid_argument naming the feature when a free
// feature cannot be bounded (no cost model and no rough value), when tied features mix angles
// and lengths, or when a range is empty.
void BuildVariables(const Head& head, const TolerancePlan& plan, ToleranceProblem* problem);

// Variables plus the evaluation points of the domain (first-order gradients).
ToleranceProblem BuildProblem(const Head& head, const SweepDomain& domain, const TolerancePlan& plan,
                              int threads, const ProgressFn& progress = {});

// |E| (mm) at one evaluation point for link-error tolerances t (first order, in the mode).
double PointError(const EvaluationPoint& point, const Requirement& requirement, const Eigen::VectorXd& tolerances);

// |E| (mm) at every evaluation point for link-error tolerances t, first-order model, in the mode
// (statistical: k·RSS).
std::vector<double> PointErrors(const ToleranceProblem& problem, const Requirement& requirement,
                                const Eigen::VectorXd& tolerances, int threads = 1);

struct OptimizeOptions {
  double gap = 1e-9;            // relative duality-gap target of every convex solve
  double prune = 1e-7;          // a node is pruned when its bound ≥ incumbent·(1 − prune)
  int max_nodes = 1 << 16;
  int max_newton = 2000;        // Newton steps per convex solve (BarrierOptions::max_newton)
  int max_cut_rounds = 60;      // worst mode
  double cut_tolerance = 1e-7;  // worst mode: accepted violation of max_i error_i / r_i − 1
  int threads = 0;
};

struct BindingPoint {
  size_t point = 0;          // index into problem.points
  double ratio = 0;          // error / bound at the optimum
  double multiplier = 0;     // its Lagrange multiplier (sum over its cuts in the worst mode)
};

struct VariableReport {
  double value = 0;          // rad or mm
  int branch = 0;            // index into points: [points[b], points[b+1]]
  bool rough_branch = false; // every priced feature at or above its δb (no fine-machining cost)
  double cost = 0;           // its features' cost at value
  double cost_slope = 0;     // d cost / d value (per rad or mm; ≤ 0)
  // The bounds of its branch (points[branch], points[branch + 1]): whether the value sits on one,
  // and their multipliers, −d cost / d bound for the lower and d cost / d bound for the upper
  // (per rad or mm): what moving that bound would save.
  double multiplier_lower = 0, multiplier_upper = 0;
  bool at_lower = false, at_upper = false;
};

struct OptimizeResult {
  bool feasible = false;
  // min over the variables' ranges of max_i error_i / r_i (1 = just meets the requirement), and
  // the variable values that reach it: the best the ranges allow.
  double best_ratio = 0;
  Eigen::VectorXd best_x;
  Eigen::VectorXd x;              // the optimum
  double cost = 0;                // ComputePlanCost of the optimal plan
  double lower_bound = 0;         // global lower bound on the cost (branch and bound)
  double duality_gap = 0;         // of the convex solve at the optimum's branches
  double kkt_residual = 0;
  double max_ratio = 0;           // max_i error_i / r_i at the optimum (optimisation points)
  double max_relative = 0;        // max_i error_i / |P^N_i| at the optimum
  size_t argmax_point = 0;
  // d cost / d s when every bound r_i is scaled by s (at s = 1); divide by the requirement to get
  // d cost per unit of requirement. ≤ 0.
  double dcost_dscale = 0;
  std::vector<VariableReport> variables;
  std::vector<BindingPoint> binding;  // by multiplier, descending
  int nodes = 0, convex_solves = 0, cuts = 0, newton_steps = 0;
  // Nodes whose convex solve ended (step budget, stall) neither feasible nor proved infeasible:
  // not pruned, and the global lower bound holds without them (it is weaker). 0 normally.
  int unresolved_nodes = 0;
  // Not feasible: whether that is proved (the root's Phase I bound, see BarrierResult) or only
  // the best the solver reached (best_ratio is then an upper estimate of the best reachable).
  bool infeasible_proved = false;
};

OptimizeResult OptimizeTolerances(const ToleranceProblem& problem, const Requirement& requirement,
                                  const OptimizeOptions& options = {});

}  // namespace avs::optimize
