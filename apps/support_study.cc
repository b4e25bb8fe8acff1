#include "apps/study_json.h"
#include "apps/support_study.h"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <gflags/gflags.h>
#include <sstream>
#include <stdexcept>

#include "apps/flags.h"
#include "model/io/parse_number.h"
#include "model/units.h"

DEFINE_string(gaze_distances, "",
              "study points at these distances along the cyclopean ray (from the mean camera centre along the "
              "mean optical axis), in the head file's length unit, e.g. 300,600,1200 (replaces the study's points)");
DEFINE_string(workspace_points, "",
              "study points fixed in the base frame, x,y,z in the head file's length unit, ';' between points, "
              "e.g. '0,0,600;100,0,600' (replaces the study's points)");
DEFINE_string(field_of_view, "",
              "half-angles hx,hy of every camera's field of view, in the head file's angle unit (task-space points "
              "outside it are left out as not visible); 'none': no check");
DEFINE_string(depth_range, "",
              "evaluate only points with min <= |P^N| <= max (head file's length unit; max 0: no upper limit), "
              "e.g. 100,2000");
DEFINE_string(metric, "",
              "how errors are stated: relative (|E|/|P^N|, the paper's), absolute (length), or working-distance "
              "(|E|/D with --working_distance); default: the study's, else relative");
DEFINE_double(working_distance, 0, "the working distance D of --metric working-distance, head file's length unit");

namespace avs::app {

namespace {
std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, sep);)
    if (!item.empty()) out.push_back(item);
  return out;
}
double ParseNumber(const std::string& s, const std::string& flag) {
  const auto v = io::ParseDouble(s);
  if (!v) throw std::runtime_error("--" + flag + ": expected a number, got '" + s + "'");
  return *v;
}
}  // namespace

