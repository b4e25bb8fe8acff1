#include "model/optimize/tolerance_optimizer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

#include "model/depth_error.h"
#include "model/optimize/barrier.h"
#include "model/parallel.h"
#include "model/worst_case.h"

namespace avs::optimize {


namespace {

std::string Label(const TolerancePlan& plan, int part, int parameter) {
  return std::string(DhErrorName(parameter)) + "[" + plan.parts[part].name + "]";
}

bool Priced(const Feature& f) { return f.manufacturing && !f.cost_model.empty(); }

// Length (mm) the cost model sees per unit of the variable.
double CostScale(const TolerancePlan& plan, bool angular) {
  return angular ? plan.conversion.angle_reference_length_mm : 1.0;
}

// g, g', g'' of a cost model's formula at δ (mm), extrapolated (no range rules).
void Formula(const CostModel& m, double d, double* g, double* g1, double* g2) {
  switch (m.kind) {
    case CostModel::Kind::kExponential: {
      const double e = m.A * std::exp(m.k * (d - m.delta0));
      *g = e + m.g0, *g1 = m.k * e, *g2 = m.k * m.k * e;
      return;
    }
    case CostModel::Kind::kReciprocal:
      *g = m.a + m.b / d, *g1 = -m.b / (d * d), *g2 = 2 * m.b / (d * d * d);
      return;
    case CostModel::Kind::kReciprocalSquare:
      *g = m.a + m.b / (d * d), *g1 = -2 * m.b / (d * d * d), *g2 = 6 * m.b / (d * d * d * d);
      return;
  }
}

// One priced feature of a variable, in the variable's units.
struct PricedFeature {
  const CostModel* model;
  double weight;   // quantity × angular factor
  double scale;    // mm per variable unit
  double delta_b;  // variable units
};

// What the convex solve of one node sees for one variable: its box and which priced features
// are charged their formula on it (the others are rough there: 0).
struct VariableBox {
  double lower, upper;
  std::vector<const PricedFeature*> fine;
};

}  // namespace

Eigen::VectorXd ToleranceProblem::Tolerances(const Eigen::VectorXd& x) const {
  Eigen::VectorXd t = fixed_tolerances;
  for (int e = 0; e < t.size(); ++e)
    if (variable_of_error[e] >= 0) t[e] = x[variable_of_error[e]];
  return t;
}

TolerancePlan ToleranceProblem::PlanWith(const Eigen::VectorXd& x, const std::string& name,
                                         const std::string& description) const {
  TolerancePlan p = plan;
  p.name = name;
  p.description = description;
  for (int j = 0; j < num_variables(); ++j)
    for (const auto& [part, param] : variables[j].features) p.parts[part].features[param].tolerance = x[j];
  return p;
}

double ToleranceProblem::Cost(const Eigen::VectorXd& x) const { return ComputePlanCost(PlanWith(x, "", "")).total; }

void BuildVariables(const Head& head, const TolerancePlan& plan, ToleranceProblem* out) {
  out->plan = plan;
  out->variables.clear();
  out->variable_of_error.assign(head.num_errors(), -1);
  out->fixed_tolerances = plan.ToleranceVector(head);
  std::map<std::string, int> by_tie;
  for (size_t p = 0; p < plan.parts.size(); ++p)
    for (int q = 0; q < 4; ++q) {
      const Feature& f = plan.parts[p].features[q];
      if (!f.free) continue;
      int j;
      auto it = f.tie.empty() ? by_tie.end() : by_tie.find(f.tie);
      if (it != by_tie.end()) {
        j = it->second;
        if (out->variables[j].angular != DhIsAngular(q))
          throw std::invalid_argument("tie '" + f.tie + "' joins angular and length features (" +
                                      Label(plan, out->variables[j].features.front().first,
                                            out->variables[j].features.front().second) +
                                      " and " + Label(plan, static_cast<int>(p), q) + ")");
      } else {
        j = out->num_variables();
        ToleranceVariable v;
        v.label = f.tie.empty() ? Label(plan, static_cast<int>(p), q) : f.tie;
        v.angular = DhIsAngular(q);
        out->variables.push_back(v);
        if (!f.tie.empty()) by_tie[f.tie] = j;
      }
      out->variables[j].features.push_back({static_cast<int>(p), q});
      for (int link : plan.parts[p].links) {
        out->variable_of_error[4 * link + q] = j;
        out->fixed_tolerances[4 * link + q] = 0;
      }
    }
  for (ToleranceVariable& v : out->variables) {
    const double scale = CostScale(plan, v.angular);
    double lower = 0, upper = std::numeric_limits<double>::infinity(), rough = upper;
    std::vector<double> breaks;
    for (const auto& [p, q] : v.features) {
      const Feature& f = plan.parts[p].features[q];
      if (f.rough_tolerance > 0) rough = std::min(rough, f.rough_tolerance);
      if (!Priced(f)) continue;
      const CostModel* m = plan.FindCostModel(f.cost_model);
      if (!m) throw std::invalid_argument(Label(plan, p, q) + ": unknown cost model '" + f.cost_model + "'");
      v.priced = true;
      lower = std::max(lower, m->delta_a / scale);
      upper = std::min(upper, m->delta_b / scale);
      breaks.push_back(m->delta_b / scale);
    }
    if (rough < std::numeric_limits<double>::infinity()) upper = rough;
    if (!v.priced) {
      if (!std::isfinite(upper))
        throw std::invalid_argument(v.label + ": a free feature with no manufacturing cost needs a rough value "
                                              "(it is held at that upper bound; nothing is gained by tightening it)");
      lower = upper;  // nothing to trade: held at its upper bound
    }
    if (!(upper >= lower))
      throw std::invalid_argument(v.label + ": its rough value is below the tightest economic tolerance δa");
    v.lower = lower, v.upper = upper;
    // Branch boundaries. A δb at the upper end gives the degenerate branch [δb, δb]: the value
    // rough machining reaches at no fine-machining cost.
    v.points = {lower};
    std::sort(breaks.begin(), breaks.end());
    bool last_is_break = false;
    for (double b : breaks)
      if (b > v.points.back() && b <= upper) v.points.push_back(b), last_is_break = true;
    if (v.points.back() < upper || v.points.size() == 1 || last_is_break) v.points.push_back(upper);
  }
}

ToleranceProblem BuildProblem(const Head& head, const SweepDomain& domain, const TolerancePlan& plan,
                              int threads, const ProgressFn& progress) {
  ToleranceProblem out;
  BuildVariables(head, plan, &out);
  const size_t n_img = domain.NumPoints();
  const size_t total = domain.NumConfigurations() * n_img;
  const auto grid = domain.Grid();
  threads = ResolveThreads(threads);
  std::vector<DepthErrorWorkspace> ws;
  for (int t = 0; t < threads; ++t) ws.emplace_back(head);
  std::vector<EvaluationPoint> all(total);
  std::vector<PointStatus> status(total);
  ParallelFor(
      total, threads, 256,
      [&](size_t begin, size_t end, int t) {
        Eigen::VectorXd axis, q;
        for (size_t i = begin; i < end; ++i) {
          domain.Configuration(i / n_img, grid, &axis, &q);
          Triangulation tri;
          status[i] = NominalStudyPoint(head, domain, i % n_img, q, &ws[t], true, &tri);
          if (status[i] != PointStatus::kOk) continue;
          all[i].configuration = static_cast<uint32_t>(i / n_img);
          all[i].point = static_cast<uint32_t>(i % n_img);
          all[i].range = tri.point.norm();
          all[i].gradient = ws[t].gradient;
        }
      },
      progress);
  for (size_t i = 0; i < total; ++i) {
    out.coverage.Count(status[i]);
    if (status[i] == PointStatus::kOk) out.points.push_back(std::move(all[i]));
  }
  return out;
}

double PointError(const EvaluationPoint& pt, const Requirement& req, const Eigen::VectorXd& t) {
  switch (req.mode) {
    case StudyMode::kPaper: return (pt.gradient * t).norm();
    case StudyMode::kWorst: return MaxNormOverSigns(pt.gradient * t.asDiagonal()).norm;
    case StudyMode::kStatistical:
      return req.statistical_factor * std::sqrt(pt.gradient.colwise().squaredNorm().dot(t.cwiseAbs2()));
  }
  return 0;
}

std::vector<double> PointErrors(const ToleranceProblem& problem, const Requirement& req, const Eigen::VectorXd& t,
                                int threads) {
  std::vector<double> e(problem.points.size());
  ParallelFor(e.size(), threads, 64, [&](size_t b, size_t end, int) {
    for (size_t i = b; i < end; ++i) e[i] = PointError(problem.points[i], req, t);
  });
  return e;
}

namespace {

// Branch and bound over the variables' branches, each node a convex problem solved by the barrier
// method (with cutting planes in the worst mode).
class Optimizer {
 public:
  Optimizer(const ToleranceProblem& p, const Requirement& r, const OptimizeOptions& o) : p_(p), req_(r), opt_(o) {
    n_ = p.num_variables();
    const int ne = static_cast<int>(p.fixed_tolerances.size());
    priced_.resize(n_);
    for (int j = 0; j < n_; ++j)
      for (const auto& [part, q] : p.variables[j].features) {
        const Feature& f = p.plan.parts[part].features[q];
        if (!Priced(f)) continue;
        PricedFeature pf;
        pf.model = p.plan.FindCostModel(f.cost_model);
        pf.weight = p.plan.parts[part].quantity * (DhIsAngular(q) ? p.plan.conversion.angular_cost_factor : 1.0);
        pf.scale = CostScale(p.plan, DhIsAngular(q));
        pf.delta_b = pf.model->delta_b / pf.scale;
        priced_[j].push_back(pf);
      }
    // The cost of the priced features that are not free: a constant of every node.
    for (const FeatureCostLine& l : ComputePlanCost(p.plan).lines)
      if (!p.plan.parts[l.part].features[l.parameter].free) fixed_cost_ += l.total;
    // Static constraints of the paper and statistical modes; the worst mode builds cuts.
    bounds_.resize(p.points.size());
    for (size_t i = 0; i < p.points.size(); ++i) bounds_[i] = req_.Bound(p.points[i].range) * p.points[i].bound_scale;
    if (req_.mode == StudyMode::kWorst) {
      cuts_.resize(p.points.size());
      return;
    }
    for (size_t i = 0; i < p.points.size(); ++i) {
      const Eigen::Matrix3Xd& G = p.points[i].gradient;
      ConvexConstraint c;
      c.r = bounds_[i];
      if (req_.mode == StudyMode::kPaper) {
        c.A = Eigen::MatrixXd::Zero(3, n_);
        c.b = G * p.fixed_tolerances;
        for (int e = 0; e < ne; ++e)
          if (p.variable_of_error[e] >= 0) c.A.col(p.variable_of_error[e]) += G.col(e);
      } else {
        const double k = req_.statistical_factor;
        Eigen::VectorXd w = Eigen::VectorXd::Zero(n_);
        double w0 = 0;
        for (int e = 0; e < ne; ++e) {
          const double g2 = G.col(e).squaredNorm();
          if (p.variable_of_error[e] >= 0)
            w[p.variable_of_error[e]] += g2;
          else
            w0 += g2 * p.fixed_tolerances[e] * p.fixed_tolerances[e];
        }
        c.A = (k * w.cwiseSqrt()).asDiagonal();
        c.b = Eigen::VectorXd::Zero(n_);
        c.c = k * k * w0;
      }
      static_.push_back(std::move(c));
    }
  }

