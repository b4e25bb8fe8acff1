#include "model/optimize/plan_search.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "model/parallel.h"

namespace avs::optimize {

Eigen::VectorXd RoundTolerances(const ToleranceProblem& p, const OptimizeResult& optimum, const Rounding& r) {
  Eigen::VectorXd out = optimum.x;
  for (int j = 0; j < p.num_variables(); ++j) {
    const ToleranceVariable& v = p.variables[j];
    const double step = v.angular ? r.angle_step : r.length_step;
    if (!(step > 0)) continue;
    // The optimum's branch: rounding must not leave it (below a δb the fine-machining cost starts).
    const int b = j < static_cast<int>(optimum.variables.size()) ? optimum.variables[j].branch : 0;
    const double lo = v.points.size() > 1 ? v.points[b] : v.lower;
    const double hi = v.points.size() > 1 ? v.points[b + 1] : v.upper;
    const double x = optimum.x[j], eps = 1e-9;
    double y = std::floor(x / step + eps) * step;
    if (y < lo * (1 - 1e-12)) y = std::ceil(lo / step - eps) * step;  // the next drawing value in the branch
    if (y > hi * (1 + 1e-12) || y < lo * (1 - 1e-12)) y = x;          // none in the branch: keep the value
    out[j] = y;
  }
  return out;
}

SweepResult ModeSweep(const Head& head, const SweepDomain& domain, const Eigen::VectorXd& t, StudyMode mode,
                      ErrorModel model, const MonteCarloOptions& monte_carlo, int threads, const ProgressFn& progress) {
  SweepInput in;
  SweepOptions o;
  o.model = model;
  o.threads = threads;
  o.progress = progress;
  o.worst = mode == StudyMode::kWorst;
  if (mode == StudyMode::kPaper) in.fixed_errors = t;
  in.tolerances = t;
  if (mode == StudyMode::kStatistical) {
    o.monte_carlo = monte_carlo;
    o.monte_carlo.distribution = MonteCarloOptions::Distribution::kNormal;
    if (o.monte_carlo.samples <= 0)
      throw std::invalid_argument("the statistical mode is verified by Monte Carlo: give samples > 0");
  }
  return RunSweep(head, domain, in, o);
}

double ModeError(const ConfigurationRecord& rec, StudyMode mode) {
  switch (mode) {
    case StudyMode::kPaper: return rec.fixed_error.norm();
    case StudyMode::kWorst: return rec.worst;
    case StudyMode::kStatistical: return rec.mc_percentile;
  }
  return 0;
}

double SweepRatio(const SweepResult& r, StudyMode mode, const Requirement& req, size_t* argmax) {
  double worst = 0;
  for (size_t i = 0; i < r.records.size(); ++i) {
    const ConfigurationRecord& rec = r.records[i];
    if (rec.status != PointStatus::kOk) continue;
    const double ratio = ModeError(rec, mode) / req.Bound(rec.Range());
    if (ratio > worst) {
      worst = ratio;
      if (argmax) *argmax = i;
    }
  }
  return worst;
}

double MaxRatio(const ToleranceProblem& p, const Requirement& req, const Eigen::VectorXd& t, int threads,
                size_t* argmax) {
  const std::vector<double> e = PointErrors(p, req, t, threads);
  double worst = 0;
  for (size_t i = 0; i < e.size(); ++i) {
    const double r = e[i] / req.Bound(p.points[i].range);
    if (r > worst) {
      worst = r;
      if (argmax) *argmax = i;
    }
  }
  return worst;
}

namespace {

ProgressFn Progress(const PlanSearchOptions& o, const std::string& label) {
  return o.progress_for ? o.progress_for(label) : ProgressFn{};
}

void Log(const PlanSearchOptions& o, const std::string& line) {
  if (o.log) o.log(line);
}

}  // namespace

PlanSearchResult FindVerifiedPlan(const Head& head, const SweepDomain& optimisation, const SweepDomain& study,
                                  const TolerancePlan& plan, const Requirement& req, const PlanSearchOptions& o) {
  PlanSearchResult out;
  const int threads = o.optimize.threads;
  out.problem = BuildProblem(head, optimisation, plan, threads, Progress(o, "gradients"));
  out.study = BuildProblem(head, study, plan, threads, Progress(o, "gradients (study grid)"));
  out.coarse_points = out.problem.points.size();
  if (out.problem.variables.empty()) throw std::invalid_argument(plan.name + ": no free feature to optimise");
  out.optimum = OptimizeTolerances(out.problem, req, o.optimize);
  out.feasible = out.optimum.feasible;
  if (!out.feasible) return out;

  // Study-grid records (configuration × point) → index into out.study.points.
  const size_t n_points = study.NumPoints();
  std::vector<long> study_index(study.NumConfigurations() * n_points, -1);
  for (size_t k = 0; k < out.study.points.size(); ++k)
    study_index[out.study.points[k].configuration * n_points + out.study.points[k].point] = static_cast<long>(k);
  std::vector<long> in_problem(out.study.points.size(), -1);  // study point → its copy in the problem

  auto add_point = [&](size_t k) -> EvaluationPoint& {
    if (in_problem[k] < 0) {
      in_problem[k] = static_cast<long>(out.problem.points.size());
      out.problem.points.push_back(out.study.points[k]);
      ++out.added_points;
    }
    return out.problem.points[in_problem[k]];
  };

  for (out.rounds = 1;; ++out.rounds) {
    out.x = RoundTolerances(out.problem, out.optimum, o.rounding);
    const Eigen::VectorXd t = out.problem.Tolerances(out.x);
    Verification& v = out.verification;
    const std::vector<double> e1 = PointErrors(out.study, req, t, threads);
    v.first_order = 0;
    for (size_t k = 0; k < e1.size(); ++k) v.first_order = std::max(v.first_order, e1[k] / req.Bound(out.study.points[k].range));
    v.exact_sweep = ModeSweep(head, study, t, req.mode, ErrorModel::kExact, o.monte_carlo, threads,
                              Progress(o, "verify (exact)"));
    v.exact = SweepRatio(v.exact_sweep, req.mode, req, &v.argmax_exact);
    SweepResult model_sweep;
    const bool own_model_sweep = o.model == ErrorModel::kEq20 ||
                                 (o.model == ErrorModel::kFirstOrder && req.mode == StudyMode::kStatistical);
    if (own_model_sweep) {
      model_sweep = ModeSweep(head, study, t, req.mode, o.model, o.monte_carlo, threads, Progress(o, "verify"));
      v.model = SweepRatio(model_sweep, req.mode, req);
    } else {
      v.model = o.model == ErrorModel::kExact ? v.exact : v.first_order;
    }
    out.cost = out.problem.Cost(out.x);
    if (v.Holds()) {
      out.verified = true;
      break;
    }
    if (out.rounds >= o.max_rounds) break;
    std::ostringstream line;
    line << "round " << out.rounds << ": " << v.Worst() << " x the requirement on the study grid (first order "
         << v.first_order << ", exact " << v.exact;
    if (own_model_sweep) line << ", " << ErrorModelName(o.model) << " " << v.model;
    line << ")";
    // Refine: first-order violations the coarse grid missed.
    size_t added = 0;
    for (size_t k = 0; k < e1.size(); ++k) {
      if (e1[k] <= req.Bound(out.study.points[k].range) * kAcceptRatio) continue;
      const size_t before = out.added_points;
      add_point(k);
      added += out.added_points - before;
    }
    if (added) ++out.refinements;
    // Correct: where a nonlinear model exceeds the requirement, scale the point's first-order bound.
    size_t corrected = 0;
    auto correct = [&](const SweepResult& r) {
      for (size_t i = 0; i < r.records.size(); ++i) {
        const ConfigurationRecord& rec = r.records[i];
        if (rec.status != PointStatus::kOk || study_index[i] < 0) continue;
        const double em = ModeError(rec, req.mode);
        if (em <= req.Bound(rec.Range()) * kAcceptRatio) continue;
        const size_t k = static_cast<size_t>(study_index[i]);
        if (!(e1[k] > 0)) continue;
        EvaluationPoint& pt = add_point(k);
        const double s = std::min(1.0, e1[k] / em) * (1 - 1e-4);
        if (s < pt.bound_scale) pt.bound_scale = s, ++corrected;
      }
    };
    correct(v.exact_sweep);
    if (own_model_sweep) correct(model_sweep);
    if (corrected) ++out.corrections;
    out.corrected_points += corrected;
    line << "; added " << added << " study-grid point(s), corrected the bound of " << corrected;
    if (!added && !corrected) {
      // Only the rounding breaks it (paper mode: errors are not monotone in the tolerances):
      // tighten every point a little and solve again.
      for (EvaluationPoint& pt : out.problem.points) pt.bound_scale *= 1 / std::max(v.Worst(), 1 + 1e-4);
      line << "; the rounded plan alone violates it: every bound tightened by " << v.Worst();
    }
    Log(o, line.str());
    out.optimum = OptimizeTolerances(out.problem, req, o.optimize);
    if (!out.optimum.feasible) {
      Log(o, "the corrected problem is infeasible: the requirement is at the edge of what the ranges allow");
      break;
    }
  }
  return out;
}

std::vector<double> CurveScales(const ToleranceProblem& problem, const Requirement& req, double best_ratio, int points,
                                int threads) {
  std::vector<double> scales;
  if (points <= 0) return scales;
  Eigen::VectorXd hi(problem.num_variables());
  for (int j = 0; j < problem.num_variables(); ++j) hi[j] = problem.variables[j].upper;
  const double lo = best_ratio * 1.01;
  const double top = std::max(lo * 1.5, std::min(MaxRatio(problem, req, problem.Tolerances(hi), threads), 3.0));
  for (int k = 0; k < points; ++k) scales.push_back(points == 1 ? 1.0 : lo * std::pow(top / lo, double(k) / (points - 1)));
  scales.push_back(1.0);
  std::sort(scales.begin(), scales.end());
  return scales;
}

std::vector<CurvePoint> CostAccuracyCurve(const ToleranceProblem& problem, const ToleranceProblem& study,
                                          const Requirement& req, const std::vector<double>& scales,
                                          const OptimizeOptions& options, const ProgressFn& progress,
                                          const OptimizeResult* optimum_at_1) {
  // The points are independent optimisations: one per thread (each on one thread inside, so
  // the cores are not oversubscribed; results do not depend on the thread count).
  std::vector<CurvePoint> out(scales.size());
  const int threads = ResolveThreads(options.threads);
  OptimizeOptions inner = options;
  inner.threads = threads > 1 ? 1 : options.threads;
  ParallelFor(
      scales.size(), threads, 1,
      [&](size_t begin, size_t end, int) {
        for (size_t k = begin; k < end; ++k) {
          CurvePoint& c = out[k];
          c.scale = scales[k];
          Requirement rk = req;
          rk.relative *= c.scale;
          rk.absolute_mm *= c.scale;
          // The optimum does not depend on the thread count (PointErrors is per point).
          c.optimum = optimum_at_1 && c.scale == 1 ? *optimum_at_1 : OptimizeTolerances(problem, rk, inner);
          c.feasible = c.optimum.feasible;
          if (c.feasible) {
            const Eigen::VectorXd t = problem.Tolerances(c.optimum.x);
            c.ratio_optimisation = MaxRatio(problem, rk, t, inner.threads);
            c.ratio_study = MaxRatio(study, rk, t, inner.threads);
          }
        }
      },
      progress);
  return out;
}

}  // namespace avs::optimize