SweepDomain StudyFromFlags(const io::HeadFile& hf) {
  if (!hf.study) throw std::runtime_error(hf.path + ": the head file has no study block (the domain to sweep)");
  SweepDomain d = *hf.study;
  const double lu = hf.units.length.millimetres, au = hf.units.angle.radians;
  for (const FlagItem& kv : ParseKeyValueFlag("steps", FLAGS_steps, "axis=step")) {
    bool found = false;
    for (SweepAxis& a : d.axes) {
      if (a.name != kv.key) continue;
      found = true;
      const double step = ParseNumber(kv.value, "steps");
      if (!(step > 0)) throw std::runtime_error("--steps: the step of '" + kv.key + "' must be > 0");
      a.step = step * (a.angular ? au : lu);
    }
    if (!found) throw std::runtime_error("--steps: the study has no axis '" + kv.key + "'");
  }
  if (FLAGS_path_steps < 0) throw std::runtime_error("--path_steps: must not be negative");
  if (FLAGS_path_steps == 1) throw std::runtime_error("--path_steps: a path needs at least 2 steps");
  if (FLAGS_path_steps > 0) {
    d.kind = SweepDomain::Kind::kPath;
    d.path_steps = FLAGS_path_steps;
  }
  const int point_flags = !FLAGS_image_point.empty() + !FLAGS_gaze_distances.empty() + !FLAGS_workspace_points.empty();
  if (point_flags > 1) throw std::runtime_error("give one of --image_point, --gaze_distances, --workspace_points");
  if (!FLAGS_image_point.empty()) {
    const auto uv = Split(FLAGS_image_point, ',');
    if (uv.size() != 2) throw std::runtime_error("--image_point: expected u,v, got '" + FLAGS_image_point + "'");
    d.point_kind = StudyPointKind::kImage;
    d.image_points = {Eigen::Vector2d(ParseNumber(uv[0], "image_point"), ParseNumber(uv[1], "image_point")) * lu};
    d.half_angle_x = d.half_angle_y = 0;  // image points are on the image plane already
  }
  if (!FLAGS_gaze_distances.empty()) {
    d.point_kind = StudyPointKind::kGaze;
    d.gaze_distances.clear();
    for (const std::string& v : Split(FLAGS_gaze_distances, ',')) {
      const double x = ParseNumber(v, "gaze_distances");
      if (!(x > 0)) throw std::runtime_error("--gaze_distances: distances must be > 0, got '" + v + "'");
      d.gaze_distances.push_back(x * lu);
    }
    if (d.gaze_distances.empty()) throw std::runtime_error("--gaze_distances: no distance given");
  }
  if (!FLAGS_workspace_points.empty()) {
    d.point_kind = StudyPointKind::kWorkspace;
    d.workspace_points.clear();
    for (const std::string& p : Split(FLAGS_workspace_points, ';')) {
      const auto xyz = Split(p, ',');
      if (xyz.size() != 3) throw std::runtime_error("--workspace_points: expected x,y,z, got '" + p + "'");
      d.workspace_points.emplace_back(ParseNumber(xyz[0], "workspace_points") * lu,
                                      ParseNumber(xyz[1], "workspace_points") * lu,
                                      ParseNumber(xyz[2], "workspace_points") * lu);
    }
    if (d.workspace_points.empty()) throw std::runtime_error("--workspace_points: no point given");
  }
  if (FLAGS_field_of_view == "none") {
    d.half_angle_x = d.half_angle_y = 0;
  } else if (!FLAGS_field_of_view.empty()) {
    if (d.point_kind == StudyPointKind::kImage)
      throw std::runtime_error("--field_of_view: applies to task-space points (--gaze_distances, --workspace_points)");
    const auto h = Split(FLAGS_field_of_view, ',');
    if (h.size() != 2) throw std::runtime_error("--field_of_view: expected hx,hy, got '" + FLAGS_field_of_view + "'");
    d.half_angle_x = ParseNumber(h[0], "field_of_view") * au;
    d.half_angle_y = ParseNumber(h[1], "field_of_view") * au;
    if (!(d.half_angle_x > 0 && d.half_angle_x < M_PI / 2 && d.half_angle_y > 0 && d.half_angle_y < M_PI / 2))
      throw std::runtime_error("--field_of_view: half-angles must be above 0 and below 90 degrees");
  }
  if (!FLAGS_depth_range.empty()) {
    const auto r = Split(FLAGS_depth_range, ',');
    if (r.size() != 2) throw std::runtime_error("--depth_range: expected min,max, got '" + FLAGS_depth_range + "'");
    d.min_range = ParseNumber(r[0], "depth_range") * lu;
    d.max_range = ParseNumber(r[1], "depth_range") * lu;
    if (d.min_range < 0 || d.max_range < 0 || (d.max_range > 0 && d.max_range <= d.min_range))
      throw std::runtime_error("--depth_range: expected 0 <= min < max (max 0: no upper limit)");
  }
  if (FLAGS_working_distance < 0) throw std::runtime_error("--working_distance: must be > 0");
  if (!FLAGS_metric.empty()) {
    if (FLAGS_metric == "relative")
      d.metric = ErrorMetric::kRelative;
    else if (FLAGS_metric == "absolute")
      d.metric = ErrorMetric::kAbsolute;
    else if (FLAGS_metric == "working-distance" || FLAGS_metric == "working_distance")
      d.metric = ErrorMetric::kWorkingDistance;
    else
      throw std::runtime_error("--metric: expected relative, absolute or working-distance, got '" + FLAGS_metric + "'");
  }
  if (FLAGS_working_distance > 0) d.working_distance = FLAGS_working_distance * lu;
  if (d.metric == ErrorMetric::kWorkingDistance && !(d.working_distance > 0))
    throw std::runtime_error("--metric working-distance needs --working_distance (or the study's metric: {working_distance: D})");
  return d;
}

ErrorModel ParseErrorModel(const std::string& s) {
  if (s == "first-order") return ErrorModel::kFirstOrder;
  if (s == "eq20") return ErrorModel::kEq20;
  if (s == "exact") return ErrorModel::kExact;
  throw std::runtime_error("--model: expected first-order, eq20 or exact, got '" + s + "'");
}

