// avs optimize's numeric core: the barrier solver on problems with known answers, and the
// tolerance optimiser against brute-force enumeration on small TRICLOPS problems (two or three
// free tolerances): its cost is never above the best enumerated point and within 0.1 % of it.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>

#include <algorithm>

#include "model/depth_error.h"
#include "model/io/head_file.h"
#include "model/io/plan_file.h"
#include "model/optimize/barrier.h"
#include "model/optimize/plan_search.h"
#include "model/optimize/tolerance_optimizer.h"
#include "model/units.h"
#include "random_head.h"

namespace avs::optimize {
namespace {

// min Σ (x_j − 2)² on the unit disc (as a quadratic constraint) and the box [0, 3]²: the optimum
// is (1/√2, 1/√2).
TEST(Barrier, QuadraticConstraintKnownOptimum) {
  BarrierProblem p;
  p.lower = Eigen::Vector2d(0, 0);
  p.upper = Eigen::Vector2d(3, 3);
  p.cost = [](int, double x, double* f, double* df, double* d2) { *f = (x - 2) * (x - 2), *df = 2 * (x - 2), *d2 = 2; };
  ConvexConstraint c;
  c.A = Eigen::Matrix2d::Identity();
  c.b = Eigen::Vector2d::Zero();
  c.r = 1;
  p.constraints = {c};
  const BarrierResult r = SolveBarrier(p);
  ASSERT_TRUE(r.feasible);
  ASSERT_TRUE(r.converged);
  EXPECT_NEAR(r.x[0], std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(r.x[1], std::sqrt(0.5), 1e-6);
  EXPECT_LT(r.duality_gap, 1e-8);
  EXPECT_LT(r.kkt_residual, 1e-6);
  // KKT: 2(x − 2) + λ·2x = 0 → λ = (2 − x)/x.
  EXPECT_NEAR(r.lambda[0], (2 - std::sqrt(0.5)) / std::sqrt(0.5), 1e-4);
}

// The dual bound is a lower bound whatever the solve did: with any step budget (most of them
// stop the solve far from the centre or in Phase I) it never exceeds the closed-form optimum,
// and a solve that ran to convergence certifies it tightly. Two problems: the unit disc above,
// and min Σ (x_j − 2)² on Σ x_j ≤ 1 (linear) in [0, 3]³, optimum x_j = 1/3, cost 3·(5/3)².
TEST(Barrier, DualBoundHoldsWhateverTheStepBudget) {
  auto square = [](int, double x, double* f, double* df, double* d2) { *f = (x - 2) * (x - 2), *df = 2 * (x - 2), *d2 = 2; };
  BarrierProblem disc;
  disc.lower = Eigen::Vector2d(0, 0);
  disc.upper = Eigen::Vector2d(3, 3);
  disc.cost = square;
  ConvexConstraint c;
  c.A = Eigen::Matrix2d::Identity();
  c.b = Eigen::Vector2d::Zero();
  c.r = 1;
  disc.constraints = {c};
  BarrierProblem simplex;
  simplex.lower = Eigen::Vector3d::Zero();
  simplex.upper = Eigen::Vector3d::Constant(3);
  simplex.cost = square;
  ConvexConstraint l;
  l.linear = true;
  l.a = Eigen::Vector3d::Ones();
  l.r = 1;
  simplex.constraints = {l};
  const std::pair<const BarrierProblem*, double> cases[] = {
      {&disc, 2 * std::pow(2 - std::sqrt(0.5), 2)}, {&simplex, 3 * std::pow(5.0 / 3, 2)}};
  for (const auto& [problem, optimum] : cases) {
    int cut_short = 0;
    for (int budget = 1; budget <= 120; ++budget) {
      BarrierOptions o;
      o.max_newton = budget;
      const BarrierResult r = SolveBarrier(*problem, o);
      if (!r.feasible) {
        EXPECT_FALSE(r.infeasible_proved) << "budget " << budget;  // both problems are feasible
        continue;
      }
      if (!r.converged) ++cut_short;
      EXPECT_LE(r.objective_bound, optimum * (1 + 1e-12)) << "budget " << budget;
      EXPECT_GE(r.objective, optimum * (1 - 1e-12)) << "budget " << budget;
    }
    EXPECT_GT(cut_short, 10);
    const BarrierResult full = SolveBarrier(*problem);
    ASSERT_TRUE(full.converged);
    EXPECT_LT(full.duality_gap, 1e-8);
    EXPECT_GE(full.objective_bound, optimum - 1e-8);
  }
}

// Phase I reports how far an unreachable constraint is: x ≥ 1 in the box, |x| ≤ 0.5.
TEST(Barrier, InfeasibleReportsBestReachable) {
  BarrierProblem p;
  p.lower = Eigen::VectorXd::Constant(1, 1);
  p.upper = Eigen::VectorXd::Constant(1, 2);
  ConvexConstraint c;
  c.linear = true;
  c.a = Eigen::VectorXd::Constant(1, 1);
  c.r = 0.5;
  p.constraints = {c};
  BarrierOptions o;
  o.phase1_only = true;
  const BarrierResult r = SolveBarrier(p, o);
  EXPECT_FALSE(r.feasible);
  EXPECT_NEAR(r.phase1, 1.0, 1e-6);  // x = 1: 1/0.5 − 1
}

// Random convex problems (3-row quadratic and linear constraints, some variables fixed), half of
// them infeasible: proving infeasibility early (BarrierOptions::prove_infeasible) never changes
// a result. Feasible problems give the same bits either way; an infeasible one is infeasible
// either way, its Phase I minimum (phase1_only) is > 0, and the early answer took fewer steps.
TEST(Barrier, ProvingInfeasibilityEarlyChangesNoResult) {
  std::mt19937 rng(1234);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0, 1);
  int feasible = 0, infeasible = 0, proved_early = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 2 + trial % 5, m = 5 + 7 * (trial % 9);
    BarrierProblem p;
    p.lower.resize(n);
    p.upper.resize(n);
    for (int j = 0; j < n; ++j) {
      p.lower[j] = 0.05 + uniform(rng);
      p.upper[j] = (j == 1 && trial % 3 == 0) ? p.lower[j] : p.lower[j] + 2 * uniform(rng);
    }
    p.cost = [](int j, double x, double* f, double* df, double* d2) {
      *f = (1 + j) / x, *df = -(1 + j) / (x * x), *d2 = 2 * (1 + j) / (x * x * x);
    };
    Eigen::VectorXd x0(n);
    for (int j = 0; j < n; ++j) x0[j] = p.lower[j] + uniform(rng) * (p.upper[j] - p.lower[j]);
    // Bounds around the constraint's value at x0: below it (tight) in about half of the problems.
    const double tight = trial % 2 ? 0.4 + 0.5 * uniform(rng) : 1.05 + uniform(rng);
    for (int i = 0; i < m; ++i) {
      ConvexConstraint c;
      if (i % 4 == 3) {
        c.linear = true;
        c.a = Eigen::VectorXd::NullaryExpr(n, [&] { return std::abs(normal(rng)); });
        c.b0 = uniform(rng);
        c.r = (c.a.dot(x0) + c.b0) * (i == 3 ? tight : 1.2 + uniform(rng));
      } else {
        c.A = Eigen::MatrixXd::NullaryExpr(3, n, [&] { return normal(rng); });
        c.b = Eigen::VectorXd::NullaryExpr(3, [&] { return normal(rng); });
        c.c = i % 5 == 0 ? uniform(rng) : 0;
        c.r = std::sqrt((c.A * x0 + c.b).squaredNorm() + c.c) * (i == 0 ? tight : 1.2 + uniform(rng));
      }
      p.constraints.push_back(c);
    }
    BarrierOptions early, late, value;
    late.prove_infeasible = false;
    value.phase1_only = true;
    const BarrierResult a = SolveBarrier(p, early), b = SolveBarrier(p, late);
    // Cut short at any budget, a solve never proves a feasible problem infeasible (x0 is strictly
    // feasible when every bound is above its value there) and its dual bound never exceeds the
    // cost of a point checked feasible here (x0, or the full solve's point).
    bool x0_feasible = true, a_feasible = a.feasible;
    for (const ConvexConstraint& ci : p.constraints) {
      x0_feasible = x0_feasible && ci.Value(x0) < 0;
      a_feasible = a_feasible && ci.Value(a.x) < 0;
    }
    double cheapest = std::numeric_limits<double>::infinity();
    auto total_cost = [&p](const Eigen::VectorXd& x) {
      double sum = 0, f, df, d2;
      for (int j = 0; j < x.size(); ++j) p.cost(j, x[j], &f, &df, &d2), sum += f;
      return sum;
    };
    if (x0_feasible) cheapest = total_cost(x0);
    if (a_feasible) cheapest = std::min(cheapest, total_cost(a.x));
    for (int budget : {1, 2, 4, 8, 16, 32, 64}) {
      BarrierOptions o;
      o.max_newton = budget;
      const BarrierResult r = SolveBarrier(p, o);
      if (x0_feasible || a_feasible) EXPECT_FALSE(r.infeasible_proved) << "trial " << trial << " budget " << budget;
      if (r.feasible) EXPECT_LE(r.objective_bound, cheapest * (1 + 1e-12)) << "trial " << trial << " budget " << budget;
      if (r.infeasible_proved) EXPECT_FALSE(a.feasible) << "trial " << trial << " budget " << budget;
    }
    if (!a.feasible) EXPECT_TRUE(a.infeasible_proved) << "trial " << trial;
    ASSERT_EQ(a.feasible, b.feasible) << "trial " << trial;
    if (a.feasible) {
      ++feasible;
      EXPECT_EQ(a.newton_steps, b.newton_steps) << "trial " << trial;
      EXPECT_TRUE(a.x == b.x) << "trial " << trial;
      EXPECT_EQ(a.objective, b.objective) << "trial " << trial;
      EXPECT_TRUE(a.lambda == b.lambda) << "trial " << trial;
      continue;
    }
    ++infeasible;
    const BarrierResult v = SolveBarrier(p, value);
    EXPECT_GT(v.phase1, 0) << "trial " << trial;
    EXPECT_GE(a.phase1, v.phase1 - 1e-9 * std::max(1.0, std::abs(v.phase1))) << "trial " << trial;
    EXPECT_LE(a.newton_steps, b.newton_steps) << "trial " << trial;
    if (a.newton_steps < b.newton_steps) ++proved_early;
  }
  EXPECT_GT(feasible, 10);
  EXPECT_GT(infeasible, 10);
  EXPECT_GT(proved_early, infeasible / 2);
}

struct SmallProblems : ::testing::Test {
  void SetUp() override {
    hf = io::LoadHeadFile("datasets/heads/triclops.yaml");
    plans = io::LoadPlanFile("datasets/plans/triclops-table1.yaml", hf.head);
    domain = *hf.study;
    for (SweepAxis& a : domain.axes) a.step = DegToRad(a.name == "tilt" ? 15 : 8);
  }
  // Plan 1 with the given features free (and a rough value for lengths: 0.05 in).
  TolerancePlan Free(const std::vector<std::pair<int, int>>& features) {
    TolerancePlan p = *plans.Find("1");
    for (auto [part, q] : features) {
      p.parts[part].features[q].free = true;
      if (!DhIsAngular(q)) p.parts[part].features[q].rough_tolerance = 0.05 * kMillimetresPerInch;
    }
    return p;
  }
  io::HeadFile hf{"", Head("x", {}, {{"l", -1, -1, {}}}, {{"c", 0, Eigen::Isometry3d::Identity(), 1}}), {}, {}, {}};
  io::PlanFile plans;
  SweepDomain domain;
};

bool Meets(const ToleranceProblem& p, const Requirement& req, const Eigen::VectorXd& x) {
  const Eigen::VectorXd t = p.Tolerances(x);
  for (const EvaluationPoint& pt : p.points)
    if (PointError(pt, req, t) > req.Bound(pt.range)) return false;
  return true;
}

// Brute force over a fine grid of the variables' ranges: the first n−1 variables on a grid (with
// refinement around the best cell), the last by bisection for its largest feasible value (the
// worst and statistical errors grow with every tolerance and the cost never rises with it).
double BruteForce(const ToleranceProblem& p, const Requirement& req, int grid) {
  const int n = p.num_variables();
  double best = std::numeric_limits<double>::infinity();
  Eigen::VectorXd x(n), best_x(n);
  std::vector<double> lo(n), hi(n);
  for (int j = 0; j < n; ++j) lo[j] = p.variables[j].lower, hi[j] = p.variables[j].upper;
  std::function<void(int)> rec = [&](int j) {
    if (j == n - 1) {
      x[j] = lo[j];
      if (!Meets(p, req, x)) return;
      double a = lo[j], b = hi[j];
      x[j] = b;
      if (!Meets(p, req, x)) {
        for (int it = 0; it < 45; ++it) {
          x[j] = 0.5 * (a + b);
          (Meets(p, req, x) ? a : b) = x[j];
        }
        x[j] = a;
      }
      const double c = p.Cost(x);
      if (c < best) best = c, best_x = x;
      return;
    }
    for (int k = 0; k <= grid; ++k) {
      x[j] = lo[j] + (hi[j] - lo[j]) * k / grid;
      rec(j + 1);
    }
  };
  rec(0);
  // Refine twice around the best point.
  for (int pass = 0; pass < 2; ++pass) {
    for (int j = 0; j + 1 < n; ++j) {
      const double step = (hi[j] - lo[j]) / grid;
      lo[j] = std::max(p.variables[j].lower, best_x[j] - 2 * step);
      hi[j] = std::min(p.variables[j].upper, best_x[j] + 2 * step);
    }
    rec(0);
  }
  return best;
}

void CheckAgainstBruteForce(const ToleranceProblem& p, const Requirement& req, int grid) {
  const auto start = std::chrono::steady_clock::now();
  const OptimizeResult r = OptimizeTolerances(p, req);
  std::printf("optimiser: %.3f s, %d nodes, %d convex solves, %d cuts\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), r.nodes,
              r.convex_solves, r.cuts);
  ASSERT_TRUE(r.feasible) << "best ratio " << r.best_ratio;
  const double bf = BruteForce(p, req, grid);
  ASSERT_TRUE(std::isfinite(bf));
  // The optimiser's point meets the requirement (to the cut tolerance in the worst mode).
  EXPECT_LE(r.max_ratio, 1 + 1e-6);
  EXPECT_LE(r.cost, bf * (1 + 1e-9)) << "brute force found a cheaper plan";
  EXPECT_LE((bf - r.cost) / bf, 1e-3) << "optimiser " << r.cost << " brute force " << bf;
  EXPECT_LE(r.cost - r.lower_bound, 1e-6 * r.cost);
  EXPECT_LT(r.kkt_residual, 1e-4);
}

// The cheapest point of a two-variable problem that meets the requirement: a full grid of
// (grid + 1)² points over the ranges, refined twice around the best cell (±3 steps). The paper
// mode's error is not monotone in the tolerances, so no bisection shortcut. Infinity if none.
double GridSearch2D(const ToleranceProblem& p, const Requirement& req, int grid) {
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector2d x, bx;
  double lo[2], hi[2];
  for (int j = 0; j < 2; ++j) lo[j] = p.variables[j].lower, hi[j] = p.variables[j].upper;
  for (int pass = 0; pass < 3; ++pass) {
    for (int a = 0; a <= grid; ++a)
      for (int b = 0; b <= grid; ++b) {
        x << lo[0] + (hi[0] - lo[0]) * a / grid, lo[1] + (hi[1] - lo[1]) * b / grid;
        if (!Meets(p, req, x)) continue;
        const double c = p.Cost(x);
        if (c < best) best = c, bx = x;
      }
    if (!std::isfinite(best)) return best;
    for (int j = 0; j < 2; ++j) {
      const double step = (hi[j] - lo[j]) / grid;
      lo[j] = std::max(p.variables[j].lower, bx[j] - 3 * step);
      hi[j] = std::min(p.variables[j].upper, bx[j] + 3 * step);
    }
  }
  return best;
}

// A requirement at `fraction` of plan 1's maximum in the mode (plan 1 lies in every range).
Requirement FractionOfPlan1(const Head& head, const ToleranceProblem& p, StudyMode mode, double fraction) {
  Requirement req;
  req.mode = mode;
  req.statistical_factor = 1.96 / 3;
  req.relative = 1;
  const std::vector<double> e = PointErrors(p, req, p.plan.ToleranceVector(head));
  double worst = 0;
  for (size_t i = 0; i < e.size(); ++i) worst = std::max(worst, e[i] / p.points[i].range);
  req.relative = fraction * worst;
  return req;
}

// Paper signs, two angles (tilt and vergence dα): not monotone in the tolerances, so the brute
// force is a full 2-D grid here.
TEST_F(SmallProblems, PaperModeTwoAnglesMatchesGridSearch) {
  const ToleranceProblem p = BuildProblem(hf.head, domain, Free({{1, kAlpha}, {2, kAlpha}}), 1);
  ASSERT_EQ(p.num_variables(), 2);
  ASSERT_GT(p.points.size(), 20u);
  const Requirement req = FractionOfPlan1(hf.head, p, StudyMode::kPaper, 0.97);
  const OptimizeResult r = OptimizeTolerances(p, req);
  ASSERT_TRUE(r.feasible);
  const double best = GridSearch2D(p, req, 400);
  ASSERT_TRUE(std::isfinite(best));
  EXPECT_LE(r.max_ratio, 1 + 1e-9);
  EXPECT_LE(r.cost, best * (1 + 1e-9));
  EXPECT_LE((best - r.cost) / best, 1e-3) << r.cost << " vs " << best;
  EXPECT_LE(r.cost - r.lower_bound, 1e-6 * r.cost);
}

// The cost-accuracy curve solves its points one per thread: the points must not depend on the
// number of threads (each solve is independent and deterministic), and TSan runs this test
// (tests/run-all --tsan) to check the threads share nothing they write.
// Branch and bound solves a node's children side by side when it has threads (paper and
// statistical modes): the same nodes, solves and optimum as on one thread, bit for bit.
TEST_F(SmallProblems, BranchAndBoundDoesNotDependOnThreads) {
  const ToleranceProblem p =
      BuildProblem(hf.head, domain, Free({{1, kAlpha}, {2, kAlpha}, {1, kR}, {2, kD}, {0, kAlpha}}), 1);
  for (StudyMode mode : {StudyMode::kPaper, StudyMode::kStatistical}) {
    const Requirement req = FractionOfPlan1(hf.head, p, mode, 0.97);
    std::vector<OptimizeResult> runs;
    for (int threads : {1, 2, 3}) {
      OptimizeOptions o;
      o.threads = threads;
      runs.push_back(OptimizeTolerances(p, req, o));
    }
    ASSERT_TRUE(runs[0].feasible);
    EXPECT_GT(runs[0].nodes, 3);  // a tree, not just the root
    for (size_t k = 1; k < runs.size(); ++k) {
      const OptimizeResult &a = runs[0], &b = runs[k];
      EXPECT_EQ(a.nodes, b.nodes);
      EXPECT_EQ(a.convex_solves, b.convex_solves);
      EXPECT_EQ(a.newton_steps, b.newton_steps);
      EXPECT_EQ(a.x, b.x);
      EXPECT_EQ(a.cost, b.cost);
      EXPECT_EQ(a.lower_bound, b.lower_bound);
      EXPECT_EQ(a.duality_gap, b.duality_gap);
      EXPECT_EQ(a.kkt_residual, b.kkt_residual);
      EXPECT_EQ(a.dcost_dscale, b.dcost_dscale);
      ASSERT_EQ(a.binding.size(), b.binding.size());
      for (size_t i = 0; i < a.binding.size(); ++i) EXPECT_EQ(a.binding[i].multiplier, b.binding[i].multiplier);
    }
  }
}

TEST_F(SmallProblems, CurvePointsDoNotDependOnThreads) {
  const ToleranceProblem p = BuildProblem(hf.head, domain, Free({{1, kAlpha}, {2, kAlpha}}), 1);
  const Requirement req = FractionOfPlan1(hf.head, p, StudyMode::kPaper, 0.97);
  const std::vector<double> scales = {1.0, 1.25, 1.5, 2.0};
  std::vector<std::vector<optimize::CurvePoint>> runs;
  for (int threads : {1, 2}) {
    OptimizeOptions o;
    o.threads = threads;
    runs.push_back(optimize::CostAccuracyCurve(p, p, req, scales, o));
  }
  // The point of scale 1 handed over (as avs optimize does with its search's optimum), computed
  // on the other thread count: the same curve.
  {
    OptimizeOptions o;
    o.threads = 2;
    const OptimizeResult at_1 = OptimizeTolerances(p, req, o);
    o.threads = 1;
    runs.push_back(optimize::CostAccuracyCurve(p, p, req, scales, o, {}, &at_1));
  }
  for (const auto& run : runs) ASSERT_EQ(run.size(), scales.size());
  for (size_t i = 0; i < 2 * scales.size(); ++i) {
    const optimize::CurvePoint &a = runs[0][i % scales.size()], &b = runs[1 + i / scales.size()][i % scales.size()];
    EXPECT_EQ(a.scale, b.scale);
    ASSERT_EQ(a.feasible, b.feasible) << "scale " << a.scale;
    if (!a.feasible) continue;
    EXPECT_EQ(a.optimum.cost, b.optimum.cost) << "scale " << a.scale;
    EXPECT_EQ(a.optimum.x, b.optimum.x) << "scale " << a.scale;
    EXPECT_EQ(a.ratio_optimisation, b.ratio_optimisation);
    EXPECT_EQ(a.ratio_study, b.ratio_study);
    EXPECT_EQ(a.optimum.lower_bound, b.optimum.lower_bound);
    EXPECT_EQ(a.optimum.duality_gap, b.optimum.duality_gap);
    EXPECT_EQ(a.optimum.dcost_dscale, b.optimum.dcost_dscale);
  }
  // A looser requirement never costs more (each point is a certified optimum).
  for (size_t i = 1; i < scales.size(); ++i) {
    if (runs[0][i - 1].feasible && runs[0][i].feasible) {
      EXPECT_LE(runs[0][i].optimum.cost, runs[0][i - 1].optimum.cost * (1 + 1e-9));
    }
  }
}

// Worst signs, an angle and a length that may go rough: cutting planes plus the fine/rough choice.
TEST_F(SmallProblems, WorstModeAngleAndRoughLengthMatchesBruteForce) {
  for (SweepAxis& a : domain.axes) a.step = DegToRad(a.name == "tilt" ? 30 : 11);  // the exact worst case is O(n³)
  const ToleranceProblem p = BuildProblem(hf.head, domain, Free({{2, kAlpha}, {1, kR}}), 1);
  ASSERT_EQ(p.num_variables(), 2);
  ASSERT_EQ(p.variables[1].NumBranches(), 2);  // fine [δa, δb], rough [δb, 0.05 in]
  CheckAgainstBruteForce(p, FractionOfPlan1(hf.head, p, StudyMode::kWorst, 0.98), 30);
}

// Statistical (RSS) mode, three angles.
TEST_F(SmallProblems, StatisticalModeThreeAnglesMatchesBruteForce) {
  const ToleranceProblem p = BuildProblem(hf.head, domain, Free({{0, kAlpha}, {1, kAlpha}, {2, kAlpha}}), 1);
  ASSERT_EQ(p.num_variables(), 3);
  CheckAgainstBruteForce(p, FractionOfPlan1(hf.head, p, StudyMode::kStatistical, 0.97), 40);
}

// A search whose convex solves are cut short (a tiny Newton budget: solves end out of steps,
// some nodes neither feasible nor proved infeasible) may be slower or weaker, never wrong: its
// lower bound stays below the brute-force optimum, its plan meets the requirement, and it says
// how many nodes it could not resolve. Paper mode (two angles) and statistical mode (three).
TEST_F(SmallProblems, CutShortSolvesNeverGiveAFalseCertificate) {
  const ToleranceProblem two = BuildProblem(hf.head, domain, Free({{1, kAlpha}, {2, kAlpha}}), 1);
  const ToleranceProblem three = BuildProblem(hf.head, domain, Free({{0, kAlpha}, {1, kAlpha}, {2, kAlpha}}), 1);
  SweepDomain coarse = domain;
  for (SweepAxis& a : coarse.axes) a.step = DegToRad(a.name == "tilt" ? 30 : 11);  // the exact worst case is O(n³)
  const ToleranceProblem worst = BuildProblem(hf.head, coarse, Free({{2, kAlpha}, {1, kR}}), 1);
  const std::pair<const ToleranceProblem*, Requirement> cases[] = {
      {&two, FractionOfPlan1(hf.head, two, StudyMode::kPaper, 0.97)},
      {&three, FractionOfPlan1(hf.head, three, StudyMode::kStatistical, 0.97)},
      {&worst, FractionOfPlan1(hf.head, worst, StudyMode::kWorst, 0.98)}};
  for (const auto& [p, req] : cases) {
    const double bf = BruteForce(*p, req, req.mode == StudyMode::kPaper ? 200 : req.mode == StudyMode::kWorst ? 30 : 40);
    ASSERT_TRUE(std::isfinite(bf));
    int unresolved = 0, feasible = 0;
    for (int budget : {1, 2, 3, 4, 6, 10, 16, 25, 40, 70})
    for (int rounds : {1, 3, 60}) {
      if (req.mode != StudyMode::kWorst && rounds != 60) continue;
      OptimizeOptions o;
      o.max_newton = budget;
      o.max_cut_rounds = rounds;
      OptimizeResult r;
      try {
        r = OptimizeTolerances(*p, req, o);
      } catch (const std::runtime_error& e) {
        // No feasible point found at all: an error, not an answer.
        EXPECT_NE(std::string(e.what()).find("no solution"), std::string::npos) << e.what();
        continue;
      }
      unresolved += r.unresolved_nodes;
      std::printf("rounds %d budget %d: feasible %d proved %d nodes %d unresolved %d cost %.9g bound %.9g (brute force %.9g)\n", rounds, budget, r.feasible, r.infeasible_proved, r.nodes, r.unresolved_nodes, r.cost, r.lower_bound, bf);
      if (!r.feasible) {
        EXPECT_FALSE(r.infeasible_proved) << "budget " << budget;  // the requirement is reachable
        continue;
      }
      ++feasible;
      EXPECT_LE(r.lower_bound, bf * (1 + 1e-9)) << "budget " << budget;
      // It meets the requirement (in the worst mode to the cut tolerance, 1e-7).
      EXPECT_LE(r.max_ratio, 1 + (req.mode == StudyMode::kWorst ? 1e-6 : 1e-9)) << "budget " << budget;
      if (req.mode != StudyMode::kWorst) EXPECT_TRUE(Meets(*p, req, r.x)) << "budget " << budget;
      EXPECT_GE(r.cost, bf * (1 - 1e-3)) << "budget " << budget;  // brute force's grid is within 1e-3
    }
    EXPECT_GT(feasible, 2);
    // The worst mode's cutting planes leave nodes unresolved at small budgets: the path under test.
    if (req.mode == StudyMode::kWorst) EXPECT_GT(unresolved, 0);
    const OptimizeResult full = OptimizeTolerances(*p, req);
    EXPECT_EQ(full.unresolved_nodes, 0);
  }
}

// A requirement below what the tightest economic tolerances give: no solve failure, the best
// reachable error instead.
TEST_F(SmallProblems, InfeasibleRequirementGivesBestReachable) {
  const ToleranceProblem p = BuildProblem(hf.head, domain, Free({{1, kAlpha}, {2, kAlpha}}), 1);
  Requirement req = FractionOfPlan1(hf.head, p, StudyMode::kWorst, 0.01);
  const OptimizeResult r = OptimizeTolerances(p, req);
  EXPECT_FALSE(r.feasible);
  EXPECT_TRUE(r.infeasible_proved);
  EXPECT_GT(r.best_ratio, 1);
  // Worst-mode errors grow with every tolerance: the best is every variable at its lower bound.
  Eigen::Vector2d lo(p.variables[0].lower, p.variables[1].lower);
  const std::vector<double> e = PointErrors(p, req, p.Tolerances(lo));
  double worst = 0;
  for (size_t i = 0; i < e.size(); ++i) worst = std::max(worst, e[i] / req.Bound(p.points[i].range));
  EXPECT_NEAR(r.best_ratio, worst, 1e-4 * worst);
}

// Tied features share a variable; unpriced free features need a rough value and sit there.
TEST_F(SmallProblems, TiesAndUnpricedFeatures) {
  TolerancePlan plan = Free({{1, kAlpha}, {2, kAlpha}});
  plan.parts[1].features[kAlpha].tie = "angles";
  plan.parts[2].features[kAlpha].tie = "angles";
  ToleranceProblem p;
  BuildVariables(hf.head, plan, &p);
  ASSERT_EQ(p.num_variables(), 1);
  EXPECT_EQ(p.variables[0].features.size(), 2u);
  plan.parts[0].features[kTheta].free = true;  // dθ: no manufacturing cost
  EXPECT_THROW(BuildVariables(hf.head, plan, &p), std::invalid_argument);
  plan.parts[0].features[kTheta].rough_tolerance = DegToRad(1);
  BuildVariables(hf.head, plan, &p);
  ASSERT_EQ(p.num_variables(), 2);
  EXPECT_EQ(p.variables[0].label, "dtheta[pan]");
  EXPECT_EQ(p.variables[0].lower, p.variables[0].upper);
  EXPECT_DOUBLE_EQ(p.variables[0].upper, DegToRad(1));
  plan.parts[0].features[kTheta].tie = "angles";  // θ and α may share; an angle and a length not
  plan.parts[0].features[kR].free = true;
  plan.parts[0].features[kR].tie = "angles";
  EXPECT_THROW(BuildVariables(hf.head, plan, &p), std::invalid_argument);
}


// ---- The verified plan search (plan_search.h; issue 11 §2) ----

struct TriclopsSearch {
  io::HeadFile hf = io::LoadHeadFile("datasets/heads/triclops.yaml");
  io::PlanFile plans = io::LoadPlanFile("datasets/plans/triclops-optimize.yaml", hf.head);
  SweepDomain Grid(double tilt_deg, double vergence_deg) const {
    SweepDomain d = *hf.study;
    d.axes[0].step = DegToRad(tilt_deg);
    d.axes[1].step = DegToRad(vergence_deg);
    return d;
  }
};

// Random heads unlike TRICLOPS (tests/model/random_head.h: skew axes, a fixed offset link, a
// prismatic slide with a camera on another link, a parallel rig, a random stereo head), a random
// priced plan with two or three free tolerances (angles and lengths, lengths that may go rough):
// the optimiser's plan meets the requirement, is no dearer than brute-force enumeration and
// within 0.1 % of it, and its certified lower bound is never above the enumerated optimum.
struct RandomProblem {
  Head head;
  SweepDomain domain;
  TolerancePlan plan;
};

// Axes: every joint alone over its limits, `values` values each; gaze points (any head, parallel
// rigs included) at `distances` (mm).
SweepDomain EveryJointDomain(const Head& head, int values, const std::vector<double>& distances) {
  SweepDomain d;
  d.base_joints = head.MidJoints();
  for (int j = 0; j < head.num_joints(); ++j) {
    SweepAxis a;
    a.name = head.joints()[j].name;
    a.joints = {{j, 1.0}};
    a.lower = head.joints()[j].lower;
    a.upper = head.joints()[j].upper;
    a.step = (a.upper - a.lower) / (values - 1) * (1 + 1e-9);
    a.angular = head.joints()[j].type == JointType::kRevolute;
    d.axes.push_back(a);
  }
  d.point_kind = StudyPointKind::kGaze;
  d.gaze_distances = distances;
  return d;
}

RandomProblem MakeRandomProblem(int trial, std::mt19937_64* rng, int free_count, int values) {
  std::uniform_real_distribution<double> u01(0, 1);
  const int family = trial % 4;
  RandomProblem p{family == 3 ? testing::RandomStereoHead(rng)
                              : testing::RandomCameraHead(testing::kHeadFamilies[family], rng, 1000),
                  {}, {}};
  p.domain = EveryJointDomain(p.head, values, family == 3 ? std::vector<double>{300, 600} : std::vector<double>{700, 1300});
  p.plan.name = "random";
  p.plan.cost_models = Table2CostModels();
  p.plan.conversion.angle_reference_length_mm = 50;  // angles priced over [7.6e-5, 4.1e-3] rad
  const char* models[] = {"ext_rotational_surface", "hole", "plane", "location", "average"};
  for (int l = 0; l < p.head.num_links(); ++l) {
    PlanPart part;
    part.name = p.head.links()[l].name;
    part.links = {l};
    for (int q = 0; q < 4; ++q) {
      Feature& f = part.features[q];
      f.cost_model = models[static_cast<int>(u01(*rng) * 5) % 5];
      f.manufacturing = true;
      f.tolerance = DhIsAngular(q) ? 1e-4 * (1 + u01(*rng)) : 0.005 * (1 + u01(*rng));
    }
    p.plan.parts.push_back(part);
  }
  // Free features: distinct (part, parameter), at least one angle and one length.
  std::vector<std::pair<int, int>> chosen;
  while (static_cast<int>(chosen.size()) < free_count) {
    const int part = static_cast<int>(u01(*rng) * p.head.num_links()) % p.head.num_links();
    int q = static_cast<int>(u01(*rng) * 4) % 4;
    if (chosen.size() == 0) q = u01(*rng) < 0.5 ? kTheta : kAlpha;
    if (chosen.size() == 1) q = u01(*rng) < 0.5 ? kD : kR;
    if (std::find(chosen.begin(), chosen.end(), std::make_pair(part, q)) != chosen.end()) continue;
    chosen.push_back({part, q});
    Feature& f = p.plan.parts[part].features[q];
    f.free = true;
    if (!DhIsAngular(q) && u01(*rng) < 0.7) f.rough_tolerance = 0.05 * kMillimetresPerInch;
  }
  return p;
}

// A requirement between the error with every variable at its tightest (feasible by construction)
// and at its geometric mid-range, `fraction` of the way: the optimum lies inside the ranges.
Requirement MidRangeRequirement(const ToleranceProblem& p, StudyMode mode, double fraction) {
  Requirement req;
  req.mode = mode;
  req.statistical_factor = 1.96 / 3;
  req.relative = 1;
  auto worst_ratio = [&](const Eigen::VectorXd& x) {
    const std::vector<double> e = PointErrors(p, req, p.Tolerances(x));
    double worst = 0;
    for (size_t i = 0; i < e.size(); ++i) worst = std::max(worst, e[i] / p.points[i].range);
    return worst;
  };
  Eigen::VectorXd tight(p.num_variables()), mid(p.num_variables());
  for (int j = 0; j < mid.size(); ++j) {
    tight[j] = p.variables[j].lower;
    mid[j] = std::sqrt(p.variables[j].lower * p.variables[j].upper);
  }
  const double lo = worst_ratio(tight), hi = worst_ratio(mid);
  req.relative = lo + fraction * std::max(hi - lo, 0.0) + 1e-6 * lo;
  return req;
}

// The cost with every variable at its loosest: what no plan can go below.
double CostFloor(const ToleranceProblem& p) {
  Eigen::VectorXd x(p.num_variables());
  for (int j = 0; j < x.size(); ++j) x[j] = p.variables[j].upper;
  return p.Cost(x);
}

// One line per trial: where the optimum sits in each range (0 tightest, 1 loosest) and the tree.
void PrintTrial(const std::string& what, const ToleranceProblem& p, const OptimizeResult& r, double reference) {
  std::printf("%s: cost above the floor %.6g (reference %.6g), bound %.6g, %d nodes, x at", what.c_str(),
              r.cost - CostFloor(p), reference - CostFloor(p), r.lower_bound - CostFloor(p), r.nodes);
  for (int j = 0; j < p.num_variables(); ++j)
    std::printf(" %s %.3f%s", p.variables[j].label.c_str(),
                (r.x[j] - p.variables[j].lower) / (p.variables[j].upper - p.variables[j].lower),
                r.variables[j].rough_branch ? " (rough)" : "");
  std::printf("\n");
}

TEST(RandomHeadOptimize, StatisticalAndWorstModesMatchBruteForce) {
  std::mt19937_64 rng(2026);
  int checked = 0;
  for (int trial = 0; trial < 8; ++trial) {
    const bool worst = trial >= 4;
    const RandomProblem rp = MakeRandomProblem(trial, &rng, worst ? 2 : 3, 3);
    const ToleranceProblem p = BuildProblem(rp.head, rp.domain, rp.plan, 1);
    SCOPED_TRACE(rp.head.name() + ", trial " + std::to_string(trial));
    ASSERT_GT(p.points.size(), 8u);
    const Requirement req = MidRangeRequirement(p, worst ? StudyMode::kWorst : StudyMode::kStatistical, 0.5);
    const OptimizeResult r = OptimizeTolerances(p, req);
    ASSERT_TRUE(r.feasible) << "best ratio " << r.best_ratio;
    const double bf = BruteForce(p, req, worst ? 30 : 20);
    ASSERT_TRUE(std::isfinite(bf));
    EXPECT_LE(r.max_ratio, 1 + 1e-6);
    EXPECT_TRUE(Meets(p, Requirement{req.mode, req.relative * (1 + 1e-6), 0, req.statistical_factor}, r.x));
    EXPECT_LE(r.cost, bf * (1 + 1e-9)) << "brute force found a cheaper plan";
    // Within 0.1 % of the brute force on the part of the cost the free tolerances decide (the
    // fixed features' cost is most of the total).
    EXPECT_LE((bf - r.cost) / (bf - CostFloor(p)), 1e-3) << "optimiser " << r.cost << " brute force " << bf;
    EXPECT_LE(r.lower_bound, bf * (1 + 1e-9)) << "a certificate above a feasible plan's cost";
    EXPECT_LE(r.cost - r.lower_bound, 1e-6 * r.cost);
    EXPECT_EQ(r.unresolved_nodes, 0);
    PrintTrial(rp.head.name() + (worst ? " worst" : " statistical"), p, r, bf);
    ++checked;
  }
  EXPECT_EQ(checked, 8);
}

// Paper signs are not monotone in the tolerances: a full 2-D grid (refined) is the reference.
TEST(RandomHeadOptimize, PaperModeMatchesGridSearch) {
  std::mt19937_64 rng(77);
  for (int trial = 0; trial < 4; ++trial) {
    const RandomProblem rp = MakeRandomProblem(trial, &rng, 2, 3);
    const ToleranceProblem p = BuildProblem(rp.head, rp.domain, rp.plan, 1);
    SCOPED_TRACE(rp.head.name() + ", trial " + std::to_string(trial));
    const Requirement req = MidRangeRequirement(p, StudyMode::kPaper, 0.5);
    const OptimizeResult r = OptimizeTolerances(p, req);
    ASSERT_TRUE(r.feasible) << "best ratio " << r.best_ratio;
    const double best = GridSearch2D(p, req, 200);
    ASSERT_TRUE(std::isfinite(best));
    PrintTrial(rp.head.name() + " paper", p, r, best);
    EXPECT_LE(r.max_ratio, 1 + 1e-9);
    EXPECT_LE(r.cost, best * (1 + 1e-9));
    EXPECT_LE((best - r.cost) / (best - CostFloor(p)), 1e-3) << r.cost << " vs " << best;
    EXPECT_LE(r.lower_bound, best * (1 + 1e-9));
    EXPECT_LE(r.cost - r.lower_bound, 1e-6 * r.cost);
  }
}

// avs optimize's whole loop on random heads: the plan it calls verified meets the requirement in
// the exact perturbed kinematics at every point of the study grid, recomputed here point by
// point (NominalStudyPoint, PointWithErrors), not from the search's records.
TEST(RandomHeadOptimize, VerifiedPlanHoldsInTheExactKinematics) {
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 4; ++trial) {
    const RandomProblem rp = MakeRandomProblem(trial, &rng, 3, 2);
    const SweepDomain study = EveryJointDomain(rp.head, 4, trial % 4 == 3 ? std::vector<double>{300, 450, 600}
                                                                          : std::vector<double>{700, 1000, 1300});
    SCOPED_TRACE(rp.head.name() + ", trial " + std::to_string(trial));
    const ToleranceProblem coarse = BuildProblem(rp.head, rp.domain, rp.plan, 1);
    const Requirement req = MidRangeRequirement(coarse, StudyMode::kPaper, 0.5);
    PlanSearchOptions o;
    o.rounding.angle_step = DegToRad(0.001);
    o.rounding.length_step = 0.0001;
    const PlanSearchResult r = FindVerifiedPlan(rp.head, rp.domain, study, rp.plan, req, o);
    ASSERT_TRUE(r.feasible);
    ASSERT_TRUE(r.verified) << "after " << r.rounds << " rounds: " << r.verification.Worst();
    const Eigen::VectorXd t = r.problem.Tolerances(r.x);
    DepthErrorWorkspace ws(rp.head);
    Eigen::VectorXd axis_values, q;
    const auto grid = study.Grid();
    size_t evaluated = 0;
    double worst = 0;
    for (size_t c = 0; c < study.NumConfigurations(); ++c) {
      study.Configuration(c, grid, &axis_values, &q);
      for (size_t i = 0; i < study.NumPoints(); ++i) {
        Triangulation nominal;
        if (NominalStudyPoint(rp.head, study, i, q, &ws, false, &nominal) != PointStatus::kOk) continue;
        const Triangulation exact = PointWithErrors(rp.head, q, t, ErrorModel::kExact, &ws);
        ASSERT_EQ(exact.status, TriangulationStatus::kOk);
        worst = std::max(worst, (exact.point - nominal.point).norm() / req.Bound(nominal.point.norm()));
        ++evaluated;
      }
    }
    std::printf("%s: %d rounds, %zu points added, %zu corrected; exact worst / requirement %.6f (first order %.6f)\n",
                rp.head.name().c_str(), r.rounds, r.added_points, r.corrected_points, worst, r.verification.first_order);
    EXPECT_GT(evaluated, study.NumConfigurations());
    EXPECT_LE(worst, kAcceptRatio);
    EXPECT_NEAR(worst, r.verification.exact, 1e-9 * worst);
  }
}

