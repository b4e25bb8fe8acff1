// avs optimize: the cheapest tolerance plan that keeps the depth error within a requirement over
// the whole joint domain (issue 5), with its certificate, the configurations where the requirement
// binds, shadow prices, a verification with the exact model on the study's finer grid, and the
// cost-versus-accuracy curve. Method: docs/optimization.md.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <unistd.h>

#include "apps/command.h"
#include "model/io/parse_number.h"
#include "model/statistics.h"
#include "apps/flags.h"
#include "apps/study_json.h"
#include "model/budget.h"
#include "apps/support_study.h"
#include "apps/terminal.h"
#include "model/io/atomic_file.h"
#include "model/io/plan_file.h"
#include "model/optimize/plan_search.h"
#include "model/optimize/tolerance_optimizer.h"
#include "model/units.h"

DEFINE_string(requirement, "",
              "the accuracy requirement: a maximum relative depth error '6.5%', an absolute error "
              "everywhere '2mm' (any length unit), an absolute error at a stated range '0.3in@6in' "
              "(proportional to range), or 'plan:NAME': no worse than that plan (from --compare or "
              "--plans) in the same mode, model and study");
DEFINE_string(compare, "", "plan file whose plans are evaluated alongside the optimum (e.g. the paper's Table 1)");
DEFINE_string(optimize_steps, "",
              "grid steps of the optimisation grid, as --steps (default: every study step x 4); "
              "verification uses the study's grid (with --steps)");
DEFINE_int32(curve_points, 6, "points of the cost-versus-accuracy curve (0: none)");
DEFINE_string(curve_png, "", "also plot the curve to this PNG (runs /usr/bin/python3 with matplotlib)");
DEFINE_string(round_steps, "auto",
              "round the optimal tolerances down to multiples a drawing can carry, in the plan file's units: "
              "angle=STEP,length=STEP, 'auto' (0.01 deg or 0.0001 rad; 0.0001 in or 0.001 mm) or 'none'; the "
              "rounded plan is the one verified and written");

