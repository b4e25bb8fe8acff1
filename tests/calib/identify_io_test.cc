// The as-built file round-trips through LoadHeadFile; avs check's verdicts; `avs identify` and
// `avs check` end to end on a synthetic observations file.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "calib/as_built.h"
#include "calib/identify.h"
#include "calib/identify_input.h"
#include "identify_synthetic.h"
#include "model/io/head_writer.h"
#include "model/io/plan_file.h"
#include "temp_dir.h"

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
  ASSERT_EQ(a.combinations.size(), b.combinations.size());
  for (size_t c = 0; c < b.combinations.size(); ++c) {
    EXPECT_EQ(a.combinations[c].terms, b.combinations[c].terms);
    EXPECT_EQ(a.combinations[c].value, b.combinations[c].value);
  }
  EXPECT_LT((a.estimable_covariance - b.estimable_covariance).norm(), 1e-15 * b.estimable_covariance.norm());
  EXPECT_EQ(a.weak, b.weak);
  EXPECT_EQ(a.noise_trusted, b.noise_trusted);
  // The compensated model is nominal + errors with the identified mounts.
  const Head comp = CompensatedModel(back.head, a);
  EXPECT_NEAR(comp.links()[1].nominal.r, head.links()[1].nominal.r + a.link_errors[4 + kR], 1e-12);
}