  OptimizeResult Run();

 private:
  struct NodeSolve {
    BarrierResult r;
    std::vector<int> owner;  // constraint → point
    // Whether r.x meets the true constraints: by construction in the paper and statistical
    // modes (a strictly feasible barrier point); in the worst mode, only when the cutting planes
    // converged (max ratio within cut_tolerance), which a solve out of rounds need not have.
    bool x_meets = true;
  };

  std::vector<VariableBox> Boxes(const std::vector<int>& branch) const {
    std::vector<VariableBox> boxes(n_);
    for (int j = 0; j < n_; ++j) {
      const ToleranceVariable& v = p_.variables[j];
      const int nb = v.NumBranches();
      const int b = branch[j];
      // Unassigned: the whole range, charged only for features that are fine on the last branch
      // (fine everywhere): a valid convex under-estimate of the piecewise cost.
      const int charged = b < 0 ? nb - 1 : b;
      boxes[j].lower = b < 0 ? v.points.front() : v.points[b];
      boxes[j].upper = b < 0 ? v.points.back() : v.points[b + 1];
      for (const PricedFeature& f : priced_[j])
        if (f.delta_b > v.points[charged]) boxes[j].fine.push_back(&f);
    }
    return boxes;
  }

  static void BoxCost(const VariableBox& box, double x, double* f, double* df, double* d2f) {
    *f = *df = *d2f = 0;
    for (const PricedFeature* pf : box.fine) {
      double g = 0, g1 = 0, g2 = 0;
      Formula(*pf->model, x * pf->scale, &g, &g1, &g2);
      *f += pf->weight * g;
      *df += pf->weight * g1 * pf->scale;
      *d2f += pf->weight * g2 * pf->scale * pf->scale;
    }
  }

