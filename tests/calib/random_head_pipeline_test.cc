// The build-time workflow as a user runs it (avs simulate → detect → identify → check), on random
// heads unlike TRICLOPS written to head files in inches: a prismatic slide with one camera on the
// tilt link and one on the vergence link, and skewed, non-intersecting axes with a fixed offset
// link (tests/model/random_head.h). The plan's tolerances are in inches and degrees; the capture
// is simulated with errors drawn within twice them, so some parts are out of tolerance.
// What is checked comes from the simulation's truth (the manifest's ground truth), not from the
// code under test:
//   - every PASS is a part whose true errors are all within its tolerances, every FAIL one with
//     an error outside (avs check's default γ = 0.95: each kind of wrong verdict at most 5 % of
//     the parts on its side, far less in practice; the seeds are fixed);
//   - every link error the as-built file calls measured is within 4σ of the truth;
//   - the file's numbers are in the head file's units (read back: the same as the truth in mm).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <sstream>
#include <string>

#include "apps/cli.h"
#include "calib/dataset.h"
#include "model/dh.h"
#include "model/io/head_file.h"
#include "model/io/head_writer.h"
#include "model/units.h"
#include "random_head.h"

namespace avs {
namespace {

constexpr double kTolDeg = 0.6;  // every angular tolerance of the plan, deg
constexpr double kTolIn = 0.08;  // every length tolerance, in (2.032 mm)

std::string PlanText(const Head& head, double scale) {
  std::ostringstream s;
  s << "units: {length: in, angle: deg}\n"
       "features:\n"
       "  dtheta: {cost_model: average, manufacturing: false}\n"
       "  dd:     {cost_model: average, manufacturing: false}\n"
       "  dr:     {cost_model: average, manufacturing: true}\n"
       "  dalpha: {cost_model: average, manufacturing: true}\n"
       "parts:\n";
  for (const Link& l : head.links()) s << "  - {name: \"" << l.name << "\", links: [\"" << l.name << "\"]}\n";
  s << "plans:\n  - name: p\n    tolerances:\n";
  for (const Link& l : head.links())
    s << "      \"" << l.name << "\": {dtheta: " << scale * kTolDeg << ", dalpha: " << scale * kTolDeg
      << ", dd: " << scale * kTolIn << ", dr: " << scale * kTolIn << "}\n";
  return s.str();
}

// The board (datasets/targets/triclops-6x8.yaml, 404 × 300 mm) facing the head about 1 m ahead,
// turned 12° about its vertical axis and 7° about its horizontal one so the focal lengths and the
// distance separate.
std::string SimulationText(int frames) {
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(DegToRad(12), Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(DegToRad(7), Eigen::Vector3d::UnitY()))
                                .toRotationMatrix();
  Eigen::Matrix3d facing;
  facing << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // target x → base −y, y → −z, z (into the board) → +x
  const Eigen::Matrix3d m = r * facing;
  const Eigen::Vector3d t = Eigen::Vector3d(1000, 0, 0) - m * Eigen::Vector3d(202, 150, 0);
  std::ostringstream s;
  s.precision(17);
  s << "description: random head pipeline test\n"
       "units: {length: mm, angle: deg}\n"
       "head: head.yaml\n"
       "target: " << AVS_SOURCE_DIR << "/datasets/targets/triclops-6x8.yaml\n"
       "as_built: {plan_file: wide.yaml, plan: p, mount_rotation: 0.3, mount_translation: 0.5}\n"
       "base_from_target:\n  rotation: {matrix: [";
  for (int i = 0; i < 3; ++i) s << (i ? ", " : "") << "[" << m(i, 0) << ", " << m(i, 1) << ", " << m(i, 2) << "]";
  s << "]}\n  translation: [" << t.x() << ", " << t.y() << ", " << t.z() << "]\n"
       "cameras:\n"
       "  - name: left\n    image_size: [640, 480]\n"
       "    intrinsics: {fx: 905.2, fy: 903.6, cx: 321.4, cy: 238.2, k1: -0.16, k2: 0.09, p1: 0.0006, p2: -0.0004, k3: 0}\n"
       "  - name: right\n    image_size: [640, 480]\n"
       "    intrinsics: {fx: 898.6, fy: 897.9, cx: 317.1, cy: 243.6, k1: -0.14, k2: 0.07, p1: -0.0003, p2: 0.0005, k3: 0}\n"
       "frames: " << frames << "\n"
       "selection: {candidates: 20000, min_tags: 16, min_tag_px: 20, max_tilt: 60}\n"
       "encoder_noise_sigma: 0.01\n"
       "render: {supersample: 2, blur_sigma_px: 0.7, noise_sigma: 0.3, lighting: 0.25, black: 25, white: 230, background: 90}\n"
       "image: {format: png}\n";
  return s.str();
}

struct PartVerdicts {
  std::map<std::string, std::string> parts;
  bool head_fail = false;
};

PartVerdicts ParseCheck(const std::string& out) {
  PartVerdicts v;
  const size_t at = out.find("parts:\n");
  if (at == std::string::npos) return v;
  std::istringstream in(out.substr(at + 7));
  std::string line;
  const std::regex re("^  (.+): (PASS|FAIL|UNDETERMINED)( .*)?$");
  while (std::getline(in, line)) {
    std::smatch m;
    if (!std::regex_match(line, m, re)) continue;
    if (m[1] == "head") v.head_fail = m[2] == "FAIL";
    else v.parts[m[1]] = m[2];
  }
  return v;
}

void RunPipeline(testing::HeadFamily family, uint64_t seed, int* passes, int* fails, int* measured) {
  std::mt19937_64 rng(seed);
  const Head head = testing::RandomCameraHead(family, &rng, 1000);
  SCOPED_TRACE(std::string(testing::HeadFamilyName(family)) + " seed " + std::to_string(seed));
  const std::string d = testing::TempDir(std::string("random-pipeline-") + testing::HeadFamilyName(family));
  const io::FileUnits inches{*ParseLengthUnit("in"), *ParseAngleUnit("deg")};
  std::ofstream(d + "/head.yaml") << io::FormatHeadFile(head, inches, "random head", "random_head_pipeline_test");
  std::ofstream(d + "/plan.yaml") << PlanText(head, 1);
  std::ofstream(d + "/wide.yaml") << PlanText(head, 2);
  std::ofstream(d + "/sim.yaml") << SimulationText(24);
  const bool verbose = getenv("AVS_PIPELINE_VERBOSE") != nullptr;
  auto run = [verbose](const std::string& args) {
    const auto start = std::chrono::steady_clock::now();
    testing::CliResult r = testing::RunAvs(args);
    if (verbose)
      std::printf("%.1f s: avs %s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
                  args.substr(0, args.find(' ')).c_str());
    return r;
  };
  testing::CliResult r = run("simulate --sim_config " + d + "/sim.yaml --seed " + std::to_string(seed) +
                                         " --out " + d + "/sim --progress never");
  ASSERT_EQ(r.status, 0) << r.output;
  r = run("detect --dataset " + d + "/sim --progress never");
  ASSERT_EQ(r.status, 0) << r.output;
  r = run("identify --dataset " + d + "/sim --out " + d + "/as-built.yaml --progress never");
  ASSERT_EQ(r.status, 0) << r.output;
  if (verbose) std::printf("%s\n", r.output.c_str());
  const testing::CliResult check = run("check --as_built " + d + "/as-built.yaml --plans " + d + "/plan.yaml");
  ASSERT_TRUE(check.status == 0 || check.status == 1) << check.output;
  if (verbose) std::printf("%s\n", check.output.c_str());

  const calib::Dataset ds = calib::LoadDataset(d + "/sim");
  ASSERT_TRUE(ds.truth);
  const Eigen::VectorXd& truth = ds.truth->link_errors;
  ASSERT_EQ(truth.size(), head.num_errors());

  // Verdicts against the truth.
  const PartVerdicts v = ParseCheck(check.output);
  ASSERT_EQ(static_cast<int>(v.parts.size()), head.num_links()) << check.output;
  bool any_out = false;
  int run_fails = 0;
  for (int l = 0; l < head.num_links(); ++l) {
    bool out = false;
    for (int q = 0; q < 4; ++q) {
      const double tol = DhIsAngular(q) ? DegToRad(kTolDeg) : kTolIn * kMillimetresPerInch;
      out = out || std::abs(truth[4 * l + q]) > tol;
    }
    any_out = any_out || out;
    const std::string& verdict = v.parts.at(head.links()[l].name);
    if (verdict == "PASS") EXPECT_FALSE(out) << "false PASS of " << head.links()[l].name << "\n" << check.output;
    if (verdict == "FAIL") EXPECT_TRUE(out) << "false FAIL of " << head.links()[l].name << "\n" << check.output;
    *passes += verdict == "PASS";
    run_fails += verdict == "FAIL";
  }
  *fails += run_fails;
  if (v.head_fail) EXPECT_TRUE(any_out) << check.output;
  // Exit status 1 exactly when a part or the head FAILs (apps/exit_status.h).
  EXPECT_EQ(check.status == 1, v.head_fail || run_fails > 0) << check.output;

  // Measured values against the truth, read back from the file the user gets (inches, degrees).
  const std::string text = testing::ReadFile(d + "/as-built.yaml");
  EXPECT_NE(text.find("units: {length: in, angle: deg}"), std::string::npos);
  const io::HeadFile hf = io::LoadHeadFile(d + "/as-built.yaml");
  ASSERT_TRUE(hf.as_built);
  const io::AsBuiltBlock& ab = *hf.as_built;
  EXPECT_TRUE(ab.noise_trusted) << ab.noise;
  for (int e = 0; e < head.num_errors(); ++e) {
    if (!ab.determined[e]) continue;
    ++*measured;
    ASSERT_TRUE(std::isfinite(ab.link_error_sigma[e]) && ab.link_error_sigma[e] > 0) << head.ErrorLabel(e);
    EXPECT_LE(std::abs(ab.link_errors[e] - truth[e]), 4 * ab.link_error_sigma[e])
        << head.ErrorLabel(e) << ": measured " << ab.link_errors[e] << " ± " << ab.link_error_sigma[e] << ", truth "
        << truth[e];
  }
  std::filesystem::remove_all(d);
}

TEST(RandomHeadPipelineSlow, CheckVerdictsAndMeasuredValuesMatchTheTruth) {
  int passes = 0, fails = 0, measured = 0;
  for (testing::HeadFamily family : {testing::HeadFamily::kSlide, testing::HeadFamily::kSkewVergence})
    for (uint64_t seed : {11, 12}) RunPipeline(family, seed, &passes, &fails, &measured);
  std::printf("random-head pipeline: %d PASS, %d FAIL, %d link errors measured\n", passes, fails, measured);
  // Not vacuous: the verdicts and the values above were actually exercised.
  EXPECT_GT(fails, 0);
  EXPECT_GT(measured, 10);
}

// More seeds and all three families, for exploring (not run by ctest):
//   AVS_PIPELINE_SEEDS=10 build/tests/calib_tests --gtest_also_run_disabled_tests \
//     --gtest_filter='RandomHeadPipelineSlow.DISABLED_Explore'
TEST(RandomHeadPipelineSlow, DISABLED_Explore) {
  const char* n = getenv("AVS_PIPELINE_SEEDS");
  const int seeds = n ? std::atoi(n) : 5;
  int passes = 0, fails = 0, measured = 0;
  for (testing::HeadFamily family : testing::kHeadFamilies)
    for (int seed = 100; seed < 100 + seeds; ++seed) RunPipeline(family, seed, &passes, &fails, &measured);
  std::printf("random-head pipeline: %d PASS, %d FAIL, %d link errors measured\n", passes, fails, measured);
}

}  // namespace
}  // namespace avs
