// avs design: the depth-error study of a head for one or more tolerance plans (paper Section 4
// and 6): per plan the maximum relative error (paper signs, worst signs, RSS, Monte Carlo), where
// it occurs, the relative cost, and the sensitivity ranking. With --as_built, also the built
// head's error without and with compensation.
#include <cstdio>
#include <iostream>
#include <sstream>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/study_json.h"
#include "model/budget.h"
#include "apps/support_study.h"
#include "apps/terminal.h"
#include "model/io/atomic_file.h"
#include "model/io/plan_file.h"
#include "model/units.h"

DEFINE_string(sensitivity_plan, "", "plan whose sensitivity ranking is printed (default: the first)");
DEFINE_bool(worst_signs, false,
            "also compute the worst-sign column when the headline mode is paper or statistical (the exact "
            "search, most of a sweep's work; always on with --mode worst)");

namespace avs::app {
namespace {

// Whether an as-built `weak` note (calib/as_built.cc WeakDirectionNote: "trades with <label>
// (+c), ...: <remedy>") lists a target-pose coordinate ("target.rz", "target[board].tz") among
// what the error trades with. Only the list counts: the remedy may say "another target
// placement" for an error that trades with link errors alone.
bool TradesWithTargetPose(const std::string& weak) {
  const std::string list = weak.substr(0, weak.find(':'));
  for (size_t at = list.find("target"); at != std::string::npos; at = list.find("target", at + 1)) {
    const bool starts_label = at == 0 || list[at - 1] == ' ';
    const char next = at + 6 < list.size() ? list[at + 6] : '\0';
    if (starts_label && (next == '.' || next == '[')) return true;
  }
  return false;
}

struct PlanOutcome {
  const TolerancePlan* plan;
  SweepResult sweep;
  PlanCost cost;
  SensitivityResult sensitivity;
};

std::string Percent(double fraction, int precision = 2) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f %%", precision, 100 * fraction);
  return buf;
}

nlohmann::json SensitivityJson(const io::HeadFile& hf, const SweepDomain& d, const TolerancePlan& plan,
                               const SensitivityResult& s) {
  nlohmann::json rank = nlohmann::json::array();
  for (const FeatureSensitivity& f : s.ranking)
    rank.push_back({{"feature", FeatureLabel(plan, f.part, f.parameter)},
                    {"part", plan.parts[f.part].name},
                    {"parameter", DhErrorName(f.parameter)},
                    {"tolerance", ToFileUnits(hf.units, f.parameter, f.tolerance)},
                    {"tolerance_unit", FileUnitName(hf.units, f.parameter)},
                    {"share_percent", 100 * f.share},
                    {"alone_percent", 100 * f.alone},
                    {"without_percent", 100 * f.without}});
  return {{"model", "first-order"},
          {"signs", "paper"},
          {"max_relative_error_percent", 100 * s.max_relative},
          {"at", ConfigurationJson(hf, d, s.argmax_configuration)},
          {"ranking", rank}};
}

int Run() {
  if (FLAGS_head.empty() && FLAGS_as_built.empty()) throw std::runtime_error("--head is required (or --as_built)");
  if (FLAGS_plans.empty() && FLAGS_as_built.empty()) throw std::runtime_error("--plans is required (or --as_built)");
  const io::HeadFile hf = io::LoadHeadFile(FLAGS_as_built.empty() ? FLAGS_head : FLAGS_as_built);
  if (!FLAGS_as_built.empty() && !hf.as_built)
    throw std::runtime_error(FLAGS_as_built + ": no as_built block (write one with `avs identify`)");
  RequireStereoHead(hf.head.num_cameras(), hf.path, "design");
  const SweepDomain domain = StudyFromFlags(hf);
  const ErrorModel model = ParseErrorModel(FLAGS_model);
  const StudyMode mode = ParseStudyMode(FLAGS_mode);
  SweepOptions options;
  options.model = model;
  // The exact worst-sign search is most of a sweep's work: only when the worst mode or its column
  // is asked for.
  options.worst = mode == StudyMode::kWorst || FLAGS_worst_signs;
  options.monte_carlo = MonteCarloFromFlags();
  options.threads = FLAGS_threads;

  std::optional<io::PlanFile> plans;
  std::vector<const TolerancePlan*> selected;
  if (!FLAGS_plans.empty()) {
    plans = io::LoadPlanFile(FLAGS_plans, hf.head);
    for (const TolerancePlan& p : plans->plans)
      if (FLAGS_plan.empty() || p.name == FLAGS_plan) selected.push_back(&p);
    if (selected.empty()) throw std::runtime_error("--plan: no plan named '" + FLAGS_plan + "' in " + FLAGS_plans);
  }
  const std::vector<std::string> inputs = {FLAGS_head, FLAGS_plans, FLAGS_as_built};
  io::OutputSet outputs(inputs);  // every output or none (model/io/atomic_file.h)
  outputs.Check(FLAGS_json);
  outputs.Check(FLAGS_csv);

  CheckBudget(EstimateSweep(domain, selected.size() + (hf.as_built ? 1 : 0), options.monte_carlo.samples, "the study"),
              FLAGS_allow_large);  // model/budget.h: before anything is built
  const size_t n_eval = domain.NumConfigurations() * domain.NumPoints();
  std::cout << "avs design: " << hf.head.name() << ", " << selected.size() << " plan(s), "
            << (domain.kind == SweepDomain::Kind::kGrid ? "grid" : "simultaneous path") << " of "
            << domain.NumConfigurations() << " configurations x " << domain.NumPoints() << " "
            << StudyPointKindName(domain.point_kind) << " point(s), model " << ErrorModelName(model) << ", headline mode " << StudyModeName(mode)
            << ", Monte Carlo " << options.monte_carlo.samples << " samples ("
            << FLAGS_mc_distribution << ", p" << options.monte_carlo.percentile << ", seed " << FLAGS_seed << ")\n";

  std::vector<PlanOutcome> outcomes;
  std::vector<std::string> warnings;
  if (!selected.empty()) {
    // Every plan's sweep and ranking in one pass: P^N and G once per configuration.
    ProgressBar bar(std::to_string(selected.size()) + " plan(s)", FLAGS_progress);
    options.progress = bar.Callback("sweep");
    std::vector<PlanStudy> studies = StudyPlans(hf.head, domain, selected, options);
    bar.Finish();
    for (size_t p = 0; p < selected.size(); ++p)
      outcomes.push_back(
          {selected[p], std::move(studies[p].sweep), ComputePlanCost(*selected[p]), std::move(studies[p].sensitivity)});
    const std::string w = EnforceCoverage(hf, domain, outcomes.front().sweep.coverage, "avs design");
    if (!w.empty()) warnings.push_back(w);
  }

  nlohmann::json out = {{"schema_version", kStudySchemaVersion},
                        {"command", "design"},
                        {"head", hf.head.name()},
                        {"head_file", hf.path},
                        {"plans_file", FLAGS_plans},
                        {"model", ErrorModelName(model)},
                        {"mode", StudyModeName(mode)},
                        {"metric", ErrorMetricName(domain.metric)},
                        {"study", StudyJson(hf, domain)},
                        {"monte_carlo", {{"samples", options.monte_carlo.samples},
                                         {"distribution", FLAGS_mc_distribution},
                                         {"percentile", options.monte_carlo.percentile},
                                         {"seed", FLAGS_seed}}}};
  if (!outcomes.empty()) {
    const SweepResult& first = outcomes.front().sweep;
    const Coverage& c = first.coverage;
    std::cout << "  evaluated " << c.valid << " of " << c.total << "; left out: " << c.behind
              << " with the point behind a camera, " << c.degenerate << " degenerate (parallel rays or no gaze), "
              << c.not_visible << " outside the field of view, " << c.outside_depth << " outside the depth range\n"
              << "  errors stated as " << MetricDescription(hf, domain) << "\n\n";
    out["left_out"] = {{"behind_camera", c.behind}, {"degenerate", c.degenerate}, {"not_visible", c.not_visible},
                       {"outside_depth_range", c.outside_depth}, {"evaluated", c.valid}, {"total", c.total}};
    std::printf("%-6s %10s %10s %10s %10s  %-32s %9s %7s  %s\n", "plan", "paper", "worst", "RSS",
                ("MC p" + std::to_string(static_cast<int>(options.monte_carlo.percentile))).c_str(),
                "where the headline max occurs", "range", "cost", "flags");
    nlohmann::json plans_json = nlohmann::json::array();
    for (const PlanOutcome& o : outcomes) {
      const ModeSummary& h = Headline(o.sweep, mode);
      const ConfigurationRecord& at = o.sweep.records[MetricArgmax(h, domain)];
      auto cell = [&](const ModeSummary& m) { return m.present ? FormatMetric(hf, domain, MetricMax(m, domain)) : "-"; };
      std::string flags;
      if (o.cost.rough_features) flags += std::to_string(o.cost.rough_features) + " rough ";
      if (o.cost.too_tight) flags += std::to_string(o.cost.too_tight) + " too tight";
      std::printf("%-6s %10s %10s %10s %10s  %-32s %6.2f %s %7.1f  %s\n", o.plan->name.c_str(),
                  cell(o.sweep.fixed).c_str(), cell(o.sweep.worst).c_str(), cell(o.sweep.rss).c_str(),
                  cell(o.sweep.monte_carlo).c_str(),
                  DescribeConfiguration(hf, domain, at.configuration).c_str(),
                  at.Range() / hf.units.length.millimetres, hf.units.length.name.c_str(), o.cost.total,
                  flags.c_str());
      nlohmann::json cost_lines = nlohmann::json::array();
      for (const FeatureCostLine& l : o.cost.lines)
        cost_lines.push_back({{"feature", FeatureLabel(*o.plan, l.part, l.parameter)},
                              {"length_mm", l.length_mm},
                              {"cost", l.total},
                              {"region", CostRegionName(l.cost.region)}});
      plans_json.push_back({{"name", o.plan->name},
                            {"description", o.plan->description},
                            {"max_relative_error_percent", 100 * h.max_rel},
                            {"max_abs_error_mm", h.max_abs},
                            {"max_error_in_metric", MetricMax(h, domain)},
                            {"worst_against_depth", DepthProfileJson(hf, DepthProfile(o.sweep, HeadlineValue(mode)))},
                            {"at_max", ConfigurationJson(hf, domain, at.configuration)},
                            {"range_at_max_mm", at.Range()},
                            {"relative_cost", o.cost.total},
                            {"cost_lines", cost_lines},
                            {"rough_features", o.cost.rough_features},
                            {"too_tight_features", o.cost.too_tight},
                            {"modes", {{"paper", SummaryJson(hf, domain, o.sweep, o.sweep.fixed)},
                                       {"worst", SummaryJson(hf, domain, o.sweep, o.sweep.worst)},
                                       {"rss", SummaryJson(hf, domain, o.sweep, o.sweep.rss)},
                                       {"monte_carlo", SummaryJson(hf, domain, o.sweep, o.sweep.monte_carlo)}}},
                            {"sensitivity", SensitivityJson(hf, domain, *o.plan, o.sensitivity)}});
    }
    out["plans"] = plans_json;
    std::cout << "\n  paper: every tolerance at + sign (Section 6); worst: the sign combination maximising |E| per "
                 "configuration ("
              << (model == ErrorModel::kFirstOrder ? "exact maximum of the linear model"
                                                   : "first-order worst signs evaluated with the " +
                                                         std::string(ErrorModelName(model)) + " model, not a bound")
              << (options.worst ? "" : "; not computed: give --mode worst or --worst_signs")
              << "); RSS: root-sum-square stack; MC: Monte Carlo percentile of |E|. Errors: "
              << MetricDescription(hf, domain) << ".\n";
    // The headline mode against depth (the maximum alone depends on the grid and the nearest point).
    for (const PlanOutcome& o : outcomes) {
      const std::vector<DepthBin> bins = DepthProfile(o.sweep, HeadlineValue(mode));
      std::cout << "\nplan " << o.plan->name << ", " << StudyModeName(mode) << " mode, worst case against depth |P^N| ("
                << hf.units.length.name << "):\n";
      std::printf("  %21s %8s %14s %12s\n", "depth", "points", "max |E|", "max |E|/|P|");
      const double lu = hf.units.length.millimetres;
      for (const DepthBin& b : bins) {
        if (b.count == 0) continue;
        char range[48], abs_e[32];
        std::snprintf(range, sizeof range, "%.4g - %.4g", b.min_range / lu, b.max_range / lu);
        std::snprintf(abs_e, sizeof abs_e, "%.4g %s", b.max_abs / lu, hf.units.length.name.c_str());
        std::printf("  %21s %8zu %14s %12s\n", range, b.count, abs_e, Percent(b.max_rel).c_str());
      }
      if (outcomes.size() > 3 && &o - &outcomes.front() == 0) {
        std::cout << "  (other plans: see worst_against_depth in the JSON)\n";
        break;
      }
    }

    // Sensitivity of one plan.
    const PlanOutcome* s = &outcomes.front();
    for (const PlanOutcome& o : outcomes)
      if (o.plan->name == FLAGS_sensitivity_plan) s = &o;
    if (!FLAGS_sensitivity_plan.empty() && s->plan->name != FLAGS_sensitivity_plan)
      throw std::runtime_error("--sensitivity_plan: no plan '" + FLAGS_sensitivity_plan + "' among those swept");
    std::cout << "\nsensitivity of plan " << s->plan->name << " (first order, + signs; peak "
              << Percent(s->sensitivity.max_relative) << " at "
              << DescribeConfiguration(hf, domain, s->sensitivity.argmax_configuration) << ")\n";
    std::printf("  %-22s %12s %10s %10s %12s\n", "feature", "tolerance", "share", "alone", "peak without");
    for (const FeatureSensitivity& f : s->sensitivity.ranking) {
      char tol[32];
      std::snprintf(tol, sizeof tol, "%.4g %s", ToFileUnits(hf.units, f.parameter, f.tolerance),
                    FileUnitName(hf.units, f.parameter).c_str());
      std::printf("  %-22s %12s %10s %10s %12s\n", FeatureLabel(*s->plan, f.part, f.parameter).c_str(), tol,
                  Percent(f.share, 3).c_str(), Percent(f.alone, 3).c_str(), Percent(f.without, 2).c_str());
    }
  }

  // Feedback from a built head (issue 4): uncompensated and compensated errors.
  std::optional<SweepResult> as_built_uncompensated, as_built_compensated;  // their rows go to --csv too
  if (hf.as_built) {
    const io::AsBuiltBlock& ab = *hf.as_built;
    const Head built = hf.ModelForUse();  // the one head-file rule (model/io/head_file.h)
    std::cerr << hf.ModelDescription() << "\n";
    ProgressBar bar("as built", FLAGS_progress);
    SweepOptions o = options;
    o.model = ErrorModel::kExact;
    o.worst = false;
    o.monte_carlo.samples = 0;
    o.progress = bar.Callback("uncompensated");
    SweepInput unc;
    unc.true_head = &built;
    const SweepResult& uncompensated = as_built_uncompensated.emplace(RunSweep(hf.head, domain, unc, o));
    const std::string w = EnforceCoverage(hf, domain, uncompensated.coverage, "avs design (as built)");
    if (!w.empty()) warnings.push_back(w);
    // Compensated: the identified model is used; what remains is its uncertainty (link errors and
    // mounts from the covariance). Undetermined parameters are directions the images cannot see:
    // the identification moved them into a mount or the target pose, so the compensated model
    // predicts the cameras exactly along them, up to a rigid motion of the base frame.
    Eigen::MatrixXd cov = ab.covariance;
    if (cov.size() == 0) {
      cov = Eigen::MatrixXd::Zero(hf.head.num_errors(), hf.head.num_errors());
      for (int k = 0; k < hf.head.num_errors(); ++k)
        if (ab.determined[k]) cov(k, k) = ab.link_error_sigma[k] * ab.link_error_sigma[k];
    }
    int undetermined = 0;
    // Those that trade with the target pose move the whole head against the base frame (the
    // first joint's zero, its offset along its axis): the compensated cameras are right relative
    // to one another and to the target, but points they triangulate may be turned or shifted in
    // the base frame by as much as those errors are. The covariance cannot show that.
    std::vector<std::string> base_frame_unmeasured;
    for (int k = 0; k < hf.head.num_errors(); ++k) {
      undetermined += ab.determined[k] ? 0 : 1;
      if (!ab.determined[k] && k < static_cast<int>(ab.weak.size()) && TradesWithTargetPose(ab.weak[k]))
        base_frame_unmeasured.push_back(hf.head.ErrorLabel(k));
    }
    const bool with_mounts = cov.rows() > hf.head.num_errors();
    SweepInput comp;
    comp.covariance = cov;
    o.progress = bar.Callback("compensated");
    const SweepResult& compensated = as_built_compensated.emplace(RunSweep(built, domain, comp, o));
    bar.Finish();
    std::cout << "\nas built (" << (ab.source.empty() ? FLAGS_as_built : ab.source) << "):\n"
              << "  uncompensated (built head, nominal model): max relative error "
              << Percent(uncompensated.fixed.max_rel) << " at "
              << DescribeConfiguration(hf, domain, uncompensated.records[uncompensated.fixed.argmax_rel].configuration)
              << "\n  compensated (identified model), rms from the covariance: max relative "
              << Percent(compensated.covariance.max_rel, 3) << ", max " << compensated.covariance.max_abs
              << " mm (uncertainty of the identified link errors" << (with_mounts ? " and mounts" : "")
              << "); " << undetermined
              << " undetermined parameter(s): absorbed by the mounts and the target pose, so they do not "
                 "change the cameras' relative poses";
    if (!base_frame_unmeasured.empty()) {
      std::cout << "; of them";
      for (const std::string& l : base_frame_unmeasured) std::cout << " " << l;
      std::cout << " trade with the target pose: points triangulated by the compensated model may be turned or "
                   "shifted in the base frame by as much as these errors are, which the figure above does not "
                   "include (another target placement or a measured target pose would measure them)";
    }
    std::cout << "\n";
    out["as_built"] = {{"source", ab.source},
                       {"uncompensated", SummaryJson(hf, domain, uncompensated, uncompensated.fixed)},
                       {"compensated_rms", SummaryJson(hf, domain, compensated, compensated.covariance)},
                       {"undetermined_parameters", undetermined},
                       {"base_frame_unmeasured", base_frame_unmeasured},
                       {"covariance_includes_mounts", with_mounts}};
  }

  out["warnings"] = warnings;
  if (!FLAGS_json.empty()) outputs.Stage(FLAGS_json, out.dump(2) + "\n");
  if (!FLAGS_csv.empty()) {
    // Streamed into its temporary file, one header: ~200 bytes a row would otherwise be held
    // (12 GB for 6 plans at 10^7 configurations). The as-built rows: the uncompensated error in
    // fixed_rel / fixed_abs_mm, the compensated 1-sigma rms in covariance_rms_mm.
    outputs.StageStreamed(FLAGS_csv, [&](const io::TextSink& append) {
      bool header = true;
      for (const PlanOutcome& o : outcomes) {
        WriteSweepCsv(hf, domain, o.sweep, o.plan->name, header, append);
        header = false;
      }
      if (as_built_uncompensated) {
        WriteSweepCsv(hf, domain, *as_built_uncompensated, "as-built (uncompensated)", header, append);
        WriteSweepCsv(hf, domain, *as_built_compensated, "compensated (1 sigma)", false, append);
      }
    });
  }
  outputs.Commit();
  std::cout << "\navs design: " << outcomes.size() << " plan(s) over " << n_eval << " evaluations";
  if (!outcomes.empty()) {
    const PlanOutcome* best = &outcomes.front();
    for (const PlanOutcome& o : outcomes)
      if (MetricMax(Headline(o.sweep, mode), domain) < MetricMax(Headline(best->sweep, mode), domain)) best = &o;
    std::cout << "; lowest " << StudyModeName(mode) << " max error: plan " << best->plan->name << " "
              << FormatMetric(hf, domain, MetricMax(Headline(best->sweep, mode), domain));
  }
  if (!FLAGS_json.empty()) std::cout << "; JSON " << FLAGS_json;
  if (!FLAGS_csv.empty()) std::cout << "; CSV " << FLAGS_csv;
  std::cout << "\n";
  return kExitOk;
}

}  // namespace

AVS_COMMAND("design", "depth-error study of tolerance plans: max errors, where, cost, sensitivity",
            "avs design --head datasets/heads/triclops.yaml --plans datasets/plans/triclops-table1.yaml "
            "--mode paper --model first-order --json design.json",
            {"head", "plans", "plan", "mode", "model", "json", "csv", "threads", "seed", "progress", "steps",
             "path_steps", "image_point", "gaze_distances", "workspace_points", "field_of_view", "depth_range",
             "metric", "working_distance", "mc_samples", "mc_distribution", "mc_percentile", "sensitivity_plan", "worst_signs",
             "as_built", "allow_large"},
            Run);

}  // namespace avs::app