  // A supporting cut of the worst-mode constraint of point i at variable values x.
  ConvexConstraint Cut(size_t i, const Eigen::VectorXd& x) const {
    const Eigen::Matrix3Xd& G = p_.points[i].gradient;
    const Eigen::VectorXd t = p_.Tolerances(x);
    const WorstSigns w = MaxNormOverSigns(G * t.asDiagonal());
    Eigen::Vector3d u = w.error;
    if (u.norm() == 0) u = Eigen::Vector3d::UnitZ();
    u.normalize();
    ConvexConstraint c;
    c.linear = true;
    c.r = bounds_[i];
    c.a = Eigen::VectorXd::Zero(n_);
    for (int e = 0; e < G.cols(); ++e) {
      const double s = std::abs(u.dot(G.col(e)));
      if (p_.variable_of_error[e] >= 0)
        c.a[p_.variable_of_error[e]] += s;
      else
        c.b0 += s * p_.fixed_tolerances[e];
    }
    return c;
  }

  // max_i error_i / r_i at x (first order, exact for the mode), and its argmax.
  double MaxRatio(const Eigen::VectorXd& x, std::vector<double>* ratios) const {
    const std::vector<double> e = PointErrors(p_, req_, p_.Tolerances(x), opt_.threads);
    ratios->resize(e.size());
    double worst = 0;
    for (size_t i = 0; i < e.size(); ++i) worst = std::max(worst, (*ratios)[i] = e[i] / bounds_[i]);
    return worst;
  }