// Worst mode, 50 %: the exact model exceeds the first order near parallel rays, which made the
// old loop end VIOLATED. The search must end verified, and the plan it returns must hold when
// swept here, independently of the search's own bookkeeping, with every tolerance a multiple of
// its drawing step (or, where its machining branch holds none, the computed value).
TEST(PlanSearch, WorstModeConvergesAndTheRoundedPlanHolds) {
  TriclopsSearch s;
  const SweepDomain coarse = s.Grid(8, 8), study = s.Grid(4, 4);
  Requirement req;
  req.mode = StudyMode::kWorst;
  req.relative = 0.5;
  PlanSearchOptions o;
  o.rounding.angle_step = DegToRad(0.01);
  o.rounding.length_step = 0.0001 * 25.4;
  const PlanSearchResult r = FindVerifiedPlan(s.hf.head, coarse, study, *s.plans.Find("table1-structure"), req, o);
  ASSERT_TRUE(r.feasible);
  ASSERT_TRUE(r.verified) << "after " << r.rounds << " rounds: " << r.verification.Worst();
  const Eigen::VectorXd t = r.problem.Tolerances(r.x);
  for (ErrorModel m : {ErrorModel::kFirstOrder, ErrorModel::kExact}) {
    SweepInput in;
    in.tolerances = t;
    SweepOptions so;
    so.model = m;
    const SweepResult sweep = RunSweep(s.hf.head, study, in, so);
    double worst = 0;
    for (const ConfigurationRecord& rec : sweep.records)
      if (rec.status == PointStatus::kOk) worst = std::max(worst, rec.worst / (0.5 * rec.nominal_point.norm()));
    EXPECT_LE(worst, kAcceptRatio) << ErrorModelName(m);
  }
  for (int j = 0; j < r.problem.num_variables(); ++j) {
    const ToleranceVariable& v = r.problem.variables[j];
    const double step = v.angular ? o.rounding.angle_step : o.rounding.length_step;
    const double k = r.x[j] / step;
    const bool on_step = std::abs(k - std::round(k)) < 1e-6;
    EXPECT_TRUE(on_step || r.x[j] == r.optimum.x[j]) << v.label << " " << r.x[j];
    EXPECT_GE(r.x[j], v.lower * (1 - 1e-12)) << v.label;
    EXPECT_LE(r.x[j], v.upper * (1 + 1e-12)) << v.label;
  }
  EXPECT_NEAR(r.cost, r.problem.Cost(r.x), 1e-12);
}

