#pragma once
// A small log-barrier interior-point method (Boyd & Vandenberghe, Convex Optimization, ch. 11)
// for the tolerance-allocation problems of avs optimize:
//
//   minimise   Σ_j f_j(x_j)                      separable, convex, twice differentiable
//   subject to h_i(x) ≤ 0,  i = 1..m              each h_i one of the two convex forms below
//              l_j ≤ x_j ≤ u_j
//
//   quadratic  h(x) = (|A·x + b|² + c) / r² − 1    (A: rows × n; the paper mode's |E| ≤ r and
//                                                   the statistical mode's RSS ≤ r, squared)
//   linear     h(x) = (a·x + b) / r − 1             (the worst mode's supporting cuts)
//
// Phase I minimises s subject to h_i(x) ≤ s over the box: its optimum s* says how far the
// requirement is from reachable (s* > 0: infeasible; min over x of max_i h_i). Phase II follows
// the central path from the Phase I point. At a centred point x*(t) the multipliers
// λ_i = 1/(t·(−h_i)) are dual feasible and the duality gap is exactly (m + 2·n)/t (box terms
// included). The certificate returned does not assume the point is centred (a solve that ran out
// of steps or stalled is not): for those λ ≥ 0 the dual function is bounded below by the
// Lagrangian's tangent plane minimised over the box (objective_bound below), a lower bound on the
// optimum valid at any strictly feasible point. Likewise an infeasible answer says whether it is
// proved (a convex combination of the h_i is > 0 everywhere in the box) or only not disproved.
//
// Everything is dense (n is the number of free tolerances, a few dozen at most); variables are
// scaled to [0, 1] inside. A variable with l_j = u_j is held fixed.
#include <Eigen/Core>
#include <functional>
#include <vector>

namespace avs::optimize {

struct ConvexConstraint {
  bool linear = false;
  Eigen::MatrixXd A;  // quadratic: rows × n
  Eigen::VectorXd b;  // quadratic: rows
  double c = 0;       // quadratic: constant added to |A x + b|²
  Eigen::VectorXd a;  // linear: n
  double b0 = 0;      // linear: constant
  double r = 1;       // the bound (> 0)

  double Value(const Eigen::VectorXd& x) const;  // h(x)
};

// f_j(x) and its first two derivatives (value, slope, curvature ≥ 0).
using SeparableCost = std::function<void(int j, double x, double* f, double* df, double* d2f)>;

struct BarrierProblem {
  Eigen::VectorXd lower, upper;             // box, lower <= upper
  SeparableCost cost;                       // may be empty in Phase I-only use
  std::vector<ConvexConstraint> constraints;
};

struct BarrierOptions {
  double gap = 1e-9;        // stop when the duality gap is below gap·max(1, |objective|)
  double mu = 20;           // barrier parameter growth per outer iteration
  int max_newton = 2000;    // over all centring steps
  bool phase1_only = false; // stop after Phase I (best reachable max_i h_i)
  // Unless phase1_only: Phase I stops as soon as a lower bound on min max_i h_i (a convex
  // combination of the h_i, from the barrier's weights, minimised over the box) proves it > 0.
  // Same answer (infeasible), far fewer steps on a hopeless node; false: run to the step budget.
  bool prove_infeasible = true;
};

struct BarrierResult {
  bool feasible = false;    // Phase I found max_i h_i < 0 (strictly)
  double phase1 = 0;        // min over the box of max_i h_i (or an upper estimate when feasible
                            // and Phase I stopped early: any value < 0 proves feasibility)
  bool phase1_converged = false;
  // Not feasible, and proved so: min over the box of max_i h_i ≥ −1e-10 (a lower bound from the
  // Phase I weights, or the exact value when nothing is free). False with feasible false: the
  // step budget ran out or the solve stalled before either was shown, and the caller must not
  // treat the problem as infeasible.
  bool infeasible_proved = false;
  Eigen::VectorXd x;        // Phase II optimum (or the Phase I point when infeasible)
  double objective = 0;
  // A lower bound on the optimum (feasible only): with λ_i = 1/(t·(−h_i)) at the returned point y
  // (any strictly feasible y, centred or not), L(y) + Σ_k min(−∂_k L·y_k, ∂_k L·(1 − y_k)) in the
  // scaled box, L = f + Σ λ_i h_i (convexity: L lies above its tangent plane; min over the box
  // of L ≤ the optimum). At a centred point it is objective − about (m + n)/t.
  double objective_bound = 0;
  double duality_gap = 0;   // objective − objective_bound: the certified gap
  double kkt_residual = 0;  // |∇f + Σ λ_i ∇h_i − μ_l + μ_u|_∞ in scaled variables, divided
                            // by max(1, |objective|)
  Eigen::VectorXd lambda;   // per constraint, ≥ 0
  Eigen::VectorXd lambda_lower, lambda_upper;  // box multipliers (x units: d objective / d bound)
  int newton_steps = 0;
  bool converged = false;
};

BarrierResult SolveBarrier(const BarrierProblem& problem, const BarrierOptions& options = {});

}  // namespace avs::optimize