  // The least cost a node's relaxation can have, constraints aside: Σ_j min over its box of the
  // convex BoxCost (golden-section search; a bound, so it is taken a hair low), plus the fixed
  // cost. The root's inherited bound: valid whatever any solve returns.
  double CostFloor(const std::vector<VariableBox>& boxes) const {
    double total = fixed_cost_;
    for (const VariableBox& box : boxes) {
      auto f = [&box](double x) {
        double v, d1, d2;
        BoxCost(box, x, &v, &d1, &d2);
        return v;
      };
      double a = box.lower, b = box.upper;
      const double phi = 0.5 * (std::sqrt(5.0) - 1);
      for (int it = 0; it < 80 && b - a > 1e-15 * std::max(1.0, std::abs(b)); ++it) {
        const double c = b - phi * (b - a), d = a + phi * (b - a);
        if (f(c) <= f(d))
          b = d;
        else
          a = c;
      }
      const double lowest = std::min({f(box.lower), f(box.upper), f(0.5 * (a + b))});
      total += lowest - 1e-9 * std::abs(lowest);
    }
    return total;
  }

  NodeSolve SolveConvex(const std::vector<VariableBox>& boxes, bool phase1_only) {
    BarrierProblem bp;
    bp.lower.resize(n_);
    bp.upper.resize(n_);
    for (int j = 0; j < n_; ++j) bp.lower[j] = boxes[j].lower, bp.upper[j] = boxes[j].upper;
    bp.cost = [&boxes](int j, double x, double* f, double* df, double* d2f) { BoxCost(boxes[j], x, f, df, d2f); };
    NodeSolve out;
    if (req_.mode != StudyMode::kWorst) {
      bp.constraints = static_;
      out.owner.resize(static_.size());
      for (size_t i = 0; i < static_.size(); ++i) out.owner[i] = static_cast<int>(i);
    } else {
      for (size_t i = 0; i < cuts_.size(); ++i)
        for (const ConvexConstraint& c : cuts_[i]) bp.constraints.push_back(c), out.owner.push_back(static_cast<int>(i));
    }
    BarrierOptions bo;
    bo.gap = opt_.gap;
    bo.phase1_only = phase1_only;
    bo.max_newton = opt_.max_newton;
    out.r = SolveBarrier(bp, bo);
    ++convex_solves_;
    newton_steps_ += out.r.newton_steps;
    return out;
  }

