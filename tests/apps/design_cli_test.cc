// `avs design` and `avs kinematics` as a user runs them.
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "cli.h"

namespace avs::testing {
namespace {

const std::string kHead = "--head datasets/heads/triclops.yaml";
const std::string kPlans = "--plans datasets/plans/triclops-table1.yaml";

TEST(DesignCli, WritesJsonWithThePaperFields) {
  const std::string dir = TempDir("design");
  const CliResult r = RunAvs("design " + kHead + " " + kPlans + " --steps tilt=2,vergence=2 --mc_samples 10 --json " +
                             dir + "/d.json --csv " + dir + "/d.csv");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(dir + "/d.json"));
  ASSERT_EQ(j["plans"].size(), 6u);
  for (const auto& p : j["plans"]) {
    EXPECT_TRUE(p.contains("name"));
    EXPECT_TRUE(p["max_relative_error_percent"].is_number());
    EXPECT_TRUE(p["relative_cost"].is_number());
  }
  EXPECT_NEAR(j["plans"][0]["relative_cost"].get<double>(), 14.7, 0.05);
  // The summary line names the best plan; the CSV has a header and one row per configuration.
  EXPECT_NE(r.output.find("avs design: 6 plan(s)"), std::string::npos);
  const std::string csv = ReadFile(dir + "/d.csv");
  EXPECT_EQ(csv.rfind("plan,configuration,image_point,tilt_deg,vergence_deg,status", 0), 0u);
  const size_t rows = std::count(csv.begin(), csv.end(), '\n') - 1;
  EXPECT_EQ(rows, 6u * j["study"]["configurations"].get<size_t>());
}

// --worst_signs computes the worst-sign column beside a paper headline: the same maxima as
// --mode worst gives, and paper mode without it leaves the column out (null in the JSON).
TEST(DesignCli, WorstSignsColumnEqualsTheWorstMode) {
  const std::string dir = TempDir("design-worst");
  auto run = [&](const std::string& flags, const std::string& name) {
    const CliResult r = RunAvs("design " + kHead + " " + kPlans + " --steps tilt=4,vergence=4 --mc_samples 0 " + flags +
                               " --json " + dir + "/" + name);
    EXPECT_EQ(r.status, 0) << r.output;
    return nlohmann::json::parse(ReadFile(dir + "/" + name));
  };
  const nlohmann::json both = run("--mode paper --worst_signs", "a.json"), worst = run("--mode worst", "b.json"),
                       paper = run("--mode paper", "c.json");
  ASSERT_EQ(both["plans"].size(), 6u);
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(both["plans"][i]["modes"]["worst"]["max_relative_error_percent"],
              worst["plans"][i]["modes"]["worst"]["max_relative_error_percent"]);
    EXPECT_EQ(both["plans"][i]["max_relative_error_percent"], paper["plans"][i]["max_relative_error_percent"]);
    EXPECT_TRUE(paper["plans"][i]["modes"]["worst"].is_null()) << paper["plans"][i]["modes"];
  }
}

// The Orocos-KDL baseline of issue 15 (tests/benchmarks/kdl_sweep.cc: KDL's DH frames, the
// least-squares point, a central finite-difference gradient) is an independent computation of
// the paper-mode first-order sweep: its per-plan maxima must equal avs design's before the two
// are compared for speed (docs/performance.md). It prints 4 decimals of a percentage; the finite
// differences add ~1e-6.
TEST(DesignCli, OrocosKdlBaselineComputesTheSameMaxima) {
#ifndef AVS_KDL_SWEEP
  GTEST_SKIP() << "kdl_sweep not built (liborocos-kdl-dev missing; apps/install-deps installs it)";
#else
  const std::string dir = TempDir("kdl");
  const CliResult kdl = RunCommand(std::string(AVS_KDL_SWEEP) + " datasets/heads/triclops.yaml datasets/plans/triclops-table1.yaml");
  ASSERT_EQ(kdl.status, 0) << kdl.output;
  const CliResult r = RunAvs("design " + kHead + " " + kPlans + " --mode paper --model first-order --mc_samples 0 --json " +
                             dir + "/d.json");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(dir + "/d.json"));
  ASSERT_EQ(j["plans"].size(), 6u);
  for (size_t i = 0; i < 6; ++i) {
    const std::string key = "plan " + std::to_string(i + 1) + ": paper max relative error ";
    const size_t at = kdl.output.find(key);
    ASSERT_NE(at, std::string::npos) << kdl.output;
    const double kdl_percent = std::stod(kdl.output.substr(at + key.size()));
    EXPECT_NEAR(j["plans"][i]["max_relative_error_percent"].get<double>(), kdl_percent, 6e-5) << key;
  }
#endif
}

