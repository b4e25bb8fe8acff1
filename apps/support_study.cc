#include "apps/support_study.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "apps/flags.h"
#include "model/io/parse_number.h"
#include "model/units.h"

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
  for (const std::string& item : Split(FLAGS_steps, ',')) {
    const auto kv = Split(item, '=');
    if (kv.size() != 2) throw std::runtime_error("--steps: expected axis=step, got '" + item + "'");
    bool found = false;
    for (SweepAxis& a : d.axes) {
      if (a.name != kv[0]) continue;
      found = true;
      const double step = ParseNumber(kv[1], "steps");
      if (!(step > 0)) throw std::runtime_error("--steps: the step of '" + kv[0] + "' must be > 0");
      a.step = step * (a.angular ? au : lu);
    }
    if (!found) throw std::runtime_error("--steps: the study has no axis '" + kv[0] + "'");
  }
  if (FLAGS_path_steps < 0) throw std::runtime_error("--path_steps: must not be negative");
  if (FLAGS_path_steps == 1) throw std::runtime_error("--path_steps: a path needs at least 2 steps");
  if (FLAGS_path_steps > 0) {
    d.kind = SweepDomain::Kind::kPath;
    d.path_steps = FLAGS_path_steps;
  }
  if (!FLAGS_image_point.empty()) {
    const auto uv = Split(FLAGS_image_point, ',');
    if (uv.size() != 2) throw std::runtime_error("--image_point: expected u,v, got '" + FLAGS_image_point + "'");
    d.image_points = {Eigen::Vector2d(ParseNumber(uv[0], "image_point"), ParseNumber(uv[1], "image_point")) * lu};
  }
  return d;
}

ErrorModel ParseErrorModel(const std::string& s) {
  if (s == "first-order") return ErrorModel::kFirstOrder;
  if (s == "eq20") return ErrorModel::kEq20;
  if (s == "exact") return ErrorModel::kExact;
  throw std::runtime_error("--model: expected first-order, eq20 or exact, got '" + s + "'");
}

HeadlineMode ParseHeadlineMode(const std::string& s) {
  if (s == "paper") return HeadlineMode::kPaper;
  if (s == "worst") return HeadlineMode::kWorst;
  if (s == "statistical") return HeadlineMode::kStatistical;
  throw std::runtime_error("--mode: expected paper, worst or statistical, got '" + s + "'");
}

const char* HeadlineModeName(HeadlineMode m) {
  switch (m) {
    case HeadlineMode::kPaper: return "paper";
    case HeadlineMode::kWorst: return "worst";
    case HeadlineMode::kStatistical: return "statistical";
  }
  return "?";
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

const ModeSummary& Headline(const SweepResult& r, HeadlineMode m) {
  switch (m) {
    case HeadlineMode::kPaper: return r.fixed;
    case HeadlineMode::kWorst: return r.worst;
    case HeadlineMode::kStatistical: return r.monte_carlo.present ? r.monte_carlo : r.rss;
  }
  return r.fixed;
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
      {"image_point_at_max_relative", at.image_point},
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
  nlohmann::json pts = nlohmann::json::array();
  for (const auto& p : d.image_points)
    pts.push_back({p.x() / hf.units.length.millimetres, p.y() / hf.units.length.millimetres});
  return {{"kind", d.kind == SweepDomain::Kind::kGrid ? "grid" : "path"},
          {"axes", axes},
          {"configurations", d.NumConfigurations()},
          {"image_points", pts},
          {"image_point_unit", hf.units.length.name}};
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

std::string SweepCsv(const io::HeadFile& hf, const SweepDomain& d, const SweepResult& r,
                     const std::string& plan_name) {
  std::ostringstream os;
  os.precision(9);
  os << "plan,configuration,image_point";
  for (const SweepAxis& a : d.axes) os << "," << a.name << "_" << (a.angular ? hf.units.angle.name : hf.units.length.name);
  os << ",status,px_mm,py_mm,pz_mm,range_mm,fixed_ex_mm,fixed_ey_mm,fixed_ez_mm,fixed_abs_mm,fixed_rel,"
        "worst_abs_mm,rss_abs_mm,mc_mean_mm,mc_percentile_mm,mc_max_mm,covariance_rms_mm\n";
  Eigen::VectorXd axis, q;
  const auto grid = d.Grid();
  for (const ConfigurationRecord& rec : r.records) {
    d.Configuration(rec.configuration, grid, &axis, &q);
    os << '"' << plan_name << "\"," << rec.configuration << "," << rec.image_point;
    for (size_t a = 0; a < d.axes.size(); ++a)
      os << "," << axis[a] / (d.axes[a].angular ? hf.units.angle.radians : hf.units.length.millimetres);
    os << "," << (rec.status == TriangulationStatus::kOk ? "ok" : rec.status == TriangulationStatus::kBehindCamera ? "behind" : "degenerate");
    if (rec.status != TriangulationStatus::kOk) {
      os << ",,,,,,,,,,,,,,,\n";
      continue;
    }
    const double range = rec.Range();
    os << "," << rec.nominal_point.x() << "," << rec.nominal_point.y() << "," << rec.nominal_point.z() << "," << range
       << "," << rec.fixed_error.x() << "," << rec.fixed_error.y() << "," << rec.fixed_error.z() << ","
       << rec.fixed_error.norm() << "," << rec.fixed_error.norm() / range << "," << rec.worst << "," << rec.rss << ","
       << rec.mc_mean << "," << rec.mc_percentile << "," << rec.mc_max << "," << rec.covariance_rms << "\n";
  }
  return os.str();
}

}  // namespace avs::app
