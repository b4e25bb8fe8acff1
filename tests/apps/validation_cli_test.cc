// The validation commands as a user runs them (docs/validation.md): identify writes target pose
// and intrinsics, --folds reports repeatability, kinematics and simulate apply an as-built file
// (the head-file rule), evaluate reports every model in text and JSON.
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "cli.h"

namespace avs::testing {
namespace {

TEST(ValidationCli, IdentifyFoldsEvaluateAndTheHeadFileRule) {
  const std::string dir = TempDir("validation");
  const CliResult id = RunAvs("identify --dataset datasets/triclops-sim --out " + dir + "/ab.yaml --json " + dir +
                              "/id.json --folds 3 --progress never");
  ASSERT_EQ(id.status, 0) << id.output;
  EXPECT_NE(id.output.find("3-fold repeatability"), std::string::npos);
  const nlohmann::json ij = nlohmann::json::parse(ReadFile(dir + "/id.json"));
  ASSERT_TRUE(ij.contains("folds"));
  EXPECT_EQ(ij["folds"]["k"], 3);
  // TRICLOPS: the 10 link errors measured on their own (mounts and the target trade with the
  // last and first links' errors, so none of theirs is measured alone).
  EXPECT_GE(ij["folds"]["lines"].size(), 10u);
  const std::string ab = ReadFile(dir + "/ab.yaml");
  EXPECT_NE(ab.find("  target:\n    pose:"), std::string::npos);
  EXPECT_NE(ab.find("  intrinsics:\n    \"left\":\n      estimated: false"), std::string::npos);

  // kinematics: the as-built head, said on stderr and in the JSON.
  const CliResult kn = RunAvs("kinematics --head datasets/heads/triclops.yaml");
  const CliResult ka = RunAvs("kinematics --head " + dir + "/ab.yaml");
  ASSERT_EQ(ka.status, 0) << ka.output;
  EXPECT_NE(ka.output.find("is an as-built head"), std::string::npos);
  EXPECT_NE(ka.output.find("\"model\": \"as-built\""), std::string::npos);
  EXPECT_NE(kn.output.find("\"model\": \"nominal\""), std::string::npos);
  EXPECT_NE(ka.output.substr(ka.output.find("base_from_camera")), kn.output.substr(kn.output.find("base_from_camera")));

  // evaluate (here on the capture it was fitted to: the plumbing, not the held-out claim, which
  // tests/calib/evaluate_test.cc checks on split captures).
  const CliResult ev = RunAvs("evaluate --head " + dir + "/ab.yaml --dataset datasets/triclops-sim --json " + dir +
                              "/ev.json --progress never");
  ASSERT_EQ(ev.status, 0) << ev.output;
  EXPECT_NE(ev.output.find("triangulation"), std::string::npos);
  const nlohmann::json ej = nlohmann::json::parse(ReadFile(dir + "/ev.json"));
  ASSERT_EQ(ej["models"].size(), 3u);
  EXPECT_EQ(ej["models"][0]["name"], "nominal");
  EXPECT_EQ(ej["models"][1]["name"], "as-built");
  EXPECT_EQ(ej["models"][2]["name"], "true");
  EXPECT_LT(ej["models"][1]["rms_px"].get<double>(), 0.5 * ej["models"][0]["rms_px"].get<double>());
  EXPECT_EQ(ej["models"][1]["per_frame"].size(), 45u);

  // simulate: an as-built head is the truth; a simulation file that also draws errors is refused.
  std::system(("sed 's#^head: .*#head: " + dir + "/ab.yaml#; s#^target: ../#target: " +
               std::string(AVS_SOURCE_DIR) + "/datasets/#; s#plan_file: ../#plan_file: " + std::string(AVS_SOURCE_DIR) +
               "/datasets/#' datasets/triclops-sim/simulation.yaml > " + dir + "/sim.yaml")
                  .c_str());
  const CliResult sim = RunAvs("simulate --sim_config " + dir + "/sim.yaml --out " + dir + "/sim");
  EXPECT_EQ(sim.status, 2) << sim.output;
  EXPECT_NE(sim.output.find("is an as-built head"), std::string::npos) << sim.output;
  EXPECT_NE(sim.output.find("sim.yaml:"), std::string::npos) << sim.output;
}

}  // namespace
}  // namespace avs::testing
