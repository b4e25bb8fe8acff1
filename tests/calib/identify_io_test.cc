// The as-built file round-trips through LoadHeadFile; avs check's verdicts; `avs identify` and
// `avs check` end to end on a synthetic observations file.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "calib/as_built.h"
#include "calib/identify.h"
#include "calib/identify_input.h"
#include "identify_synthetic.h"
#include "model/io/head_writer.h"
#include "model/io/plan_file.h"

namespace avs {
namespace {

std::string ReadText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

const io::HeadFile& TriclopsFile() {
  static const io::HeadFile file = io::LoadHeadFile("datasets/heads/triclops.yaml");
  return file;
}

TEST(AsBuilt, WrittenFileLoadsBackWithTheSameNumbers) {
  testing::SyntheticOptions so;
  so.seed = 3;
  so.frames = 20;
  const Head& head = TriclopsFile().head;
  const auto cap = testing::MakeSyntheticCapture(head, so);
  const IdentificationResult r = IdentifyHead(cap.data, IdentifyOptions{});
  const io::AsBuiltBlock b = MakeAsBuiltBlock(r, "unit test");
  const std::string text = io::FormatAsBuiltHeadFile(ReadText("datasets/heads/triclops.yaml"), head, TriclopsFile().units, b);
  // Written twice (an as-built file as input) the block is replaced, not repeated.
  const std::string again = io::FormatAsBuiltHeadFile(text, head, TriclopsFile().units, b);
  EXPECT_EQ(text, again);
  const io::HeadFile back = io::ParseHeadFile(io::YamlNode::LoadString(text, "as-built.yaml"));
  ASSERT_TRUE(back.as_built.has_value());
  const io::AsBuiltBlock& a = *back.as_built;
  for (int k = 0; k < head.num_errors(); ++k) {
    EXPECT_NEAR(a.link_errors[k], b.link_errors[k], 1e-14 * std::max(1.0, std::abs(b.link_errors[k]))) << k;
    EXPECT_EQ(a.determined[k], b.determined[k]) << k;
    if (b.determined[k]) EXPECT_NEAR(a.link_error_sigma[k], b.link_error_sigma[k], 1e-14 * b.link_error_sigma[k]) << k;
    else EXPECT_TRUE(std::isnan(a.link_error_sigma[k]));
  }
  ASSERT_EQ(a.covariance.rows(), head.num_errors() + 6 * head.num_cameras());  // link errors, then mounts
  EXPECT_LT((a.covariance - b.covariance).norm(), 1e-15 * b.covariance.norm());
  for (int c = 0; c < head.num_cameras(); ++c)
    EXPECT_LT((a.mounts[c].matrix() - b.mounts[c].matrix()).norm(), 1e-12);
  EXPECT_EQ(a.source, "unit test");
  // The compensated model is nominal + errors with the identified mounts.
  const Head comp = CompensatedModel(back.head, a);
  EXPECT_NEAR(comp.links()[1].nominal.r, head.links()[1].nominal.r + a.link_errors[4 + kR], 1e-12);
}

TEST(AsBuilt, QuantileAndVerdicts) {
  EXPECT_NEAR(TwoSidedNormalQuantile(0.95), 1.959963984540054, 1e-9);
  EXPECT_NEAR(TwoSidedNormalQuantile(0.6826894921370859), 1.0, 1e-9);
  const double k = 2;
  EXPECT_EQ(JudgeError(0.1, 0.1, true, 0.35, k), Verdict::kPass);
  EXPECT_EQ(JudgeError(-0.6, 0.1, true, 0.35, k), Verdict::kFail);
  EXPECT_EQ(JudgeError(0.3, 0.1, true, 0.35, k), Verdict::kUndetermined);
  EXPECT_EQ(JudgeError(0.0, NAN, false, 0.35, k), Verdict::kUndetermined);
}

TEST(AsBuilt, CheckFailsAPartOutOfTolerance) {
  const Head& head = TriclopsFile().head;
  const auto plans = io::LoadPlanFile("datasets/plans/triclops-table1.yaml", head);
  io::AsBuiltBlock b;
  b.link_errors = Eigen::VectorXd::Zero(head.num_errors());
  b.link_error_sigma = Eigen::VectorXd::Constant(head.num_errors(), 1e-5);
  b.determined.assign(head.num_errors(), true);
  b.estimable_covariance = Eigen::MatrixXd::Identity(head.num_errors(), head.num_errors()) * 1e-10;
  const CheckReport ok = CheckAsBuilt(head, b, *plans.Find("1"), 0.95);
  EXPECT_FALSE(ok.any_fail);
  for (const PartVerdict& p : ok.parts) EXPECT_EQ(p.verdict, Verdict::kPass) << p.name;
  b.link_errors[4 * head.FindLink("2R") + kAlpha] = DegToRad(2.0);  // plan 1: 0.8°
  b.determined[0] = false;
  b.estimable_covariance = Eigen::MatrixXd::Identity(head.num_errors() - 1, head.num_errors() - 1) * 1e-10;
  const CheckReport bad = CheckAsBuilt(head, b, *plans.Find("1"), 0.95);
  EXPECT_TRUE(bad.any_fail);
  EXPECT_EQ(bad.parts[0].verdict, Verdict::kUndetermined);  // pan: dθ1 not measured
  EXPECT_EQ(bad.parts[1].verdict, Verdict::kFail);          // tilt
  EXPECT_NE(bad.Format(head, TriclopsFile().units).find("FAIL"), std::string::npos);
}

int RunAvs(const std::string& args) {
  const std::string cmd = std::string(AVS_BINARY) + " " + args + " > /dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WEXITSTATUS(status);
}

TEST(IdentifyCommand, IdentifyThenCheck) {
  testing::SyntheticOptions so;
  so.seed = 8;
  so.frames = 20;
  so.tag_rows = 4, so.tag_cols = 5;
  const Head& head = TriclopsFile().head;
  const auto cap = testing::MakeSyntheticCapture(head, so);
  const std::string dir = ::testing::TempDir();
  const std::string obs = dir + "/avs-identify-obs.yaml", out = dir + "/avs-as-built.yaml", json = dir + "/avs-identify.json";
  {
    std::ofstream f(obs);
    f << FormatObservationsFile(cap.data, std::string(AVS_SOURCE_DIR) + "/datasets/heads/triclops.yaml");
  }
  // The loader reads back what was written.
  const auto in = LoadCaptureForIdentification(obs);
  ASSERT_EQ(in->data.observations.size(), cap.data.observations.size());
  EXPECT_EQ(in->data.observations[7].pixel, cap.data.observations[7].pixel);
  EXPECT_EQ(RunAvs("identify --dataset=" + obs + " --out=" + out + " --json=" + json +
                " --plans=datasets/plans/triclops-table1.yaml --plan=1"), 0);
  const io::HeadFile hf = io::LoadHeadFile(out);
  ASSERT_TRUE(hf.as_built.has_value());
  EXPECT_FALSE(hf.as_built->determined[0]);  // dθ1: trades with the target's yaw
  EXPECT_NE(ReadText(json).find("\"converged\": true"), std::string::npos);
  const int check = RunAvs("check --as_built=" + out + " --plans=datasets/plans/triclops-table1.yaml --plan=1");
  // Plan-1-sized errors on synthetic TRICLOPS: no part of this seed is out of tolerance by more
  // than the data can show, so nothing FAILs (exit 0); the report states the decision rule.
  EXPECT_EQ(check, 0);
  // An unknown plan is bad input.
  EXPECT_EQ(RunAvs("check --as_built=" + out + " --plans=datasets/plans/triclops-table1.yaml --plan=nope"), 2);
  // No convergence: exit status 3 and no as-built file.
  std::remove(out.c_str());
  EXPECT_EQ(RunAvs("identify --dataset=" + obs + " --out=" + out + " --max_iterations=1"), 3);
  EXPECT_FALSE(std::ifstream(out).good());
  // Bad input.
  EXPECT_EQ(RunAvs("identify --dataset=/nonexistent.yaml --out=" + out), 2);
}

}  // namespace
}  // namespace avs