StudyMode ParseStudyMode(const std::string& s) {
  if (s == "paper") return StudyMode::kPaper;
  if (s == "worst") return StudyMode::kWorst;
  if (s == "statistical") return StudyMode::kStatistical;
  throw std::runtime_error("--mode: expected paper, worst or statistical, got '" + s + "'");
}


MonteCarloOptions MonteCarloFromFlags() {
  MonteCarloOptions mc;
  if (FLAGS_mc_samples < 0) throw std::runtime_error("--mc_samples: must not be negative");
  mc.samples = FLAGS_mc_samples;
  mc.seed = FLAGS_seed;
  if (FLAGS_mc_distribution == "uniform")
    mc.distribution = MonteCarloOptions::Distribution::kUniform;
  else if (FLAGS_mc_distribution == "normal")
    mc.distribution = MonteCarloOptions::Distribution::kNormal;
  else
    throw std::runtime_error("--mc_distribution: expected uniform or normal, got '" + FLAGS_mc_distribution + "'");
  if (!(FLAGS_mc_percentile > 0 && FLAGS_mc_percentile <= 100))
    throw std::runtime_error("--mc_percentile: expected a percentage in (0, 100]");
  mc.percentile = FLAGS_mc_percentile;
  return mc;
}

const ModeSummary& Headline(const SweepResult& r, StudyMode m) {
  switch (m) {
    case StudyMode::kPaper: return r.fixed;
    case StudyMode::kWorst: return r.worst;
    case StudyMode::kStatistical: return r.monte_carlo.present ? r.monte_carlo : r.rss;
  }
  return r.fixed;
}

double (*HeadlineValue(StudyMode m))(const ConfigurationRecord&) {
  switch (m) {
    case StudyMode::kPaper: return [](const ConfigurationRecord& r) { return r.fixed_error.norm(); };
    case StudyMode::kWorst: return [](const ConfigurationRecord& r) { return r.worst; };
    case StudyMode::kStatistical: break;
  }
  return [](const ConfigurationRecord& r) { return r.mc_percentile > 0 ? r.mc_percentile : r.rss; };
}

std::string DescribeConfiguration(const io::HeadFile& hf, const SweepDomain& d, size_t configuration) {
  Eigen::VectorXd axis, q;
  d.Configuration(configuration, &axis, &q);
  std::ostringstream os;
  os.precision(4);
  for (size_t a = 0; a < d.axes.size(); ++a) {
    const bool ang = d.axes[a].angular;
    os << (a ? ", " : "") << d.axes[a].name << " "
       << axis[a] / (ang ? hf.units.angle.radians : hf.units.length.millimetres) << " "
       << (ang ? hf.units.angle.name : hf.units.length.name);
  }
  return os.str();
}

nlohmann::json ConfigurationJson(const io::HeadFile& hf, const SweepDomain& d, size_t configuration) {
  Eigen::VectorXd axis, q;
  d.Configuration(configuration, &axis, &q);
  nlohmann::json j = nlohmann::json::object();
  for (size_t a = 0; a < d.axes.size(); ++a) {
    const bool ang = d.axes[a].angular;
    j[d.axes[a].name + (ang ? "_" + hf.units.angle.name : "_" + hf.units.length.name)] =
        axis[a] / (ang ? hf.units.angle.radians : hf.units.length.millimetres);
  }
  nlohmann::json joints = nlohmann::json::object();
  for (int i = 0; i < hf.head.num_joints(); ++i) {
    const Joint& jt = hf.head.joints()[i];
    const bool ang = jt.type == JointType::kRevolute;
    joints[jt.name + (ang ? "_deg" : "_mm")] = ang ? RadToDeg(q[i]) : q[i];
  }
  j["joints"] = joints;
  return j;
}

