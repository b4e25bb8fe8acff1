// `avs design` on heads unlike TRICLOPS, written to head files in inches: a prismatic slide (its
// joint limits, study range and step in inches) with one camera on the tilt link and one on the
// vergence link, and skewed axes with a fixed offset link (tests/model/random_head.h); gaze
// points in inches, a plan in inches and degrees. The command's maxima (first-order and exact,
// paper signs) must equal a direct computation here, in mm and rad, over a grid enumerated here:
// the library's per-point primitives (NominalStudyPoint, PointWithErrors) and nothing of the
// sweep, the head-file or study loaders, the unit conversions or the report.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "model/depth_error.h"
#include "model/io/head_writer.h"
#include "model/io/plan_file.h"
#include "model/units.h"
#include "random_head.h"

namespace avs::testing {
namespace {

constexpr double kTolDeg = 0.05, kTolIn = 0.002;

struct Axis {
  std::string joint;
  double min, max, step;  // file units (deg or in)
};

// min, min + step, ..., and max itself (docs/head-files.md).
std::vector<double> Values(const Axis& a) {
  std::vector<double> v;
  for (int k = 0; a.min + k * a.step < a.max - 1e-9 * a.step; ++k) v.push_back(a.min + k * a.step);
  v.push_back(a.max);
  return v;
}

struct RandomStudy {
  Head head;
  std::vector<Axis> axes;
  std::string dir;  // head.yaml (with its study) written there
};

RandomStudy WriteRandomStudy(HeadFamily family, uint64_t seed) {
  std::mt19937_64 rng(seed);
  RandomStudy s{RandomCameraHead(family, &rng, 1000), {}, TempDir("random-design")};
  const double mm_per_in = kMillimetresPerInch;
  for (const Joint& j : s.head.joints()) {
    const bool prismatic = j.type == JointType::kPrismatic;
    const double to_file = prismatic ? 1 / mm_per_in : 180 / kPi;
    // The slide's range a little inside its limits and a step that does not divide it.
    const double lo = j.lower * to_file * (prismatic ? 0.9 : 1), hi = j.upper * to_file * (prismatic ? 0.9 : 1);
    s.axes.push_back({j.name, lo, hi, (hi - lo) / (prismatic ? 4.3 : 4)});
  }
  const io::FileUnits inches{*ParseLengthUnit("in"), *ParseAngleUnit("deg")};
  std::ofstream h(s.dir + "/head.yaml");
  h.precision(17);
  h << io::FormatHeadFile(s.head, inches, "random head", "random_head_design_test");
  h << "study:\n  gaze_distances: [" << 700 / mm_per_in << ", " << 1300 / mm_per_in << "]\n  metric: absolute\n  axes:\n";
  for (const Axis& a : s.axes)
    h << "    - {name: " << a.joint << ", joints: {" << a.joint << ": 1}, min: " << a.min << ", max: " << a.max
      << ", step: " << a.step << "}\n";
  return s;
}

struct DirectMaxima {
  double first_order = 0, exact = 0;  // mm, paper signs (every error at +t)
  size_t evaluated = 0;
};

// Every configuration of the grid, both gaze points (700 and 1300 mm), in mm and rad.
DirectMaxima Direct(const RandomStudy& s, const Eigen::VectorXd& t) {
  SweepDomain points;  // only its study points are used (NominalStudyPoint)
  points.point_kind = StudyPointKind::kGaze;
  points.gaze_distances = {700, 1300};
  DepthErrorWorkspace ws(s.head);
  DirectMaxima m;
  Eigen::VectorXd q(s.head.num_joints());
  std::function<void(size_t)> visit = [&](size_t a) {
    if (a == s.axes.size()) {
      for (size_t i = 0; i < points.gaze_distances.size(); ++i) {
        Triangulation nominal;
        if (NominalStudyPoint(s.head, points, i, q, &ws, true, &nominal) != PointStatus::kOk) continue;
        ++m.evaluated;
        m.first_order = std::max(m.first_order, (ws.gradient * t).norm());
        const Triangulation perturbed = PointWithErrors(s.head, q, t, ErrorModel::kExact, &ws);
        m.exact = std::max(m.exact, (perturbed.point - nominal.point).norm());
      }
      return;
    }
    const bool prismatic = s.head.joints()[a].type == JointType::kPrismatic;
    for (double v : Values(s.axes[a])) {
      q[a] = prismatic ? v * kMillimetresPerInch : v * kPi / 180;
      visit(a + 1);
    }
  };
  visit(0);
  return m;
}

std::string PlanHeader() {
  return "units: {length: in, angle: deg}\n"
         "cost: {angle_reference_length_mm: 50, angular_cost_factor: 1.5}\n"
         "features:\n"
         "  dtheta: {cost_model: average, manufacturing: false}\n"
         "  dd:     {cost_model: average, manufacturing: false}\n"
         "  dr:     {cost_model: average, manufacturing: true}\n"
         "  dalpha: {cost_model: average, manufacturing: true}\n";
}

void CompareWithDirectComputation(HeadFamily family, uint64_t seed) {
  const RandomStudy s = WriteRandomStudy(family, seed);
  SCOPED_TRACE(std::string(HeadFamilyName(family)) + " seed " + std::to_string(seed));
  {
    std::ofstream p(s.dir + "/plans.yaml");
    p << PlanHeader() << "parts:\n  - {name: all, links: [";
    for (int l = 0; l < s.head.num_links(); ++l) p << (l ? ", " : "") << "\"" << s.head.links()[l].name << "\"";
    p << "]}\nplans:\n  - name: p\n    tolerances:\n      all: {dtheta: " << kTolDeg << ", dalpha: " << kTolDeg
      << ", dd: " << kTolIn << ", dr: " << kTolIn << "}\n";
  }
  Eigen::VectorXd t(s.head.num_errors());
  for (int e = 0; e < t.size(); ++e) t[e] = DhIsAngular(e % 4) ? kTolDeg * kPi / 180 : kTolIn * kMillimetresPerInch;
  const DirectMaxima direct = Direct(s, t);
  ASSERT_GT(direct.evaluated, 100u);

  for (const char* model : {"first-order", "exact"}) {
    const CliResult r = RunAvs("design --head " + s.dir + "/head.yaml --plans " + s.dir + "/plans.yaml --mode paper --model " +
                               model + " --mc_samples 0 --progress never --json " + s.dir + "/d.json");
    ASSERT_EQ(r.status, 0) << r.output;
    const nlohmann::json j = nlohmann::json::parse(ReadFile(s.dir + "/d.json"));
    EXPECT_EQ(j["left_out"]["total"].get<size_t>(), j["study"]["configurations"].get<size_t>() * 2);
    EXPECT_EQ(j["left_out"]["evaluated"].get<size_t>(), direct.evaluated) << j["left_out"];
    const double want = std::string(model) == "exact" ? direct.exact : direct.first_order;
    EXPECT_NEAR(j["plans"][0]["max_abs_error_mm"].get<double>(), want, 1e-9 * want) << model;
    // The terminal shows it in the head file's unit.
    std::ostringstream in_inches;
    in_inches.precision(4);
    in_inches << want / kMillimetresPerInch << " in";
    EXPECT_NE(r.output.find(in_inches.str()), std::string::npos) << in_inches.str() << "\n" << r.output;
  }
}

TEST(RandomHeadDesign, MaximaInInchesEqualADirectComputation) {
  for (HeadFamily family : {HeadFamily::kSlide, HeadFamily::kSkewVergence}) CompareWithDirectComputation(family, 21);
}

// avs optimize on the same heads: every feature of every link free (dtheta tied to dalpha, dd to
// dr, lengths may go rough), the requirement "no worse than the starting plan" in the exact model.
// The plan file it writes (inches, degrees) is read back and swept here directly: it meets the
// requirement in the exact kinematics on the study grid, and costs no more than the start.
TEST(RandomHeadDesign, OptimizedPlanMeetsTheRequirementInADirectComputation) {
  for (HeadFamily family : {HeadFamily::kSlide, HeadFamily::kSkewVergence}) {
    const RandomStudy s = WriteRandomStudy(family, 22);
    SCOPED_TRACE(HeadFamilyName(family));
    {
      std::ofstream p(s.dir + "/plans.yaml");
      p << PlanHeader() << "parts:\n";
      for (const Link& l : s.head.links()) p << "  - {name: \"" << l.name << "\", links: [\"" << l.name << "\"]}\n";
      p << "plans:\n  - name: start\n    tolerances:\n";
      for (const Link& l : s.head.links())
        p << "      \"" << l.name << "\": {dtheta: " << kTolDeg << ", dalpha: " << kTolDeg << ", dd: " << kTolIn
          << ", dr: " << kTolIn << "}\n";
      p << "  - name: free\n    tolerances:\n";
      for (const Link& l : s.head.links())
        p << "      \"" << l.name << "\": {dtheta: " << kTolDeg << ", dalpha: " << kTolDeg << ", dd: " << kTolIn
          << ", dr: " << kTolIn << "}\n";
      p << "    features:\n";
      for (const Link& l : s.head.links())
        p << "      \"" << l.name << "\":\n"
          << "        dtheta: {free: true, tie: " << l.name << "-angle}\n"
          << "        dalpha: {free: true, tie: " << l.name << "-angle}\n"
          << "        dd: {free: true, tie: " << l.name << "-length, rough: 0.05}\n"
          << "        dr: {free: true, tie: " << l.name << "-length, rough: 0.05}\n";
    }
    const CliResult r = RunAvs("optimize --head " + s.dir + "/head.yaml --plans " + s.dir + "/plans.yaml --plan free "
                               "--requirement plan:start --model exact --mode paper --curve_points 0 --progress never --out " +
                               s.dir + "/optimal.yaml --json " + s.dir + "/o.json");
    ASSERT_EQ(r.status, 0) << r.output;
    const io::PlanFile start = io::LoadPlanFile(s.dir + "/plans.yaml", s.head);
    const io::PlanFile optimal = io::LoadPlanFile(s.dir + "/optimal.yaml", s.head);
    ASSERT_EQ(optimal.plans.size(), 1u);
    const DirectMaxima before = Direct(s, start.Find("start")->ToleranceVector(s.head));
    const DirectMaxima after = Direct(s, optimal.plans[0].ToleranceVector(s.head));
    std::printf("%s: exact max %.6g mm -> %.6g mm, cost %.4g -> %.4g\n", HeadFamilyName(family), before.exact, after.exact,
                ComputePlanCost(*start.Find("start")).total, ComputePlanCost(optimal.plans[0]).total);
    EXPECT_LE(after.exact, before.exact * (1 + 1e-6));
    EXPECT_LE(after.first_order, before.exact * (1 + 1e-6));
    EXPECT_LE(ComputePlanCost(optimal.plans[0]).total, ComputePlanCost(*start.Find("start")).total * (1 + 1e-9));
    // The optimum is not the start: some tolerance moved.
    EXPECT_GT((optimal.plans[0].ToleranceVector(s.head) - start.Find("start")->ToleranceVector(s.head)).norm(), 0);
  }
}

}  // namespace
}  // namespace avs::testing