namespace avs::app {
namespace {

constexpr double kAccept = optimize::kAcceptRatio;

using optimize::OptimizeResult;
using optimize::Requirement;
using optimize::ToleranceProblem;

std::string Percent(double fraction, int precision = 3) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f %%", precision, 100 * fraction);
  return buf;
}

double ParseValue(const std::string& s, const std::string& what) {
  const auto v = io::ParseDouble(s);
  if (!v || !(*v > 0))
    throw std::runtime_error("--requirement: expected a positive number for " + what + ", got '" + s + "'");
  return *v;
}

// "2.5mm" → mm.
double ParseLength(const std::string& s) {
  size_t i = 0;
  while (i < s.size() && (std::isdigit(static_cast<unsigned char>(s[i])) || s[i] == '.' || s[i] == 'e' ||
                          s[i] == 'E' || s[i] == '+' || s[i] == '-'))
    ++i;
  const std::string unit = s.substr(i);
  const auto u = ParseLengthUnit(unit);
  if (!u) throw std::runtime_error("--requirement: '" + s + "' needs a length unit (mm, in, m, ...)");
  return ParseValue(s.substr(0, i), "a length") * u->millimetres;
}

struct RequirementSpec {
  Requirement requirement;
  std::string text;       // as given
  std::string from_plan;  // plan:NAME
  double at_range_mm = 0; // '...@range'
};


MonteCarloOptions VerificationMonteCarlo(StudyMode mode) {
  MonteCarloOptions mc = MonteCarloFromFlags();
  if (mode == StudyMode::kStatistical && mc.samples == 0)
    throw std::runtime_error("--mc_samples: the statistical mode is verified by Monte Carlo; give samples > 0");
  return mc;
}

// A sweep of one plan's tolerances in the mode, with a progress bar.
SweepResult Verify(const Head& head, const SweepDomain& domain, const Eigen::VectorXd& t, StudyMode mode,
                   ErrorModel model, const std::string& label) {
  ProgressBar bar(label, FLAGS_progress);
  SweepResult r = optimize::ModeSweep(head, domain, t, mode, model, VerificationMonteCarlo(mode), FLAGS_threads,
                                      bar.Callback());
  bar.Finish();
  return r;
}

// --round_steps: "auto" (by the plan file's units), "none", or angle=STEP,length=STEP in the plan
// file's units.
optimize::Rounding RoundingFromFlags(const io::FileUnits& u) {
  optimize::Rounding r;
  const std::string& f = FLAGS_round_steps;
  if (f == "none") return r;
  if (f == "auto" || f.empty()) {
    const std::string& a = u.angle.name;
    const std::string& l = u.length.name;
    r.angle_step = a == "deg" ? 0.01 * u.angle.radians : a == "rad" ? 1e-4 : 0;
    r.length_step = l == "in" ? 1e-4 * u.length.millimetres : l == "mm" ? 1e-3 : l == "m" ? 1e-6 * 1000 : 0;
    return r;
  }
  for (const FlagItem& item : ParseKeyValueFlag("round_steps", f, "auto, none or angle=STEP,length=STEP (plan file units)")) {
    const std::string& key = item.key;
    const auto v = io::ParseDouble(item.value);
    if (!v || !(*v > 0) || (key != "angle" && key != "length"))
      throw std::runtime_error("--round_steps: expected auto, none or angle=STEP,length=STEP (plan file units), got '" +
                               item.text + "'");
    (key == "angle" ? r.angle_step : r.length_step) = *v * (key == "angle" ? u.angle.radians : u.length.millimetres);
  }
  return r;
}

std::string VariableUnit(const io::FileUnits& u, const optimize::ToleranceVariable& v) {
  return v.angular ? u.angle.name : u.length.name;
}
double ToUnit(const io::FileUnits& u, const optimize::ToleranceVariable& v, double x) {
  return x / (v.angular ? u.angle.radians : u.length.millimetres);
}

SweepDomain OptimisationDomain(const io::HeadFile& hf, const SweepDomain& verification) {
  if (FLAGS_optimize_steps.empty()) {
    SweepDomain d = verification;
    for (SweepAxis& a : d.axes) a.step *= 4;
    return d;
  }
  // StudyFromFlags reads --steps; give it --optimize_steps for this one call.
  const std::string saved = FLAGS_steps;
  FLAGS_steps = FLAGS_optimize_steps;
  try {
    SweepDomain d = StudyFromFlags(hf);
    FLAGS_steps = saved;
    return d;
  } catch (const std::runtime_error& e) {
    FLAGS_steps = saved;
    std::string msg = e.what();
    if (msg.rfind("--steps", 0) == 0) msg = "--optimize_steps" + msg.substr(7);
    throw std::runtime_error(msg);
  }
}

// The curve as a PNG through /usr/bin/python3 and matplotlib (optional; the table and the JSON
// are the results). Written to a temporary name and renamed, so the PNG appears whole or not at all.
void PlotCurve(const nlohmann::json& curve, bool relative, StudyMode mode, const std::string& head) {
  char script_path[] = "/tmp/avs-curve-XXXXXX";
  const int fd = mkstemp(script_path);
  if (fd < 0) throw std::runtime_error("--curve_png: cannot create a temporary script");
  std::ostringstream py;
  py << "import json, os, sys\nimport matplotlib\nmatplotlib.use('Agg')\nimport matplotlib.pyplot as plt\n"
        "c = [p for p in json.load(sys.stdin) if p['feasible']]\n"
        "x = [p['requirement_percent'] if "
     << (relative ? "True" : "False")
     << " else p['requirement_absolute_mm'] for p in c]\n"
        "plt.plot(x, [p['cost'] for p in c], 'o-')\n"
        "plt.xlabel('requirement: max "
     << (relative ? "relative depth error (%)" : "depth error (mm)") << ", " << StudyModeName(mode)
     << " mode')\nplt.ylabel('relative cost (Table 2 model)')\nplt.grid(True)\n"
        "plt.title('"
     << head << ": cheapest tolerance plan vs accuracy')\n"
        "tmp = sys.argv[1] + '.tmp.png'\nplt.savefig(tmp, dpi=120)\nos.replace(tmp, sys.argv[1])\n";
  const std::string text = py.str();
  const bool wrote = write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  close(fd);
  int status = -1;
  if (wrote) {
    const std::string cmd = std::string("/usr/bin/python3 ") + script_path + " '" + FLAGS_curve_png + "'";
    if (FILE* p = popen(cmd.c_str(), "w")) {
      const std::string data = curve.dump();
      fwrite(data.data(), 1, data.size(), p);
      status = pclose(p);
    }
  }
  unlink(script_path);
  if (status != 0) throw std::runtime_error("--curve_png: plotting with /usr/bin/python3 and matplotlib failed");
}

int Run() {
  if (FLAGS_head.empty()) throw std::runtime_error("--head is required");
  if (FLAGS_plans.empty()) throw std::runtime_error("--plans is required (a plan file with free features)");
  if (FLAGS_requirement.empty()) throw std::runtime_error("--requirement is required, e.g. --requirement 6.5% or plan:1");
  if (FLAGS_curve_points < 0) throw std::runtime_error("--curve_points: must not be negative");
  if (FLAGS_curve_png.find('\'') != std::string::npos) throw std::runtime_error("--curve_png: a path without single quotes, please");
  const io::HeadFile hf = io::LoadHeadFile(FLAGS_head);
  const Head& head = hf.head;
  RequireStereoHead(hf.head.num_cameras(), hf.path, "optimize");
  const SweepDomain verification = StudyFromFlags(hf);
  if (verification.kind != SweepDomain::Kind::kGrid)
    throw std::runtime_error("--path_steps: avs optimize needs a grid (the requirement holds over the whole domain)");
  // model/budget.h: the verification sweep (with its Monte Carlo) and the curve's re-optimisations.
  CheckBudget(EstimateSweep(verification, 2 + std::max(0, FLAGS_curve_points), FLAGS_mc_samples, "the verification sweep"),
              FLAGS_allow_large);
  const SweepDomain opt_domain = OptimisationDomain(hf, verification);
  CheckBudget(EstimateSweep(opt_domain, 50 * (1 + std::max(0, FLAGS_curve_points)), 0, "the optimisation and its curve"),
              FLAGS_allow_large);
  const ErrorModel model = ParseErrorModel(FLAGS_model);
  const StudyMode mode = ParseStudyMode(FLAGS_mode);
  const io::PlanFile plans = io::LoadPlanFile(FLAGS_plans, head);
  std::optional<io::PlanFile> compare;
  if (!FLAGS_compare.empty()) compare = io::LoadPlanFile(FLAGS_compare, head);

  // The plan to optimise: --plan, or the first with a free feature.
  const TolerancePlan* plan = nullptr;
  for (const TolerancePlan& p : plans.plans) {
    bool any_free = false;
    for (const PlanPart& part : p.parts)
      for (const Feature& f : part.features) any_free |= f.free;
    if (FLAGS_plan.empty() ? any_free && !plan : p.name == FLAGS_plan) plan = &p;
  }
  if (!plan)
    throw std::runtime_error(FLAGS_plan.empty() ? FLAGS_plans + ": no plan has a free feature (mark features free: true)"
                                                : "--plan: no plan named '" + FLAGS_plan + "' in " + FLAGS_plans);

  // The requirement.
  RequirementSpec spec;
  spec.text = FLAGS_requirement;
  Requirement& req = spec.requirement;
  req.mode = mode;
  const double confidence = FLAGS_mc_percentile / 100;
  if (mode == StudyMode::kStatistical) {
    if (!(confidence > 0 && confidence < 1)) throw std::runtime_error("--mc_percentile: the confidence must be in (0, 100)");
    req.statistical_factor = TwoSidedNormalQuantile(confidence) / 3;
  }
  const std::string& rs = FLAGS_requirement;
  if (rs.rfind("plan:", 0) == 0) {
    spec.from_plan = rs.substr(5);
    const TolerancePlan* ref = compare ? compare->Find(spec.from_plan) : nullptr;
    if (!ref) ref = plans.Find(spec.from_plan);
    if (!ref) throw std::runtime_error("--requirement: no plan '" + spec.from_plan + "' in --compare or --plans");
    // "No worse" in the study's metric: the plan's largest relative error for a relative study,
    // its largest |E| (mm) for an absolute or working-distance one (|E|/D with one D for every
    // point is the absolute error scaled). A relative bound in an absolute study would let the
    // optimum exceed the plan's largest |E| at the far points.
    const bool relative = verification.metric == ErrorMetric::kRelative;
    Requirement probe = req;
    (relative ? probe.relative : probe.absolute_mm) = 1;
    const SweepResult r = Verify(head, verification, ref->ToleranceVector(head), mode, model, "plan " + ref->name);
    (relative ? req.relative : req.absolute_mm) = optimize::SweepRatio(r, mode, probe);
  } else if (!rs.empty() && rs.back() == '%') {
    req.relative = ParseValue(rs.substr(0, rs.size() - 1), "a percentage") / 100;
  } else if (const size_t at = rs.find('@'); at != std::string::npos) {
    spec.at_range_mm = ParseLength(rs.substr(at + 1));
    req.relative = ParseLength(rs.substr(0, at)) / spec.at_range_mm;
  } else {
    req.absolute_mm = ParseLength(rs);
  }
  auto describe_req = [&](const Requirement& r) {
    std::ostringstream os;
    if (r.relative > 0) os << Percent(r.relative) << " of range";
    if (r.absolute_mm > 0) os << (r.relative > 0 ? " + " : "") << r.absolute_mm << " mm";
    return os.str();
  };

  std::cout << "avs optimize: " << head.name() << ", plan '" << plan->name << "' of " << FLAGS_plans << ", mode "
            << StudyModeName(mode);
  if (mode == StudyMode::kStatistical)
    std::cout << " (k = " << req.statistical_factor << " x RSS: normal errors, sigma = t/3, " << FLAGS_mc_percentile
              << " % confidence)";
  std::cout << ", requirement " << describe_req(req)
            << (spec.from_plan.empty() ? "" : " (no worse than plan " + spec.from_plan + ", " +
                                                  ErrorModelName(model) + " model, study grid)")
            << "\n";

  // The search (model/optimize/plan_search.h): optimise on the coarse grid, verify the rounded plan
  // on the study grid, refine and correct until it holds.
  optimize::PlanSearchOptions search_options;
  search_options.model = model;
  search_options.monte_carlo = VerificationMonteCarlo(mode);
  search_options.optimize.threads = FLAGS_threads;
  search_options.rounding = RoundingFromFlags(plans.units);
  ProgressBar bar("search", FLAGS_progress);
  search_options.log = [&](const std::string& line) {
    bar.Clear();  // the line goes on its own line, not onto the end of the bar
    std::cout << "  verification " << line << "\n" << std::flush;
  };
  search_options.progress_for = [&](const std::string& label) { return bar.Callback(label); };
  optimize::PlanSearchResult search =
      optimize::FindVerifiedPlan(head, opt_domain, verification, *plan, req, search_options);
  bar.Finish();
  const ToleranceProblem& problem = search.problem;
  const ToleranceProblem& fine = search.study;
  const OptimizeResult& res = search.optimum;
  std::cout << "  optimisation grid: " << opt_domain.NumConfigurations() << " configurations x "
            << opt_domain.NumPoints() << " " << StudyPointKindName(opt_domain.point_kind) << " point(s), "
            << search.coarse_points << " evaluated (" << problem.coverage.behind << " behind a camera, "
            << problem.coverage.degenerate << " degenerate, " << problem.coverage.not_visible << " not visible, "
            << problem.coverage.outside_depth << " outside the depth range left out)\n"
            << "  verification grid: " << verification.NumConfigurations() << " configurations, " << fine.points.size()
            << " evaluated, first-order and exact models\n"
            << "  variables:\n";
  EnforceCoverage(hf, verification, fine.coverage, "avs optimize (verification grid)");
  EnforceCoverage(hf, opt_domain, problem.coverage, "avs optimize (optimisation grid)");
  for (const optimize::ToleranceVariable& v : problem.variables) {
    std::string feats;
    for (const auto& [part, q] : v.features) feats += (feats.empty() ? "" : ", ") + FeatureLabel(*plan, part, q);
    std::printf("    %-20s %-48s [%.5g, %.5g] %s%s%s\n", v.label.c_str(), feats.c_str(), ToUnit(hf.units, v, v.lower),
                ToUnit(hf.units, v, v.upper), VariableUnit(hf.units, v).c_str(),
                v.priced ? (v.NumBranches() > 1 ? ", fine or rough" : "") : ", unpriced: held at its upper bound",
                "");
  }
  nlohmann::json out = {{"schema_version", kStudySchemaVersion},
                        {"command", "optimize"},
                        {"head", head.name()},
                        {"head_file", hf.path},
                        {"plans_file", FLAGS_plans},
                        {"plan", plan->name},
                        {"mode", StudyModeName(mode)},
                        {"model", ErrorModelName(model)},
                        {"requirement", {{"text", spec.text},
                                         {"mode", StudyModeName(mode)},
                                         {"relative_percent", 100 * req.relative},
                                         {"absolute_mm", req.absolute_mm},
                                         {"at_range_mm", spec.at_range_mm},
                                         {"from_plan", spec.from_plan},
                                         {"statistical_factor", mode == StudyMode::kStatistical ? req.statistical_factor : 0.0},
                                         {"confidence_percent", mode == StudyMode::kStatistical ? FLAGS_mc_percentile : 0.0}}},
                        {"optimisation_grid", StudyJson(hf, opt_domain)},
                        {"verification_grid", StudyJson(hf, verification)}};
  out["optimisation_grid"]["evaluated"] = problem.points.size();
  out["verification_grid"]["evaluated"] = fine.points.size();
  const std::vector<std::string> inputs = {FLAGS_head, FLAGS_plans, FLAGS_compare};

  if (!res.feasible) {
    const Eigen::VectorXd tb = problem.Tolerances(res.best_x);
    std::cout << "\n  INFEASIBLE: the requirement " << describe_req(req)
              << " cannot be met within the variables' ranges (tightest economic tolerances)"
              << (res.infeasible_proved ? "" : "; NOT PROVED: the convex solver ran out of steps before it could show either way, "
                                               "so the best reachable below is only what it reached")
              << ".\n"
              << "  best reachable on the optimisation grid: " << res.best_ratio << " x the requirement";
    if (req.absolute_mm == 0) std::cout << " = " << Percent(res.best_ratio * req.relative) << " max relative error";
    std::cout << ", cost " << problem.Cost(res.best_x) << ", at:\n";
    nlohmann::json best = nlohmann::json::array();
    for (int j = 0; j < problem.num_variables(); ++j) {
      const auto& v = problem.variables[j];
      std::printf("    %-20s %.5g %s\n", v.label.c_str(), ToUnit(hf.units, v, res.best_x[j]), VariableUnit(hf.units, v).c_str());
      best.push_back({{"variable", v.label}, {"value", ToUnit(hf.units, v, res.best_x[j])}, {"unit", VariableUnit(hf.units, v)}});
    }
    out["feasible"] = false;
    out["infeasibility_proved"] = res.infeasible_proved;
    out["best_reachable"] = {{"ratio_to_requirement", res.best_ratio},
                             {"max_relative_error_percent",
                              req.absolute_mm == 0 ? nlohmann::json(100 * res.best_ratio * req.relative) : nullptr},
                             {"max_error_mm", req.relative == 0 ? nlohmann::json(res.best_ratio * req.absolute_mm) : nullptr},
                             {"cost", problem.Cost(res.best_x)},
                             {"tolerances", best}};
    (void)tb;
    if (!FLAGS_json.empty()) io::WriteFileAtomically(FLAGS_json, out.dump(2) + "\n", inputs);
    std::cout << "\navs optimize: infeasible requirement " << describe_req(req) << "; best reachable "
              << res.best_ratio << " x it" << (FLAGS_json.empty() ? "" : "; JSON " + FLAGS_json) << "\n";
    return kExitFailure;
  }

  const optimize::Verification& ver = search.verification;
  const double fine_first = ver.first_order, fine_model = ver.model, fine_exact = ver.exact;
  const bool verified = search.verified;
  const TolerancePlan optimal = problem.PlanWith(search.x, plan->name + "-optimal",
                                                 "cheapest plan for " + describe_req(req) + " (" + StudyModeName(mode) + " mode)");
  const double opt_ratio = optimize::MaxRatio(problem, req, problem.Tolerances(search.x), FLAGS_threads);
  // Errors as a fraction (relative requirement) or in mm (absolute): the `*_percent` / `*_mm` JSON
  // fields; null when the requirement mixes both (the ratio is then the figure).
  auto percent_of = [&](double ratio) -> nlohmann::json {
    if (req.absolute_mm == 0) return 100 * ratio * req.relative;
    return nullptr;
  };
  auto mm_of = [&](double ratio) -> nlohmann::json {
    if (req.relative == 0) return ratio * req.absolute_mm;
    return nullptr;
  };

  // Report.
  const double scale_to_req = req.absolute_mm > 0 && req.relative == 0 ? req.absolute_mm : 100 * req.relative;
  const std::string req_unit = req.absolute_mm > 0 && req.relative == 0 ? "mm" : "percentage point";
  const double dcost_dreq = res.dcost_dscale / scale_to_req;
  std::cout << "\noptimal plan (cost " << search.cost << " rounded to drawing steps, " << res.cost
            << " as computed; global lower bound " << res.lower_bound << ", " << res.nodes
            << " branch-and-bound nodes, " << res.convex_solves << " convex solves"
            << (mode == StudyMode::kWorst ? ", " + std::to_string(res.cuts) + " cuts" : "") << "):\n";
  std::printf("  %-20s %12s %8s %-6s %12s %14s %14s\n", "variable", "tolerance", "", "branch", "cost", "d cost/d tol",
              "shadow price");
  nlohmann::json tol_json = nlohmann::json::array();
  for (int j = 0; j < problem.num_variables(); ++j) {
    const auto& v = problem.variables[j];
    const auto& r = res.variables[j];
    const double u = v.angular ? hf.units.angle.radians : hf.units.length.millimetres;
    const std::string bound = r.at_lower ? "branch lower" : r.at_upper ? "branch upper" : "";
    const double shadow = r.at_lower ? r.multiplier_lower * u : r.at_upper ? r.multiplier_upper * u : 0;
    std::printf("  %-20s %12.5g %-8s %-6s %12.4f %14.4g %14.4g %s\n", v.label.c_str(), ToUnit(hf.units, v, search.x[j]),
                VariableUnit(hf.units, v).c_str(), !v.priced ? "-" : r.rough_branch ? "rough" : "fine", r.cost,
                r.cost_slope * u, shadow, bound.empty() ? "" : ("(at " + bound + " bound)").c_str());
    nlohmann::json feats = nlohmann::json::array();
    for (const auto& [part, q] : v.features) feats.push_back(FeatureLabel(*plan, part, q));
    tol_json.push_back({{"variable", v.label},
                        {"features", feats},
                        {"value", ToUnit(hf.units, v, search.x[j])},
                        {"computed_value", ToUnit(hf.units, v, r.value)},
                        {"unit", VariableUnit(hf.units, v)},
                        {"lower", ToUnit(hf.units, v, v.lower)},
                        {"upper", ToUnit(hf.units, v, v.upper)},
                        {"priced", v.priced},
                        {"branch", !v.priced ? "unpriced" : r.rough_branch ? "rough" : "fine"},
                        {"cost", r.cost},
                        {"cost_slope_per_unit", r.cost_slope * u},
                        {"multiplier_lower_per_unit", r.multiplier_lower * u},
                        {"multiplier_upper_per_unit", r.multiplier_upper * u},
                        {"at_bound", bound}});
  }
  std::cout << "  d cost / d requirement: " << dcost_dreq << " per " << req_unit
            << " (from the multipliers; negative: a looser requirement is cheaper)\n"
            << "  certificate: duality gap " << res.duality_gap << ", KKT residual " << res.kkt_residual
            << ", branch-and-bound gap " << res.cost - res.lower_bound << "\n";
  if (res.unresolved_nodes > 0)
    std::cout << "  WARNING: " << res.unresolved_nodes << " branch-and-bound node(s) ended their convex solve neither "
              << "feasible nor proved infeasible (step budget); they were branched on, and the lower bound holds without "
              << "them (it is weaker)\n";
  std::cout
            << "  error / requirement: optimisation grid (first order) " << opt_ratio << "; study grid: first order "
            << fine_first << ", exact " << fine_exact;
  if (model != ErrorModel::kFirstOrder && model != ErrorModel::kExact) std::cout << ", " << ErrorModelName(model) << " " << fine_model;
  std::cout << (verified ? "  (verified)" : "  (NOT VERIFIED)") << "\n";
  std::cout << "  " << search.rounds << " verification round(s): " << search.added_points
            << " study-grid point(s) added to the optimisation points (" << search.refinements << " refinement(s), "
            << search.corrected_points << " bound correction(s) where the exact model exceeds the first order); "
            << problem.points.size() << " points now\n";
  const ConfigurationRecord& at = ver.exact_sweep.records[ver.argmax_exact];
  std::cout << "  exact maximum at " << DescribeConfiguration(hf, verification, at.configuration) << "\n";

  std::cout << "  binding configurations (optimisation grid, by multiplier):\n";
  nlohmann::json binding = nlohmann::json::array();
  for (size_t b = 0; b < res.binding.size(); ++b) {
    const optimize::BindingPoint& bp = res.binding[b];
    const optimize::EvaluationPoint& pt = problem.points[bp.point];
    const SweepDomain& dom = bp.point < search.coarse_points ? opt_domain : verification;
    if (b < 8)
      std::printf("    %-40s ratio %.6f  multiplier %.4g\n", DescribeConfiguration(hf, dom, pt.configuration).c_str(),
                  bp.ratio, bp.multiplier);
    binding.push_back({{"at", ConfigurationJson(hf, dom, pt.configuration)},
                       {"grid", bp.point < search.coarse_points ? "optimisation" : "study (added)"},
                       {"bound_scale", pt.bound_scale},
                       {"point", pt.point},
                       {"range_mm", pt.range},
                       {"ratio", bp.ratio},
                       {"multiplier", bp.multiplier}});
  }
  if (res.binding.size() > 8) std::cout << "    ... " << res.binding.size() - 8 << " more in the JSON\n";

  out["feasible"] = true;
  out["optimal"] = {{"cost", search.cost},
                    {"lower_bound", res.lower_bound},
                    {"certificate", {{"duality_gap", res.duality_gap},
                                     {"kkt_residual", res.kkt_residual},
                                     {"branch_and_bound_gap", res.cost - res.lower_bound},
                                     {"nodes", res.nodes},
                                     {"convex_solves", res.convex_solves},
                                     {"cuts", res.cuts},
                                     {"newton_steps", res.newton_steps},
                                     {"unresolved_nodes", res.unresolved_nodes}}},
                    {"error", {{"optimisation_grid_first_order_ratio", opt_ratio},
                               {"verification_grid_first_order_ratio", fine_first},
                               {"verification_grid_model_ratio", fine_model},
                               {"verification_grid_exact_ratio", fine_exact},
                               {"optimisation_grid_first_order_percent", percent_of(opt_ratio)},
                               {"verification_grid_first_order_percent", percent_of(fine_first)},
                               {"verification_grid_exact_percent", percent_of(fine_exact)},
                               {"optimisation_grid_first_order_mm", mm_of(opt_ratio)},
                               {"verification_grid_first_order_mm", mm_of(fine_first)},
                               {"verification_grid_exact_mm", mm_of(fine_exact)},
                               {"exact_max_at", ConfigurationJson(hf, verification, at.configuration)},
                               {"verified", verified},
                               {"rounds", search.rounds},
                               {"refinements", search.refinements},
                               {"corrections", search.corrections},
                               {"corrected_points", search.corrected_points},
                               {"added_configurations", search.added_points},
                               {"optimisation_points", problem.points.size()},
                               {"rounding", {{"angle_step", search_options.rounding.angle_step / hf.units.angle.radians},
                                             {"angle_unit", hf.units.angle.name},
                                             {"length_step", search_options.rounding.length_step / hf.units.length.millimetres},
                                             {"length_unit", hf.units.length.name}}},
                               {"cost_as_computed", res.cost}}},
                    {"tolerances", tol_json},
                    {"dcost_drequirement", dcost_dreq},
                    {"dcost_drequirement_unit", "cost per " + req_unit},
                    {"binding", binding}};

  // Comparison with other plans (e.g. Table 1), same mode, model and study grid.
  nlohmann::json cmp = nlohmann::json::array();
  if (compare) {
    std::cout << "\ncomparison (" << StudyModeName(mode) << " mode, " << ErrorModelName(model) << " model, study grid):\n";
    std::printf("  %-16s %10s %14s  %s\n", "plan", "cost", "max error", "meets the requirement");
    auto row = [&](const std::string& name, double cost, double ratio) {
      const bool meets = ratio <= kAccept;
      std::printf("  %-16s %10.3f %14s  %s\n", name.c_str(), cost,
                  req.absolute_mm == 0 ? Percent(ratio * req.relative).c_str() : (std::to_string(ratio) + " x").c_str(),
                  meets ? "yes" : "no");
      cmp.push_back({{"plan", name}, {"cost", cost}, {"ratio", ratio},
                     {"max_relative_error_percent", percent_of(ratio)}, {"max_error_mm", mm_of(ratio)}, {"meets", meets}});
    };
    row(optimal.name, search.cost, fine_model);
    for (const TolerancePlan& p : compare->plans)
      row(p.name, ComputePlanCost(p).total,
          optimize::SweepRatio(Verify(head, verification, p.ToleranceVector(head), mode, model, "plan " + p.name),
                               mode, req));
  }
  out["comparison"] = cmp;

  // Cost-versus-accuracy curve: from just above the best reachable to the cheapest plan's error.
  nlohmann::json curve = nlohmann::json::array();
  if (FLAGS_curve_points > 0) {
    const std::vector<double> scales =
        optimize::CurveScales(problem, req, res.best_ratio, FLAGS_curve_points, FLAGS_threads);
    std::vector<optimize::CurvePoint> points;
    {
      ProgressBar bar("curve", FLAGS_progress);
      // The curve's point at the requirement itself is the search's last solve (same problem).
      points = optimize::CostAccuracyCurve(problem, fine, req, scales, search_options.optimize, bar.Callback(), &res);
      bar.Finish();
    }
    std::cout << "\ncost-accuracy curve (optimisation grid, first order, unrounded; study-grid first-order check):\n";
    std::printf("  %14s %10s %14s %14s  %s\n", "requirement", "cost", "error (opt)", "error (study)", "rough / at upper");
    for (const optimize::CurvePoint& c : points) {
      Requirement rk = req;
      rk.relative *= c.scale;
      rk.absolute_mm *= c.scale;
      const std::string rtext = req.absolute_mm == 0 ? Percent(rk.relative) : std::to_string(rk.absolute_mm) + " mm";
      if (!c.feasible) {
        const bool proved = c.optimum.infeasible_proved;
        std::printf("  %14s %10s\n", rtext.c_str(), proved ? "infeasible" : "infeasible (NOT PROVED: solver budget)");
        curve.push_back({{"requirement_percent", req.absolute_mm == 0 ? nlohmann::json(100 * rk.relative) : nullptr},
                         {"requirement_absolute_mm", rk.absolute_mm}, {"feasible", false},
                         {"infeasibility_proved", proved}});
        continue;
      }
      const double eo = c.ratio_optimisation, ef = c.ratio_study;
      std::string rough;
      nlohmann::json tj = nlohmann::json::object();
      for (int j = 0; j < problem.num_variables(); ++j) {
        const auto& v = problem.variables[j];
        if (c.optimum.variables[j].rough_branch || c.optimum.variables[j].at_upper) rough += (rough.empty() ? "" : " ") + v.label;
        tj[v.label + "_" + VariableUnit(hf.units, v)] = ToUnit(hf.units, v, c.optimum.x[j]);
      }
      auto shown = [&](double ratio) {
        return req.absolute_mm == 0 ? Percent(ratio * rk.relative) : std::to_string(ratio * rk.absolute_mm) + " mm";
      };
      std::printf("  %14s %10.4f %14s %14s  %s\n", rtext.c_str(), c.optimum.cost, shown(eo).c_str(), shown(ef).c_str(),
                  rough.c_str());
      auto pct = [&](double ratio) -> nlohmann::json {
        return req.absolute_mm == 0 ? nlohmann::json(100 * ratio * rk.relative) : nullptr;
      };
      auto mm = [&](double ratio) -> nlohmann::json {
        return req.relative == 0 ? nlohmann::json(ratio * rk.absolute_mm) : nullptr;
      };
      curve.push_back({{"requirement_percent", req.absolute_mm == 0 ? nlohmann::json(100 * rk.relative) : nullptr},
                       {"requirement_absolute_mm", rk.absolute_mm},
                       {"feasible", true},
                       {"cost", c.optimum.cost},
                       {"lower_bound", c.optimum.lower_bound},
                       {"error_optimisation_grid_ratio", eo},
                       {"error_verification_grid_first_order_ratio", ef},
                       {"error_optimisation_grid_percent", pct(eo)},
                       {"error_verification_grid_first_order_percent", pct(ef)},
                       {"error_optimisation_grid_mm", mm(eo)},
                       {"error_verification_grid_first_order_mm", mm(ef)},
                       {"dcost_dscale", c.optimum.dcost_dscale},
                       {"tolerances", tj}});
    }
  }
  out["curve"] = curve;

  out["verified"] = verified;
  if (!FLAGS_out.empty() && !verified) {
    std::cout << "\n  NOT VERIFIED after " << search.rounds << " round(s): the plan does not meet the requirement on "
              << "the study grid, so no plan file is written (" << FLAGS_out << ")\n";
  } else if (!FLAGS_out.empty()) {
    const std::string header = "Written by avs optimize: the cheapest plan for " + describe_req(req) + " in the " +
                               StudyModeName(mode) + " mode (" + FLAGS_head + ", " + FLAGS_plans + ", plan " +
                               plan->name + ").\nCost " + std::to_string(res.cost) + "; exact model on the study grid: " +
                               std::to_string(fine_exact) + " x the requirement.";
    io::WriteFileAtomically(FLAGS_out, io::FormatPlanFile({optimal}, head, plans.units, header), inputs);
    out["plan_file"] = FLAGS_out;
  }
  if (!FLAGS_json.empty()) io::WriteFileAtomically(FLAGS_json, out.dump(2) + "\n", inputs);
  if (!FLAGS_curve_png.empty() && !curve.empty()) PlotCurve(curve, req.absolute_mm == 0, mode, head.name());
  std::cout << "\navs optimize: cost " << search.cost << " for " << describe_req(req) << " (" << StudyModeName(mode)
            << " mode); exact error on the study grid " << fine_exact << " x the requirement"
            << (verified ? "" : " (VIOLATED)") << (FLAGS_out.empty() || !verified ? "" : "; plan " + FLAGS_out)
            << (FLAGS_json.empty() ? "" : "; JSON " + FLAGS_json) << "\n";
  return verified ? kExitOk : kExitFailure;
}

}  // namespace

AVS_COMMAND("optimize", "the cheapest tolerance plan that meets a depth-accuracy requirement, with certificate and curve",
            "avs optimize --head datasets/heads/triclops.yaml --plans datasets/plans/triclops-optimize.yaml "
            "--compare datasets/plans/triclops-table1.yaml --requirement plan:1 --mode paper "
            "--optimize_steps tilt=2,vergence=2 --out optimal.yaml --json optimize.json",
            {"head", "plans", "plan", "mode", "model", "requirement", "compare", "optimize_steps", "curve_points",
             "curve_png", "round_steps", "out", "json", "threads", "seed", "progress", "steps", "image_point",
             "gaze_distances", "workspace_points", "field_of_view", "depth_range", "mc_samples",
             "mc_percentile", "allow_large"},
            Run);

}  // namespace avs::app