nlohmann::json SummaryJson(const io::HeadFile& hf, const SweepDomain& d, const SweepResult& r,
                           const ModeSummary& s) {
  if (!s.present) return nullptr;
  const ConfigurationRecord& at = r.records[s.argmax_rel];
  nlohmann::json j = {
      {"max_relative_error_percent", 100 * s.max_rel},
      {"max_abs_error_mm", s.max_abs},
      {"mean_relative_error_percent", 100 * s.mean_rel},
      {"mean_abs_error_mm", s.mean_abs},
      {"range_at_max_relative_mm", at.Range()},
      {"at_max_relative", ConfigurationJson(hf, d, at.configuration)},
      {"point_at_max_relative", at.point},
      {"at_max_abs", ConfigurationJson(hf, d, r.records[s.argmax_abs].configuration)},
  };
  nlohmann::json pa = nlohmann::json::object(), pr = nlohmann::json::object();
  for (int p = 0; p < 4; ++p) {
    const std::string key = "p" + std::to_string(static_cast<int>(kSummaryPercentiles[p]));
    pa[key] = s.p_abs[p];
    pr[key] = 100 * s.p_rel[p];
  }
  j["percentiles_abs_mm"] = pa;
  j["percentiles_relative_percent"] = pr;
  return j;
}

nlohmann::json StudyJson(const io::HeadFile& hf, const SweepDomain& d) {
  nlohmann::json axes = nlohmann::json::array();
  for (const SweepAxis& a : d.axes) {
    const double s = a.angular ? hf.units.angle.radians : hf.units.length.millimetres;
    nlohmann::json joints = nlohmann::json::object();
    for (const auto& [j, c] : a.joints) joints[hf.head.joints()[j].name] = c;
    axes.push_back({{"name", a.name}, {"unit", a.angular ? hf.units.angle.name : hf.units.length.name},
                    {"min", a.lower / s}, {"max", a.upper / s}, {"step", a.step / s},
                    {"joints", joints}});
  }
  const double lu = hf.units.length.millimetres;
  nlohmann::json pts = nlohmann::json::array();
  for (const auto& p : d.image_points) pts.push_back({p.x() / lu, p.y() / lu});
  nlohmann::json wps = nlohmann::json::array();
  for (const auto& p : d.workspace_points) wps.push_back({p.x() / lu, p.y() / lu, p.z() / lu});
  nlohmann::json gaze = nlohmann::json::array();
  for (double g : d.gaze_distances) gaze.push_back(g / lu);
  nlohmann::json j = {{"kind", d.kind == SweepDomain::Kind::kGrid ? "grid" : "path"},
                      {"axes", axes},
                      {"configurations", d.NumConfigurations()},
                      {"points", StudyPointKindName(d.point_kind)},
                      {"points_per_configuration", d.NumPoints()},
                      {"length_unit", hf.units.length.name},
                      {"metric", ErrorMetricName(d.metric)}};
  if (d.point_kind == StudyPointKind::kImage) j["image_points"] = pts;
  if (d.point_kind == StudyPointKind::kWorkspace) j["workspace_points"] = wps;
  if (d.point_kind == StudyPointKind::kGaze) j["gaze_distances"] = gaze;
  if (d.metric == ErrorMetric::kWorkingDistance) j["working_distance"] = d.working_distance / lu;
  if (d.half_angle_x > 0)
    j["field_of_view_half_angles"] = {d.half_angle_x / hf.units.angle.radians, d.half_angle_y / hf.units.angle.radians};
  if (d.min_range > 0 || d.max_range > 0) j["depth_range"] = {d.min_range / lu, d.max_range / lu};
  return j;
}

std::string FormatMetric(const io::HeadFile& hf, const SweepDomain& d, double value) {
  char buf[96];
  const double lu = hf.units.length.millimetres;
  switch (d.metric) {
    case ErrorMetric::kAbsolute:
      std::snprintf(buf, sizeof buf, "%.4g %s", value / lu, hf.units.length.name.c_str());
      break;
    case ErrorMetric::kWorkingDistance:
      std::snprintf(buf, sizeof buf, "%.3f %% of D", 100 * value);
      break;
    default:
      std::snprintf(buf, sizeof buf, "%.2f %%", 100 * value);
  }
  return buf;
}

std::string MetricDescription(const io::HeadFile& hf, const SweepDomain& d) {
  std::ostringstream os;
  switch (d.metric) {
    case ErrorMetric::kAbsolute: os << "absolute error |E| in " << hf.units.length.name; break;
    case ErrorMetric::kWorkingDistance:
      os << "error relative to the working distance, |E|/D with D = " << d.working_distance / hf.units.length.millimetres
         << " " << hf.units.length.name;
      break;
    default: os << "relative error |E|/|P^N| (P^N from the base-frame origin)";
  }
  return os.str();
}