// Rounding by hand: down to the step inside the branch; up to the next step when down would
// leave the branch; the value itself when the branch holds no multiple.
TEST(PlanSearch, RoundingStaysInTheBranch) {
  ToleranceProblem p;
  ToleranceVariable v;
  v.angular = false;
  v.lower = 0.01;
  v.upper = 1.0;
  v.points = {0.01, 0.2, 1.0};  // fine [0.01, 0.2], rough [0.2, 1.0]
  p.variables = {v, v, v};
  OptimizeResult opt;
  opt.x = Eigen::Vector3d(0.0537, 0.2, 0.2003);
  opt.variables.resize(3);
  opt.variables[0].branch = 0;
  opt.variables[1].branch = 1;  // at the rough branch's lower end
  opt.variables[2].branch = 1;
  Rounding r;
  r.length_step = 0.03;
  const Eigen::VectorXd x = RoundTolerances(p, opt, r);
  EXPECT_NEAR(x[0], 0.03, 1e-12);   // 0.0537 → 0.03
  EXPECT_NEAR(x[1], 0.21, 1e-12);   // 0.18 would leave [0.2, 1]: up to 0.21
  EXPECT_NEAR(x[2], 0.21, 1e-12);
  r.length_step = 2.0;               // no multiple of 2 in either branch
  const Eigen::VectorXd y = RoundTolerances(p, opt, r);
  EXPECT_EQ(y[0], 0.0537);
}

}  // namespace
}  // namespace avs::optimize
