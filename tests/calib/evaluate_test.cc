// Held-out validation (calib/evaluate.h) on synthetic TRICLOPS captures: the identified head,
// written to an as-built file and read back, predicts frames it was not fitted to as well as the
// true head does (target pose refitted for both); the nominal head does not. And the target
// pose and intrinsics the file carries (calib/as_built_io.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <numeric>
#include <random>
#include <sstream>

#include "calib/as_built.h"
#include "calib/as_built_io.h"
#include "calib/evaluate.h"
#include "calib/identify_input.h"
#include "identify_synthetic.h"
#include "model/units.h"
#include "random_capture.h"
#include "random_head.h"
#include "model/io/head_writer.h"

namespace avs {
namespace {

const io::HeadFile& Triclops() {
  static const io::HeadFile file = io::LoadHeadFile("datasets/heads/triclops.yaml");
  return file;
}

std::string TriclopsText() {
  std::ifstream in("datasets/heads/triclops.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

calib::GroundTruth TruthOf(const testing::SyntheticCapture& s) {
  calib::GroundTruth t;
  t.link_errors = s.link_errors;
  t.link_from_camera = s.link_from_camera;
  t.base_from_targets = {s.base_from_target};
  return t;
}

// The as-built file `avs identify` writes, parsed back: the path every command takes.
io::HeadFile AsBuiltFile(const IdentificationResult& r) {
  io::AsBuiltBlock b = MakeAsBuiltBlock(r, "evaluate_test");
  AddTargetAndIntrinsics(r, &b);
  const io::HeadFile& hf = Triclops();
  io::HeadFile out = io::ParseHeadFile(io::YamlNode::LoadString(
      io::FormatAsBuiltHeadFile(TriclopsText(), hf.head, hf.units, b), "as-built.yaml"));
  return out;
}

const ModelEvaluation& Find(const HeldOutEvaluation& e, const std::string& name) {
  for (const ModelEvaluation& m : e.models)
    if (m.name == name) return m;
  throw std::runtime_error("no model " + name);
}

// Noise-free corners of the true head: the true model reproduces them exactly, finds the true
// target pose, and triangulates every corner onto the board.
TEST(Evaluate, TrueModelOnExactCornersIsExact) {
  testing::SyntheticOptions o;
  o.frames = 8;
  o.noise = 0;
  o.seed = 11;
  const testing::SyntheticCapture s = MakeSyntheticCapture(Triclops().head, o);
  const auto models = ModelsForEvaluation(Triclops(), Triclops().head, s.data.intrinsics, TruthOf(s));
  ASSERT_EQ(models.size(), 2u);  // nominal and true (the file has no as_built block)
  const ModelEvaluation e = EvaluateModel(s.data, models[1], EvaluateOptions{});
  EXPECT_TRUE(e.converged);
  EXPECT_LT(e.rms, 1e-6);
  EXPECT_LT((e.base_from_target.matrix() - s.base_from_target.matrix()).norm(), 1e-6);
  EXPECT_GT(e.triangulation.corners, 100);
  EXPECT_LT(e.triangulation.max, 1e-6);
  ASSERT_EQ(e.per_frame.size(), 8u);
  for (const RmsLine& l : e.per_frame) EXPECT_LT(l.rms, 1e-6);
  const ModelEvaluation n = EvaluateModel(s.data, models[0], EvaluateOptions{});
  EXPECT_GT(n.rms, 1.0);  // plan-1 sized errors move corners by pixels
}

// Issue 9: over several splits, held-out RMS of the identified head ≤ 1.1× the true head's.
TEST(Evaluate, HeldOutIdentifiedHeadPredictsLikeTheTruth) {
  testing::SyntheticOptions o;
  o.frames = 48;
  o.seed = 21;
  const testing::SyntheticCapture s = MakeSyntheticCapture(Triclops().head, o);
  std::vector<int> order(s.data.num_frames());
  std::iota(order.begin(), order.end(), 0);
  for (int split = 0; split < 3; ++split) {
    std::mt19937_64 rng(100 + split);
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<int> fit(order.begin(), order.begin() + 24), test(order.begin() + 24, order.end());
    const CaptureData train = SelectFrames(s.data, fit), held = SelectFrames(s.data, test);
    const IdentificationResult r = IdentifyHead(train, IdentifyOptions{});
    ASSERT_TRUE(r.converged) << r.message;
    const io::HeadFile ab = AsBuiltFile(r);
    ASSERT_TRUE(ab.as_built && ab.as_built->target);
    const HeldOutEvaluation e =
        EvaluateModels(held, ModelsForEvaluation(ab, Triclops().head, held.intrinsics, TruthOf(s)), EvaluateOptions{});
    ASSERT_EQ(e.models.size(), 3u);
    const ModelEvaluation &nominal = Find(e, "nominal"), &built = Find(e, "as-built"), &truth = Find(e, "true");
    SCOPED_TRACE("split " + std::to_string(split));
    EXPECT_TRUE(built.converged && truth.converged && nominal.converged);
    EXPECT_LE(built.rms, 1.1 * truth.rms) << e.Format();
    EXPECT_GT(nominal.rms, 5 * truth.rms);
    EXPECT_NEAR(truth.rms, o.noise, 0.05);  // the true head's residual is the pixel noise
    for (size_t c = 0; c < built.per_camera.size(); ++c) EXPECT_LE(built.per_camera[c].rms, 1.1 * truth.per_camera[c].rms);
    EXPECT_LE(built.triangulation.rms, 1.5 * truth.triangulation.rms);
    EXPECT_GT(nominal.triangulation.rms, 2 * truth.triangulation.rms);
    std::printf("split %d: held-out RMS px nominal %.3f, as-built %.3f, true %.3f; triangulation RMS mm %.3f %.3f %.3f\n",
                split, nominal.rms, built.rms, truth.rms, nominal.triangulation.rms, built.triangulation.rms,
                truth.triangulation.rms);
    // The report and the JSON name every model.
    const std::string text = e.Format(), json = e.Json();
    for (const char* name : {"nominal", "as-built", "true"}) {
      EXPECT_NE(text.find(name), std::string::npos);
      EXPECT_NE(json.find(name), std::string::npos);
    }
  }
}

// The same on heads unlike TRICLOPS (tests/model/random_head.h: skew axes with a fixed offset
// link, a prismatic slide with cameras on two links, a parallel rig), their head files written by
// the head writer: on held-out frames the identified head predicts the corners as well as the
// true head (RMS within 10 %; both at the noise) and triangulates them onto the board
// within 1.5x the true head's error; the nominal head does neither.
TEST(Evaluate, HeldOutOnRandomHeads) {
  const io::FileUnits mm_deg{*ParseLengthUnit("mm"), *ParseAngleUnit("deg")};
  for (testing::HeadFamily family : testing::kHeadFamilies) {
    SCOPED_TRACE(testing::HeadFamilyName(family));
    std::mt19937_64 rng(41);
    const Head head = testing::RandomCameraHead(family, &rng, 1000);
    testing::RandomCaptureOptions o;
    o.frames = 30;
    o.held_out_frames = 20;
    o.seed = 5;
    const testing::RandomCapture cap = testing::MakeRandomCapture(head, testing::RandomErrors(head, &rng, DegToRad(0.5), 1.0), o);
    IdentifyOptions io;
    io.joint_noise = testing::EncoderSigma(head, o);
    const IdentificationResult r = IdentifyHead(cap.data, io);
    ASSERT_TRUE(r.converged) << r.message;
    io::AsBuiltBlock b = MakeAsBuiltBlock(r, "evaluate_test");
    AddTargetAndIntrinsics(r, &b);
    const std::string text = io::FormatHeadFile(head, mm_deg, "random head", "evaluate_test");
    const io::HeadFile ab = io::ParseHeadFile(io::YamlNode::LoadString(io::FormatAsBuiltHeadFile(text, head, mm_deg, b), "as-built.yaml"));
    ASSERT_TRUE(ab.as_built);
    calib::GroundTruth truth;
    truth.link_errors = cap.link_errors;
    truth.link_from_camera = cap.link_from_camera;
    truth.base_from_targets = {cap.base_from_target};
    const HeldOutEvaluation e =
        EvaluateModels(cap.held_out, ModelsForEvaluation(ab, head, cap.held_out.intrinsics, truth), EvaluateOptions{});
    ASSERT_EQ(e.models.size(), 3u);
    const ModelEvaluation &nominal = Find(e, "nominal"), &built = Find(e, "as-built"), &true_head = Find(e, "true");
    EXPECT_TRUE(built.converged && true_head.converged && nominal.converged);
    EXPECT_LE(built.rms, 1.1 * true_head.rms) << e.Format();
    // The true head's residual is the noise: 0.3 px of pixel noise and the encoders' 0.02° (about
    // 0.3 px at 1 m and 800 px focal length), about 0.42 px together.
    EXPECT_GT(true_head.rms, o.pixel_noise);
    EXPECT_LT(true_head.rms, 0.5);
    EXPECT_GT(nominal.rms, 3 * true_head.rms) << e.Format();
    ASSERT_GT(built.triangulation.corners, 100);
    EXPECT_LE(built.triangulation.rms, 1.5 * true_head.triangulation.rms) << e.Format();
    EXPECT_GT(nominal.triangulation.rms, 1.5 * true_head.triangulation.rms) << e.Format();  // measured 1.9-17x
    std::printf("%s: held-out RMS px nominal %.3f, as-built %.3f, true %.3f; triangulation RMS mm %.3f %.3f %.3f\n",
                testing::HeadFamilyName(family), nominal.rms, built.rms, true_head.rms, nominal.triangulation.rms,
                built.triangulation.rms, true_head.triangulation.rms);
  }
}

// The as-built file carries the identified target pose and the intrinsics, with σ where estimated.
TEST(Evaluate, AsBuiltFileCarriesTargetAndIntrinsics) {
  testing::SyntheticOptions o;
  o.frames = 30;
  o.seed = 5;
  const testing::SyntheticCapture s = MakeSyntheticCapture(Triclops().head, o);
  for (bool estimate : {false, true}) {
    IdentifyOptions opt;
    opt.estimate_intrinsics = estimate;
    const IdentificationResult r = IdentifyHead(s.data, opt);
    ASSERT_TRUE(r.converged);
    const io::HeadFile ab = AsBuiltFile(r);
    const io::AsBuiltBlock& b = *ab.as_built;
    ASSERT_TRUE(b.target);
    EXPECT_LT((b.target->base_from_target.matrix() - r.base_from_target.matrix()).norm(), 1e-9);
    // A target σ is written exactly where the identification measured that parameter on its own
    // (on TRICLOPS none is: the target trades with the first link's dtheta and dd).
    for (int i = 0; i < 6; ++i) {
      const double s_r = r.sigma[r.layout.TargetOffset() + i];
      EXPECT_EQ(std::isfinite(b.target->sigma[i]), std::isfinite(s_r)) << i;
      if (std::isfinite(s_r)) {
        EXPECT_DOUBLE_EQ(b.target->sigma[i], s_r) << i;
      }
    }
    ASSERT_EQ(b.intrinsics.size(), 2u);
    for (int c = 0; c < 2; ++c) {
      EXPECT_EQ(b.intrinsics[c].estimated, estimate);
      EXPECT_EQ(b.intrinsics[c].width, 640);
      const CameraIntrinsics k = ToCameraIntrinsics(b.intrinsics[c]);
      EXPECT_NEAR(k.fx, r.intrinsics[c].fx, 1e-9);
      EXPECT_NEAR(k.k1, r.intrinsics[c].k1, 1e-12);
      for (int i = 0; i < kIntrinsicsSize && !estimate; ++i) {
        EXPECT_FALSE(std::isfinite(b.intrinsics[c].sigma[i]));
      }
      if (estimate) {
        EXPECT_TRUE(std::isfinite(b.intrinsics[c].sigma[0]));  // fx is measured
      }
    }
    // Evaluate uses the file's intrinsics exactly where they were estimated.
    std::vector<CameraIntrinsics> dataset = s.data.intrinsics;
    dataset[0].fx += 10;
    std::vector<bool> own;
    const auto used = IntrinsicsForModel(b, dataset, &own);
    EXPECT_EQ(own[0], estimate);
    EXPECT_NEAR(used[0].fx, estimate ? r.intrinsics[0].fx : dataset[0].fx, 1e-9);
  }
}

TEST(Evaluate, HeadOfAnotherStructureIsRefused) {
  const io::HeadFile& hf = Triclops();
  std::vector<Joint> joints = hf.head.joints();
  joints[0].name = "yaw";
  const Head other("other", joints, hf.head.links(), hf.head.cameras());
  testing::SyntheticOptions o;
  o.frames = 4;
  const testing::SyntheticCapture s = MakeSyntheticCapture(hf.head, o);
  try {
    ModelsForEvaluation(hf, other, s.data.intrinsics, std::nullopt);
    ADD_FAILURE() << "accepted a head with other joints";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("joints"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace avs