TEST(DesignCli, BadInputIsExitTwoWithFileAndLine) {
  const std::string dir = TempDir("bad");
  std::system(("sed 's/alpha: 90}/alpha: ninety}/' datasets/heads/triclops.yaml > " + dir + "/h.yaml").c_str());
  const CliResult r = RunAvs("design --head " + dir + "/h.yaml " + kPlans);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("h.yaml:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("links[0].alpha: expected a number, got 'ninety'"), std::string::npos) << r.output;
  EXPECT_EQ(RunAvs("design " + kHead + " " + kPlans + " --model linear").status, 2);
  EXPECT_EQ(RunAvs("design " + kHead + " " + kPlans + " --steps tilt=0").status, 2);
  EXPECT_EQ(RunAvs("design " + kHead + " " + kPlans + " --plan 9").status, 2);
  EXPECT_EQ(RunAvs("design " + kHead + " --no_such_flag=1").status, 2);
  // Dashes and underscores name the same flag (as gflags reads them).
  EXPECT_EQ(RunAvs("design " + kHead + " " + kPlans + " --mc-samples=0 --steps tilt=8,vergence=8").status, 0);
}

TEST(DesignCli, NeverOverwritesAnInput) {
  const std::string dir = TempDir("overwrite");
  std::system(("cp datasets/plans/triclops-table1.yaml " + dir + "/p.yaml").c_str());
  const std::string before = ReadFile(dir + "/p.yaml");
  const CliResult r = RunAvs("design " + kHead + " --plans " + dir + "/p.yaml --steps tilt=8,vergence=8 --json " + dir + "/p.yaml");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("refusing to overwrite an input file"), std::string::npos) << r.output;
  EXPECT_EQ(ReadFile(dir + "/p.yaml"), before);
}

TEST(DesignCli, HelpListsFlagsAndAnExample) {
  const CliResult r = RunAvs("design --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("--mode"), std::string::npos);
  EXPECT_NE(r.output.find("example:"), std::string::npos);
  const CliResult all = RunAvs("help");
  EXPECT_NE(all.output.find("kinematics"), std::string::npos);
}

TEST(KinematicsCli, LabelledJacobian) {
  const CliResult r = RunAvs("kinematics " + kHead + " --joints tilt=-10,verge_left=-20,verge_right=20");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  ASSERT_EQ(j["cameras"].size(), 2u);
  const auto& cols = j["cameras"][0]["error_jacobian"]["columns"];
  EXPECT_EQ(cols.size(), 12u);  // 3 links × 4 parameters in the left chain
  EXPECT_EQ(cols[0]["label"], "dtheta[1]");
  EXPECT_EQ(RunAvs("kinematics " + kHead + " --joints tilt=99").status, 2);  // outside the limits
}

// Issue 11: the parallel pan-tilt rig. The paper's image point cannot triangulate it: an error
// naming why and the remedy, exit 2, not "0.00 %" and exit 0. Its own task-space study works.
const std::string kParallel =
    "design --head datasets/heads/parallel-pan-tilt.yaml --plans datasets/plans/parallel-pan-tilt.yaml "
    "--mc_samples 0 ";

TEST(DesignCli, ParallelRigImagePointIsAnErrorNamingTheRemedy) {
  const CliResult r = RunAvs(kParallel + "--image_point 0,0");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("nothing evaluated"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--gaze_distances"), std::string::npos) << r.output;
}

TEST(DesignCli, ParallelRigTaskSpaceStudy) {
  const std::string dir = TempDir("parallel");
  const CliResult r = RunAvs(kParallel + "--json " + dir + "/d.json");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(dir + "/d.json"));
  EXPECT_EQ(j["schema_version"].get<int>(), 2);
  EXPECT_EQ(j["metric"], "absolute");
  EXPECT_EQ(j["study"]["points"], "gaze");
  EXPECT_EQ(j["left_out"]["evaluated"].get<size_t>(), 49u * 4u);
  const auto& plan = j["plans"][0];
  EXPECT_GT(plan["max_abs_error_mm"].get<double>(), 0);
  EXPECT_TRUE(plan["modes"]["worst"].is_null());  // paper mode: no worst-sign search
  EXPECT_EQ(plan["worst_against_depth"].size(), 8u);
  // A field of view that leaves most points out is a loud warning, in the output and the JSON.
  const CliResult w = RunAvs(kParallel + "--field_of_view 2,2 --json " + dir + "/w.json");
  ASSERT_EQ(w.status, 0) << w.output;
  EXPECT_NE(w.output.find("WARNING"), std::string::npos) << w.output;
  EXPECT_EQ(nlohmann::json::parse(ReadFile(dir + "/w.json"))["warnings"].size(), 1u);
}

}  // namespace
}  // namespace avs::testing
