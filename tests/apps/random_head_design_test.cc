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

void CompareWithDirectComputation(HeadFamily family, uint64_t seed) {
  std::mt19937_64 rng(seed);
  const Head head = RandomCameraHead(family, &rng, 1000);
  SCOPED_TRACE(std::string(HeadFamilyName(family)) + " seed " + std::to_string(seed));
  const double mm_per_in = kMillimetresPerInch;
  std::vector<Axis> axes;
  for (const Joint& j : head.joints()) {
    const bool prismatic = j.type == JointType::kPrismatic;
    const double to_file = prismatic ? 1 / mm_per_in : 180 / kPi;
    // The slide's range a little inside its limits and a step that does not divide it.
    const double lo = j.lower * to_file * (prismatic ? 0.9 : 1), hi = j.upper * to_file * (prismatic ? 0.9 : 1);
    axes.push_back({j.name, lo, hi, (hi - lo) / (prismatic ? 4.3 : 4)});
  }
  const std::vector<double> gaze_in = {700 / mm_per_in, 1300 / mm_per_in};
  const std::string dir = TempDir("random-design");
  {
    const io::FileUnits inches{*ParseLengthUnit("in"), *ParseAngleUnit("deg")};
    std::ofstream h(dir + "/head.yaml");
    h.precision(17);
    h << io::FormatHeadFile(head, inches, "random head", "random_head_design_test");
    h << "study:\n  gaze_distances: [" << gaze_in[0] << ", " << gaze_in[1] << "]\n  metric: absolute\n  axes:\n";
    for (const Axis& a : axes)
      h << "    - {name: " << a.joint << ", joints: {" << a.joint << ": 1}, min: " << a.min << ", max: " << a.max
        << ", step: " << a.step << "}\n";
    std::ofstream p(dir + "/plans.yaml");
    p << "units: {length: in, angle: deg}\n"
         "features:\n"
         "  dtheta: {cost_model: average, manufacturing: false}\n"
         "  dd:     {cost_model: average, manufacturing: false}\n"
         "  dr:     {cost_model: average, manufacturing: true}\n"
         "  dalpha: {cost_model: average, manufacturing: true}\n"
         "parts:\n  - {name: all, links: [";
    for (int l = 0; l < head.num_links(); ++l) p << (l ? ", " : "") << "\"" << head.links()[l].name << "\"";
    p << "]}\nplans:\n  - name: p\n    tolerances:\n      all: {dtheta: " << kTolDeg << ", dalpha: " << kTolDeg
      << ", dd: " << kTolIn << ", dr: " << kTolIn << "}\n";
  }

  // The direct computation: every configuration of the grid, both gaze points.
  Eigen::VectorXd t(head.num_errors());
  for (int e = 0; e < t.size(); ++e) t[e] = DhIsAngular(e % 4) ? kTolDeg * kPi / 180 : kTolIn * mm_per_in;
  SweepDomain points;  // only its study points are used (NominalStudyPoint)
  points.point_kind = StudyPointKind::kGaze;
  points.gaze_distances = {700, 1300};
  DepthErrorWorkspace ws(head);
  double first_order = 0, exact = 0;
  size_t evaluated = 0;
  Eigen::VectorXd q(head.num_joints());
  std::function<void(size_t)> visit = [&](size_t a) {
    if (a == axes.size()) {
      for (size_t i = 0; i < points.gaze_distances.size(); ++i) {
        Triangulation nominal;
        if (NominalStudyPoint(head, points, i, q, &ws, true, &nominal) != PointStatus::kOk) continue;
        ++evaluated;
        first_order = std::max(first_order, (ws.gradient * t).norm());
        const Triangulation perturbed = PointWithErrors(head, q, t, ErrorModel::kExact, &ws);
        exact = std::max(exact, (perturbed.point - nominal.point).norm());
      }
      return;
    }
    const bool prismatic = head.joints()[a].type == JointType::kPrismatic;
    for (double v : Values(axes[a])) {
      q[a] = prismatic ? v * mm_per_in : v * kPi / 180;
      visit(a + 1);
    }
  };
  visit(0);
  ASSERT_GT(evaluated, 100u);

  for (const char* model : {"first-order", "exact"}) {
    const CliResult r = RunAvs("design --head " + dir + "/head.yaml --plans " + dir + "/plans.yaml --mode paper --model " +
                               model + " --mc_samples 0 --progress never --json " + dir + "/d.json");
    ASSERT_EQ(r.status, 0) << r.output;
    const nlohmann::json j = nlohmann::json::parse(ReadFile(dir + "/d.json"));
    EXPECT_EQ(j["left_out"]["total"].get<size_t>(), j["study"]["configurations"].get<size_t>() * 2);
    EXPECT_EQ(j["left_out"]["evaluated"].get<size_t>(), evaluated) << j["left_out"];
    const double want = std::string(model) == "exact" ? exact : first_order;
    EXPECT_NEAR(j["plans"][0]["max_abs_error_mm"].get<double>(), want, 1e-9 * want) << model;
    // The terminal shows it in the head file's unit.
    std::ostringstream in_inches;
    in_inches.precision(4);
    in_inches << want / mm_per_in << " in";
    EXPECT_NE(r.output.find(in_inches.str()), std::string::npos) << in_inches.str() << "\n" << r.output;
  }
}

TEST(RandomHeadDesign, MaximaInInchesEqualADirectComputation) {
  for (HeadFamily family : {HeadFamily::kSlide, HeadFamily::kSkewVergence}) CompareWithDirectComputation(family, 21);
}

}  // namespace
}  // namespace avs::testing