  // A node's convex problem; in the worst mode, cutting planes until the true constraints hold
  // at the solution to cut_tolerance.
  NodeSolve SolveNode(const std::vector<int>& branch, bool phase1_only) {
    const std::vector<VariableBox> boxes = Boxes(branch);
    std::vector<double> ratios;
    for (int round = 0;; ++round) {
      NodeSolve s = SolveConvex(boxes, phase1_only);
      if (req_.mode != StudyMode::kWorst) return s;
      if (!phase1_only && !s.r.feasible) return s;  // infeasible under an outer approximation: truly so
      const double worst = MaxRatio(s.r.x, &ratios);
      // Phase I minimises max h; linear h = ratio − 1.
      const double target = phase1_only ? (1 + s.r.phase1) * (1 + opt_.cut_tolerance) : 1 + opt_.cut_tolerance;
      s.x_meets = s.r.feasible && worst <= 1 + opt_.cut_tolerance;
      if (worst <= target || round >= opt_.max_cut_rounds) return s;
      for (size_t i = 0; i < ratios.size(); ++i)
        if (ratios[i] > std::min(target, 1.0) - 1e-3) cuts_[i].push_back(Cut(i, s.r.x)), ++num_cuts_;
    }
  }

  const ToleranceProblem& p_;
  const Requirement& req_;
  const OptimizeOptions& opt_;
  int n_ = 0;
  std::vector<std::vector<PricedFeature>> priced_;
  std::vector<double> bounds_;
  std::vector<ConvexConstraint> static_;
  std::vector<std::vector<ConvexConstraint>> cuts_;
  double fixed_cost_ = 0;
  int num_cuts_ = 0;
  std::atomic<int> convex_solves_{0}, newton_steps_{0};  // children are solved concurrently
};

OptimizeResult Optimizer::Run() {
  OptimizeResult out;
  std::vector<double> ratios;
  std::vector<int> root(n_, -1);
  if (req_.mode == StudyMode::kWorst) {
    // Seed every point with the cuts at the loosest and the tightest tolerances.
    Eigen::VectorXd lo(n_), hi(n_);
    for (int j = 0; j < n_; ++j) lo[j] = p_.variables[j].lower, hi[j] = p_.variables[j].upper;
    for (size_t i = 0; i < cuts_.size(); ++i) cuts_[i] = {Cut(i, lo), Cut(i, hi)}, num_cuts_ += 2;
  }
  // Best reachable: Phase I over the whole ranges.
  {
    NodeSolve s = SolveNode(root, true);
    out.best_x = s.r.x;
    out.best_ratio = MaxRatio(s.r.x, &ratios);
    out.feasible = out.best_ratio < 1;
    out.infeasible_proved = !out.feasible && !s.r.feasible && s.r.infeasible_proved;
  }
  auto finish_counts = [&] {
    out.convex_solves = convex_solves_;
    out.cuts = num_cuts_;
    out.newton_steps = newton_steps_;
  };
  if (!out.feasible) {
    out.x = out.best_x;
    out.cost = p_.Cost(out.x);
    out.max_ratio = out.best_ratio;
    finish_counts();
    return out;
  }

  // Depth-first branch and bound; rough (cheaper) branches explored first. Every node carries
  // the bound it inherits (its parent's, or the root's cost floor): a child's relaxation is a
  // restriction of its parent's, so that bound holds for it whatever its own solve shows.
  double incumbent = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best;
  double closed_bound = std::numeric_limits<double>::infinity();
  std::vector<std::pair<std::vector<int>, double>> stack = {{root, CostFloor(Boxes(root))}};
  std::map<std::vector<int>, NodeSolve> leaves, children;
  while (!stack.empty()) {
    if (out.nodes >= opt_.max_nodes) throw std::runtime_error("branch and bound: more than max_nodes nodes");
    const std::vector<int> branch = stack.back().first;
    const double inherited = stack.back().second;
    stack.pop_back();
    ++out.nodes;
    const auto presolved = children.find(branch);
    NodeSolve s = presolved != children.end() ? std::move(presolved->second) : SolveNode(branch, false);
    if (presolved != children.end()) children.erase(presolved);
    // A node with every branch chosen, kept: the optimum's branches are solved again below for
    // their multipliers, and in the paper and statistical modes (fixed constraints) a node's
    // solve is a function of its branches alone, so a leaf already solved is that very solve.
    if (req_.mode != StudyMode::kWorst && std::find(branch.begin(), branch.end(), -1) == branch.end())
      leaves.emplace(branch, s);
    if (!s.r.feasible && s.r.infeasible_proved) continue;  // infeasible branches hold no solution
    // A solve that neither found a feasible point nor proved there is none (out of steps,
    // stalled) prunes nothing: the node keeps its inherited bound and is branched further, or,
    // as a leaf, its inherited bound enters the global bound.
    double bound = inherited;
    if (s.r.feasible) {
      bound = std::max(bound, fixed_cost_ + s.r.objective_bound);
      if (s.x_meets) {
        const double cost = p_.Cost(s.r.x);  // the relaxation's point is feasible: a candidate
        if (cost < incumbent) incumbent = cost, best = s.r.x;
      }
    } else {
      ++out.unresolved_nodes;
    }
    int split = -1;
    for (int j = 0; j < n_ && split < 0; ++j)
      if (branch[j] < 0 && p_.variables[j].NumBranches() > 1) split = j;
    if (bound >= incumbent * (1 - opt_.prune) || split < 0) {
      closed_bound = std::min(closed_bound, bound);
      continue;
    }
    std::vector<std::vector<int>> kids;
    for (int b = 0; b < p_.variables[split].NumBranches(); ++b) {
      std::vector<int> child = branch;
      child[split] = b;
      stack.push_back({child, bound});
      kids.push_back(child);
    }
    // Every child pushed is popped and solved (pruning looks at a node's own solve), and a node's
    // solve depends on its branches alone when the constraints are fixed (paper, statistical;
    // the worst mode's cuts grow with every solve): solving the children now, side by side,
    // gives the same solves the depth-first order would, which then takes them in its order.
    if (req_.mode != StudyMode::kWorst && opt_.threads != 1 && kids.size() > 1) {
      std::vector<NodeSolve> solved(kids.size());
      ParallelFor(kids.size(), opt_.threads, 1, [&](size_t begin, size_t end, int) {
        for (size_t k = begin; k < end; ++k) solved[k] = SolveNode(kids[k], false);
      });
      for (size_t k = 0; k < kids.size(); ++k) children.emplace(kids[k], std::move(solved[k]));
    }
  }
  if (!std::isfinite(incumbent)) throw std::runtime_error("branch and bound found no solution of a feasible problem");

  // The optimum's own branches (at a boundary δb, the rough side, which is where it costs 0),
  // solved once more for its multipliers.
  std::vector<int> branch(n_);
  for (int j = 0; j < n_; ++j) {
    const ToleranceVariable& v = p_.variables[j];
    int b = 0;
    while (b + 1 < v.NumBranches() && best[j] >= v.points[b + 1] * (1 - 1e-12)) ++b;
    branch[j] = b;
  }
  const auto solved = leaves.find(branch);
  const NodeSolve s = solved != leaves.end() ? std::move(solved->second) : SolveNode(branch, false);
  leaves.clear();
  if (s.r.feasible && s.x_meets && p_.Cost(s.r.x) <= incumbent * (1 + 1e-9)) {
    best = s.r.x;
    incumbent = std::min(incumbent, p_.Cost(s.r.x));
  }
  out.x = best;
  out.cost = p_.Cost(best);
  out.lower_bound = std::min(out.cost, closed_bound);
  out.duality_gap = s.r.duality_gap;
  out.kkt_residual = s.r.kkt_residual;
  out.max_ratio = MaxRatio(best, &ratios);
  {
    const std::vector<double> e = PointErrors(p_, req_, p_.Tolerances(best), opt_.threads);
    for (size_t i = 0; i < e.size(); ++i) {
      const double rel = e[i] / p_.points[i].range;
      if (rel > out.max_relative) out.max_relative = rel, out.argmax_point = i;
    }
  }
  // Multipliers → sensitivities.
  std::vector<double> point_lambda(p_.points.size(), 0);
  const std::vector<ConvexConstraint>* cons = nullptr;
  std::vector<ConvexConstraint> worst_cons;
  if (req_.mode == StudyMode::kWorst) {
    for (const auto& cs : cuts_)
      for (const ConvexConstraint& c : cs) worst_cons.push_back(c);
    cons = &worst_cons;
  } else {
    cons = &static_;
  }
  if (s.r.feasible && s.r.lambda.size() == static_cast<int>(cons->size())) {
    for (size_t i = 0; i < cons->size(); ++i) {
      const double lam = s.r.lambda[i];
      const double h = (*cons)[i].Value(s.r.x);
      out.dcost_dscale -= lam * ((*cons)[i].linear ? 1 + h : 2 * (1 + h));
      point_lambda[s.owner[i]] += lam;
    }
  }
  double lambda_total = 0;
  for (double l : point_lambda) lambda_total += l;
  for (size_t i = 0; i < ratios.size(); ++i)
    if (ratios[i] > 1 - 1e-3 || (lambda_total > 0 && point_lambda[i] > 1e-3 * lambda_total))
      out.binding.push_back({i, ratios[i], point_lambda[i]});
  std::sort(out.binding.begin(), out.binding.end(),
            [](const BindingPoint& a, const BindingPoint& b) { return a.multiplier > b.multiplier; });
  const std::vector<VariableBox> boxes = Boxes(branch);
  for (int j = 0; j < n_; ++j) {
    const ToleranceVariable& v = p_.variables[j];
    VariableReport r;
    r.value = best[j];
    r.branch = branch[j];
    double d2;
    BoxCost(boxes[j], best[j], &r.cost, &r.cost_slope, &d2);
    r.rough_branch = boxes[j].fine.empty() && v.priced;
    if (s.r.feasible) r.multiplier_lower = s.r.lambda_lower[j], r.multiplier_upper = s.r.lambda_upper[j];
    const double tol = 1e-6 * std::max(boxes[j].upper - boxes[j].lower, 1e-12 * std::max(1.0, v.upper));
    r.at_lower = best[j] <= boxes[j].lower + tol;
    r.at_upper = best[j] >= boxes[j].upper - tol;
    out.variables.push_back(r);
  }
  finish_counts();
  return out;
}

}  // namespace

OptimizeResult OptimizeTolerances(const ToleranceProblem& problem, const Requirement& requirement,
                                  const OptimizeOptions& options) {
  if (problem.points.empty()) throw std::invalid_argument("the optimisation domain has no valid configuration");
  if (!(requirement.relative >= 0 && requirement.absolute_mm >= 0 && requirement.relative + requirement.absolute_mm > 0))
    throw std::invalid_argument("the requirement must be positive");
  Optimizer o(problem, requirement, options);
  return o.Run();
}

}  // namespace avs::optimize