TEST(AsBuilt, QuantileAndVerdicts) {
  EXPECT_NEAR(TwoSidedNormalQuantile(0.95), 1.959963984540054, 1e-9);
  EXPECT_NEAR(TwoSidedNormalQuantile(0.6826894921370859), 1.0, 1e-9);
  // χ² quantiles from tables: χ²_1(0.95) = 1.96², χ²_2(0.95) = 5.9915, χ²_7(0.95) = 14.067.
  EXPECT_NEAR(ChiQuantile(1, 0.95), 1.959964, 1e-5);
  EXPECT_NEAR(ChiQuantile(2, 0.95), std::sqrt(5.991465), 1e-5);
  EXPECT_NEAR(ChiQuantile(7, 0.95), std::sqrt(14.06714), 1e-5);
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

// A hand-made block on TRICLOPS' plan 1: part "tilt" holds links 2L, 2R. dθ[2L] and dα[2L] are
// not measured on their own, only x = dθ[2L] − dα[2L] is, with σ = 0.01°.
io::AsBuiltBlock CombinationBlock(const Head& head, double combination_deg, double sigma_deg) {
  io::AsBuiltBlock b;
  b.link_errors = Eigen::VectorXd::Zero(head.num_errors());
  b.link_error_sigma = Eigen::VectorXd::Constant(head.num_errors(), 1e-5);
  b.determined.assign(head.num_errors(), true);
  const int t = 4 * head.FindLink("2L") + kTheta, a = 4 * head.FindLink("2L") + kAlpha;
  b.determined[t] = b.determined[a] = false;
  b.link_error_sigma[t] = b.link_error_sigma[a] = NAN;
  b.combinations.push_back({{{t, 1.0}, {a, -1.0}}, DegToRad(combination_deg), DegToRad(sigma_deg)});
  const int m = head.num_errors() - 2 + 1;
  b.estimable_covariance = Eigen::MatrixXd::Identity(m, m) * 1e-10;
  b.estimable_covariance(m - 1, m - 1) = std::pow(DegToRad(sigma_deg), 2);
  return b;
}

// FAIL through a combination: no in-tolerance (|dθ|, |dα| ≤ 0.8°) pair has dθ − dα = 2°, although
// neither is measured; 1.5° with σ 0.01° is inside the box (|dθ − dα| ≤ 1.6°): UNDETERMINED.
TEST(AsBuilt, CheckFailsThroughAnEstimableCombination) {
  const Head& head = TriclopsFile().head;
  const auto plans = io::LoadPlanFile("datasets/plans/triclops-table1.yaml", head);
  const CheckReport bad = CheckAsBuilt(head, CombinationBlock(head, 2.0, 0.01), *plans.Find("1"), 0.95);
  EXPECT_EQ(bad.parts[1].name, "tilt");
  EXPECT_EQ(bad.parts[1].verdict, Verdict::kFail) << bad.parts[1].reason;
  EXPECT_NE(bad.parts[1].reason.find("dtheta[2L]"), std::string::npos) << bad.parts[1].reason;
  // (2° − 1.6°)/0.01° = 40 in Mahalanobis units, far beyond sqrt(chi2_m).
  EXPECT_NEAR(bad.parts[1].distance, 40, 0.1);
  const CheckReport open = CheckAsBuilt(head, CombinationBlock(head, 1.5, 0.01), *plans.Find("1"), 0.95);
  EXPECT_EQ(open.parts[1].verdict, Verdict::kUndetermined) << open.parts[1].reason;
  EXPECT_NE(open.parts[1].reason.find("not measured on its own"), std::string::npos);
  EXPECT_FALSE(open.any_fail);
  // Near the edge the χ² threshold, not the 1-D one, decides: 1.6° + 2.2σ fails in 1-D (k = 1.96)
  // but not against sqrt(chi2_m) with m the number of functionals tested (> 1).
  const CheckReport edge = CheckAsBuilt(head, CombinationBlock(head, 1.622, 0.01), *plans.Find("1"), 0.95);
  EXPECT_GT(edge.parts[1].k_fail, 1.96);
  EXPECT_EQ(edge.parts[1].verdict, Verdict::kUndetermined);
  // An untrusted noise model gives no PASS or FAIL at all.
  io::AsBuiltBlock untrusted = CombinationBlock(head, 2.0, 0.01);
  untrusted.noise_trusted = false;
  const CheckReport none = CheckAsBuilt(head, untrusted, *plans.Find("1"), 0.95);
  for (const PartVerdict& p : none.parts) EXPECT_EQ(p.verdict, Verdict::kUndetermined) << p.name;
  EXPECT_FALSE(none.any_fail);
}

// A combination across two parts: dθ[1] (pan) + dθ[2L] (tilt) = 2° with both tolerances 0.8°
// proves one of them out of tolerance; neither part can be failed alone.
TEST(AsBuilt, CheckFailsTheHeadThroughACombinationAcrossParts) {
  const Head& head = TriclopsFile().head;
  const auto plans = io::LoadPlanFile("datasets/plans/triclops-table1.yaml", head);
  io::AsBuiltBlock b = CombinationBlock(head, 0, 0.01);
  const int p = 4 * head.FindLink("1") + kTheta, t = 4 * head.FindLink("2L") + kTheta, a = 4 * head.FindLink("2L") + kAlpha;
  b.determined.assign(head.num_errors(), true);
  b.link_error_sigma = Eigen::VectorXd::Constant(head.num_errors(), 1e-5);
  b.determined[p] = b.determined[t] = false;
  b.link_error_sigma[p] = b.link_error_sigma[t] = NAN;
  (void)a;
  b.combinations = {{{{p, 1.0}, {t, 1.0}}, DegToRad(2.0), DegToRad(0.01)}};
  const CheckReport rep = CheckAsBuilt(head, b, *plans.Find("1"), 0.95);
  EXPECT_EQ(rep.parts[0].verdict, Verdict::kUndetermined) << rep.parts[0].reason;
  EXPECT_EQ(rep.parts[1].verdict, Verdict::kUndetermined) << rep.parts[1].reason;
  EXPECT_EQ(rep.head.verdict, Verdict::kFail) << rep.head.reason;
  EXPECT_NE(rep.head.reason.find("at least one of pan, tilt"), std::string::npos) << rep.head.reason;
  EXPECT_TRUE(rep.any_fail);
  EXPECT_NE(rep.Format(head, TriclopsFile().units).find("head: FAIL"), std::string::npos);
  // JSON: nlohmann, any name round-trips.
  const nlohmann::json j = nlohmann::json::parse(rep.Json(head));
  EXPECT_EQ(j["head"]["verdict"], "FAIL");
  EXPECT_EQ(j["parts"]["tilt"], "UNDETERMINED");
}

TEST(AsBuilt, CovarianceMustBeSymmetricAndPositiveSemiDefinite) {
  const Head& head = TriclopsFile().head;
  io::AsBuiltBlock b = CombinationBlock(head, 1.0, 0.01);
  const std::string good = io::FormatAsBuiltHeadFile(ReadText("datasets/heads/triclops.yaml"), head, TriclopsFile().units, b);
  EXPECT_NO_THROW(io::ParseHeadFile(io::YamlNode::LoadString(good, "good.yaml")));
  // Each broken block is refused on load with the reason.
  auto refused = [&](const io::AsBuiltBlock& broken, const std::string& why) {
    const std::string text = io::FormatAsBuiltHeadFile(ReadText("datasets/heads/triclops.yaml"), head, TriclopsFile().units, broken);
    try {
      io::ParseHeadFile(io::YamlNode::LoadString(text, "broken.yaml"));
      ADD_FAILURE() << "accepted, expected: " << why;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  };
  io::AsBuiltBlock asym = b;
  asym.estimable_covariance(0, 1) = 1e-10;
  refused(asym, "not symmetric");
  io::AsBuiltBlock neg = b;
  neg.estimable_covariance(0, 0) = -1e-6;
  refused(neg, "not positive semi-definite");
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
  const std::string dir = avs::testing::UniqueTempDir("identify-command");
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
  std::filesystem::remove_all(dir);
}

// A held-out split of a capture with two targets keeps them: its observations still index them.
TEST(IdentifyInput, SelectFramesKeepsTheCapturesTargets) {
  CaptureData d;
  d.frame_joints = {Eigen::VectorXd::Zero(2), Eigen::VectorXd::Ones(2)};
  d.frame_ids = {"a", "b"};
  TargetMount wall, floor;
  wall.name = "wall", floor.name = "floor";
  d.targets = {wall, floor};
  CornerObservation o;
  o.frame = 1, o.target = 1;
  d.observations = {o};
  const CaptureData s = SelectFrames(d, {1});
  ASSERT_EQ(s.Targets().size(), 2u);
  EXPECT_EQ(s.Targets()[1].name, "floor");
  ASSERT_EQ(s.observations.size(), 1u);
  EXPECT_EQ(s.observations[0].frame, 0);
  EXPECT_EQ(s.observations[0].target, 1);
}

}  // namespace
}  // namespace avs