std::string EnforceCoverage(const io::HeadFile& hf, const SweepDomain& d, const Coverage& coverage,
                            const std::string& what) {
  const CoverageVerdict v = CheckCoverage(coverage, d, hf.head);
  if (v.error) throw std::runtime_error(what + ": " + v.message);
  if (v.warning) std::cerr << "\nWARNING (" << what << "): " << v.message << "\n\n";
  return v.message;
}

nlohmann::json DepthProfileJson(const io::HeadFile& hf, const std::vector<DepthBin>& bins) {
  const double lu = hf.units.length.millimetres;
  nlohmann::json j = nlohmann::json::array();
  for (const DepthBin& b : bins)
    j.push_back({{"min_range", b.min_range / lu}, {"max_range", b.max_range / lu}, {"unit", hf.units.length.name},
                 {"count", b.count}, {"max_abs_error", b.max_abs / lu}, {"max_abs_error_mm", b.max_abs},
                 {"max_relative_error_percent", 100 * b.max_rel}});
  return j;
}

std::string FeatureLabel(const TolerancePlan& plan, int part, int parameter) {
  return std::string(DhErrorName(parameter)) + "[" + plan.parts[part].name + "]";
}

double ToFileUnits(const io::FileUnits& u, int parameter, double value) {
  return value / (DhIsAngular(parameter) ? u.angle.radians : u.length.millimetres);
}

const std::string& FileUnitName(const io::FileUnits& u, int parameter) {
  return DhIsAngular(parameter) ? u.angle.name : u.length.name;
}

void WriteSweepCsv(const io::HeadFile& hf, const SweepDomain& d, const SweepResult& r, const std::string& plan_name,
                   bool header, const io::TextSink& append) {
  std::ostringstream os;
  os.precision(9);
  if (header) {
    os << "plan,configuration,image_point";  // the study point index (any kind); the report reads this name
    for (const SweepAxis& a : d.axes) os << "," << a.name << "_" << (a.angular ? hf.units.angle.name : hf.units.length.name);
    os << ",status,px_mm,py_mm,pz_mm,range_mm,fixed_ex_mm,fixed_ey_mm,fixed_ez_mm,fixed_abs_mm,fixed_rel,"
          "worst_abs_mm,rss_abs_mm,mc_mean_mm,mc_percentile_mm,mc_max_mm,covariance_rms_mm\n";
  }
  const auto flush_if_full = [&](bool force) {
    if (!force && os.tellp() < (std::streamoff{1} << 16)) return;
    append(os.str());
    os.str("");
  };
  Eigen::VectorXd axis, q;
  const auto grid = d.Grid();
  for (const ConfigurationRecord& rec : r.records) {
    flush_if_full(false);
    d.Configuration(rec.configuration, grid, &axis, &q);
    os << '"' << plan_name << "\"," << rec.configuration << "," << rec.point;
    for (size_t a = 0; a < d.axes.size(); ++a)
      os << "," << axis[a] / (d.axes[a].angular ? hf.units.angle.radians : hf.units.length.millimetres);
    os << "," << PointStatusName(rec.status);
    if (rec.status != PointStatus::kOk) {
      os << ",,,,,,,,,,,,,,,\n";
      continue;
    }
    const double range = rec.Range();
    os << "," << rec.nominal_point.x() << "," << rec.nominal_point.y() << "," << rec.nominal_point.z() << "," << range
       << "," << rec.fixed_error.x() << "," << rec.fixed_error.y() << "," << rec.fixed_error.z() << ","
       << rec.fixed_error.norm() << "," << rec.fixed_error.norm() / range << "," << rec.worst << "," << rec.rss << ","
       << rec.mc_mean << "," << rec.mc_percentile << "," << rec.mc_max << "," << rec.covariance_rms << "\n";
  }
  flush_if_full(true);
}

}  // namespace avs::app
