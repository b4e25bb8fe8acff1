// `avs detect` → `avs identify` → `avs check` as a user runs them, attacked where the in-library
// tests (tests/calib/verdict_adversarial_test.cc) found the pipeline could be made to lie:
//  - a --joint_noise smaller than the encoders' real scatter (datasets/triclops-sim was simulated
//    with 0.01°; given 0.001°) must leave `avs check` without a PASS or FAIL;
//  - a plan tolerance of 0 is a tolerance: the part FAILs on a measured non-zero error (exit 1),
//    it used to PASS beside a FAIL line with exit 0;
//  - a plan written in other units gives the same verdicts.
// The expected verdicts come from the simulation's truth and the plan, not from the code: the
// dataset's tilt errors (manifest ground truth) are dθ[2L] −0.34°, dθ[2R] +0.70°, far from 0.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cli.h"

namespace avs::testing {
namespace {

std::string PlanFile(const std::string& units, const std::string& tilt_loose, const std::string& tilt_zero) {
  return "units: " + units + "\n"
         "features:\n"
         "  dtheta: {cost_model: average, manufacturing: false}\n"
         "  dd:     {cost_model: average, manufacturing: false}\n"
         "  dr:     {cost_model: average, manufacturing: true}\n"
         "  dalpha: {cost_model: average, manufacturing: true}\n"
         "parts:\n"
         "  - {name: pan,      links: [\"1\"]}\n"
         "  - {name: tilt,     links: [\"2L\", \"2R\"]}\n"
         "  - {name: vergence, links: [\"3L\", \"3R\"]}\n"
         "plans:\n"
         "  - name: loose\n"
         "    tolerances:\n"
         "      pan:      {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}\n"
         "      tilt:     " + tilt_loose + "\n"
         "      vergence: {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}\n"
         "  - name: zero\n"
         "    tolerances:\n"
         "      pan:      {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}\n"
         "      tilt:     " + tilt_zero + "\n"
         "      vergence: {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}\n";
}

std::string PartsSection(const std::string& out) {
  const size_t at = out.find("parts:\n");
  return at == std::string::npos ? "" : out.substr(at);
}

TEST(CheckAdversarial, JointNoiseTooSmallToleranceZeroAndPlanUnits) {
  const std::string dir = TempDir("check-adversarial");
  std::filesystem::copy("datasets/triclops-sim", dir + "/ds", std::filesystem::copy_options::recursive);
  const CliResult det = RunAvs("detect --dataset " + dir + "/ds --progress never");
  ASSERT_EQ(det.status, 0) << det.output;
  {
    std::ofstream(dir + "/plans.yaml") << PlanFile("{length: in, angle: deg}",
                                                   "{dtheta: 0.8, dalpha: 0.8, dd: 0.01, dr: 0.02}",
                                                   "{dtheta: 0, dalpha: 0.8, dd: 0.01, dr: 0.02}");
    // The same plans in mm (0.01 in = 0.254 mm, 0.02 in = 0.508 mm) and rad (0.8° = 0.0139626 rad).
    std::ofstream(dir + "/plans-mm.yaml") << PlanFile("{length: mm, angle: rad}",
                                                      "{dtheta: 0.01396263, dalpha: 0.01396263, dd: 0.254, dr: 0.508}",
                                                      "{dtheta: 0, dalpha: 0.01396263, dd: 0.254, dr: 0.508}");
  }
  const CliResult id = RunAvs("identify --dataset " + dir + "/ds --out " + dir + "/ab.yaml --progress never");
  ASSERT_EQ(id.status, 0) << id.output;

  // The tilt's four errors are measured and well inside the loose tolerances: PASS, exit 0.
  const CliResult loose = RunAvs("check --as_built " + dir + "/ab.yaml --plans " + dir + "/plans.yaml --plan loose");
  EXPECT_EQ(loose.status, 0) << loose.output;
  EXPECT_NE(loose.output.find("  tilt: PASS"), std::string::npos) << loose.output;
  // dθ toleranced at 0: the tilt's dθ are shown non-zero (−0.34°, +0.70°), so the tilt FAILs.
  const CliResult zero = RunAvs("check --as_built " + dir + "/ab.yaml --plans " + dir + "/plans.yaml --plan zero");
  EXPECT_EQ(zero.status, 1) << zero.output;
  EXPECT_NE(zero.output.find("  tilt: FAIL"), std::string::npos) << zero.output;
  EXPECT_NE(zero.output.find("dtheta[2L]"), std::string::npos) << zero.output;
  // The plans in mm and rad: the same verdicts, word for word.
  for (const char* plan : {"loose", "zero"}) {
    const CliResult a = RunAvs("check --as_built " + dir + "/ab.yaml --plans " + dir + "/plans.yaml --plan " + plan);
    const CliResult b = RunAvs("check --as_built " + dir + "/ab.yaml --plans " + dir + "/plans-mm.yaml --plan " + plan);
    EXPECT_EQ(a.status, b.status) << plan;
    EXPECT_EQ(PartsSection(a.output), PartsSection(b.output)) << plan;
  }

  // The encoders said ten times better than they are: the identification says the noise model
  // cannot be trusted, and `avs check` gives no verdict at all.
  const CliResult small = RunAvs("identify --dataset " + dir + "/ds --out " + dir + "/ab-small.yaml --joint_noise 0.001 "
                                 "--progress never");
  ASSERT_EQ(small.status, 0) << small.output;
  EXPECT_NE(small.output.find("times the given --joint_noise"), std::string::npos) << small.output;
  // Its sigma are printed, but marked as no uncertainty to use.
  EXPECT_NE(small.output.find("every sigma below assumes noise the data contradict"), std::string::npos) << small.output;
  const CliResult untrusted =
      RunAvs("check --as_built " + dir + "/ab-small.yaml --plans " + dir + "/plans.yaml --plan zero");
  EXPECT_EQ(untrusted.status, 0) << untrusted.output;
  EXPECT_NE(untrusted.output.find("no verdict: the noise model"), std::string::npos) << untrusted.output;
  const std::string parts = PartsSection(untrusted.output);
  EXPECT_EQ(parts.find("PASS"), std::string::npos) << parts;
  EXPECT_EQ(parts.find("FAIL"), std::string::npos) << parts;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace avs::testing
