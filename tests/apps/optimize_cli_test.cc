// `avs optimize` as a user runs it (a coarse study keeps it quick).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli.h"

namespace avs::testing {
namespace {

const std::string kArgs =
    "optimize --head datasets/heads/triclops.yaml --plans datasets/plans/triclops-optimize.yaml "
    "--steps tilt=4,vergence=4 --optimize_steps tilt=8,vergence=8 --curve_points 0 --mode paper ";

TEST(OptimizeCli, WritesAPlanFileThatDesignReads) {
  const std::string dir = TempDir("optimize");
  const CliResult r = RunAvs(kArgs + "--requirement 8% --out " + dir + "/opt.yaml --json " + dir + "/opt.json");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(dir + "/opt.json"));
  EXPECT_TRUE(j["feasible"].get<bool>());
  EXPECT_GT(j["optimal"]["cost"].get<double>(), 0);
  // The written plan is a plan file `avs design` accepts, and it meets the requirement there.
  const CliResult d = RunAvs("design --head datasets/heads/triclops.yaml --plans " + dir +
                             "/opt.yaml --steps tilt=4,vergence=4 --mc_samples 0 --model exact --json " + dir + "/d.json");
  ASSERT_EQ(d.status, 0) << d.output;
  const nlohmann::json dj = nlohmann::json::parse(ReadFile(dir + "/d.json"));
  EXPECT_LE(dj["plans"][0]["modes"]["paper"]["max_relative_error_percent"].get<double>(), 8.0 * (1 + 1e-6));
  EXPECT_NEAR(dj["plans"][0]["relative_cost"].get<double>(), j["optimal"]["cost"].get<double>(), 1e-6);
}

TEST(OptimizeCli, InfeasibleRequirementSaysTheBestReachable) {
  const std::string dir = TempDir("optimize-infeasible");
  const CliResult r = RunAvs(kArgs + "--requirement 0.5% --json " + dir + "/opt.json");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("best"), std::string::npos) << r.output;
  // Proved (the Phase I bound), so not hedged; a solve cut short would say NOT PROVED.
  EXPECT_EQ(r.output.find("NOT PROVED"), std::string::npos) << r.output;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(dir + "/opt.json"));
  EXPECT_FALSE(j["feasible"].get<bool>());
  EXPECT_TRUE(j["infeasibility_proved"].get<bool>());
}

TEST(OptimizeCli, BadRequirementIsExitTwo) {
  EXPECT_EQ(RunAvs(kArgs + "--requirement 6.5").status, 2);
  EXPECT_EQ(RunAvs(kArgs + "--requirement plan:nope").status, 2);
}

// Issue 10 defect 11: an absolute requirement states errors in mm, not as 0 %.
TEST(OptimizeCli, AbsoluteRequirementReportsMillimetres) {
  const std::string dir = TempDir("optimize-abs");
  const CliResult r = RunAvs(kArgs + "--requirement 25mm --json " + dir + "/opt.json");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(dir + "/opt.json"));
  EXPECT_EQ(j["schema_version"].get<int>(), 2);
  const auto& e = j["optimal"]["error"];
  EXPECT_TRUE(e["verification_grid_exact_percent"].is_null());
  EXPECT_NEAR(e["verification_grid_exact_mm"].get<double>(), 25 * e["verification_grid_exact_ratio"].get<double>(), 1e-9);
  EXPECT_LE(e["verification_grid_exact_mm"].get<double>(), 25 * (1 + 1e-6));
}

}  // namespace
}  // namespace avs::testing
