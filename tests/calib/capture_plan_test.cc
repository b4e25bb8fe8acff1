// The capture planner (calib/capture_plan.h, issue 14): its σ are identify's, its visibility is
// avs simulate's, its selection bound holds against brute force.
#include "calib/capture_plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <random>

#include <nlohmann/json.hpp>

#include "calib/as_built.h"
#include "calib/identify.h"
#include "model/io/head_file.h"
#include "model/io/plan_file.h"
#include "model/kinematics.h"
#include "model/statistics.h"
#include "model/units.h"
#include "random_capture.h"
#include "random_head.h"
#include "temp_dir.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace avs {
namespace {

const Head& Triclops() {
  static const io::HeadFile file = io::LoadHeadFile("datasets/heads/triclops.yaml");
  return file.head;
}

// The identify parameter vector of a random capture's truth (link errors, mount corrections
// nominal⁻¹·true as (t; ω), target correction 0 about the true pose).
Eigen::VectorXd TruthPoint(const Head& head, const testing::RandomCapture& s) {
  const IdentifyLayout layout(head, false);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(layout.size());
  x.head(head.num_errors()) = s.link_errors;
  for (int c = 0; c < head.num_cameras(); ++c) {
    const Eigen::Isometry3d d = head.cameras()[c].link_from_camera.inverse() * s.link_from_camera[c];
    const Eigen::AngleAxisd aa(d.linear());
    x.segment<3>(layout.MountOffset(c)) = d.translation();
    x.segment<3>(layout.MountOffset(c) + 3) = aa.angle() * aa.axis();
  }
  return x;
}

struct Case {
  std::string name;
  Head head;
};

std::vector<Case> Heads() {
  std::vector<Case> out = {{"triclops", Triclops()}};
  std::mt19937_64 rng(14);
  out.push_back({"skew-vergence", testing::RandomCameraHead(testing::HeadFamily::kSkewVergence, &rng)});
  out.push_back({"slide", testing::RandomCameraHead(testing::HeadFamily::kSlide, &rng)});
  return out;
}

// The capture both sigma tests identify: 20 random frames of `head` with 0.3° / 0.3 mm link
// errors; `io` gets the encoder σ the capture was made with.
testing::RandomCapture TwentyFrameCapture(const Head& head, IdentifyOptions* io) {
  std::mt19937_64 rng(3);
  const Eigen::VectorXd errors = testing::RandomErrors(head, &rng, DegToRad(0.3), 0.3);
  testing::RandomCaptureOptions o;
  o.frames = 20;
  o.seed = 5;
  io->joint_noise = testing::EncoderSigma(head, o);
  return testing::MakeRandomCapture(head, errors, o);
}

// The planner's prediction for every frame of `info` (identify given the joint σ), against
// identify's own σ: both agree on what is measured, and each σ within `rel`. Returns it.
calib::CapturePrediction ExpectIdentifysSigma(const calib::CandidateInformation& info, const Head& head,
                                              const IdentificationResult& r, double rel) {
  std::vector<int> all(info.size());
  for (int f = 0; f < info.size(); ++f) all[f] = f;
  calib::PlanOptions po;
  po.joint_noise_given = true;
  calib::CapturePrediction p = calib::PredictCapture(info, all, head, nullptr, po);
  int measured = 0;
  for (int i = 0; i < head.num_errors(); ++i) {
    SCOPED_TRACE(head.ErrorLabel(i));
    EXPECT_EQ(p.errors[i].measured, r.measured[i]);
    if (!p.errors[i].measured || !r.measured[i]) continue;
    ++measured;
    EXPECT_NEAR(p.errors[i].sigma / r.sigma[i], 1.0, rel);
  }
  EXPECT_GT(measured, 0);
  return p;
}

// Step 1 of issue 14: the predicted σ of every measured error is identify's reported σ on a
// simulated capture of the same frames (the planner linearised at the truth, with identify's
// estimated pixel σ and the encoder σ it was given), and both agree on what is measured.
TEST(CapturePlan, PredictedSigmaIsIdentifysSigma) {
  for (const Case& hc : Heads()) {
    SCOPED_TRACE(hc.name);
    const Head& head = hc.head;
    IdentifyOptions io;
    const testing::RandomCapture s = TwentyFrameCapture(head, &io);
    const IdentificationResult r = IdentifyHead(s.data, io);
    ASSERT_TRUE(r.converged) << r.message;

    calib::PlanNoise noise;
    noise.pixel_sigma = r.noise.pixel_sigma;
    noise.joint_sigma = io.joint_noise;
    const calib::CandidateInformation info =
        calib::InformationOfCapture(s.data, s.base_from_target, TruthPoint(head, s), noise, false);
    ASSERT_EQ(info.size(), s.data.num_frames());
    // Linearised at the truth vs at identify's estimate, and the few corners its robust loss
    // drops: a fraction of a percent apart.
    const calib::CapturePrediction p = ExpectIdentifysSigma(info, head, r, 0.02);
    ASSERT_EQ(p.combinations.size(), r.combinations.size());
    for (size_t k = 0; k < p.combinations.size(); ++k)
      EXPECT_NEAR(p.combinations[k].sigma / r.combinations[k].sigma, 1.0, 0.02);
    EXPECT_TRUE(p.trusted);
  }
}

// The same with the intrinsics estimated too, on the same three heads (`avs plan-capture --estimate_intrinsics`, as
// `avs identify --estimate_intrinsics` will solve): σ of the link errors and of every intrinsic
// are identify's, and both agree on what is measured.
TEST(CapturePlan, PredictedSigmaIsIdentifysSigmaWithIntrinsics) {
  for (const Case& hc : Heads()) {
    SCOPED_TRACE(hc.name);
    const Head& head = hc.head;
    IdentifyOptions io;
    const testing::RandomCapture s = TwentyFrameCapture(head, &io);
    io.estimate_intrinsics = true;
    const IdentificationResult r = IdentifyHead(s.data, io);
    ASSERT_TRUE(r.converged) << r.message;
    calib::PlanNoise noise;
    noise.pixel_sigma = r.noise.pixel_sigma;
    noise.joint_sigma = io.joint_noise;
    // Linearised at identify's solution: with the intrinsics free and 20 frames the lengths are
    // weak (σ ≈ 0.6 mm against 0.3 mm errors), and the truth is a noticeably different point.
    const calib::CandidateInformation info =
        calib::InformationOfCapture(s.data, r.start_base_from_target, r.estimate, noise, true);
    const calib::CapturePrediction p = ExpectIdentifysSigma(info, head, r, 0.01);
    // Estimating the intrinsics costs precision: at the same point, no link error is better
    // determined than with the intrinsics held (the intrinsics come last in the layout).
    const calib::CandidateInformation held = calib::InformationOfCapture(
        s.data, r.start_base_from_target, r.estimate.head(IdentifyLayout(head, false).size()), noise, false);
    std::vector<int> all(held.size());
    for (int f = 0; f < held.size(); ++f) all[f] = f;
    calib::PlanOptions po;
    po.joint_noise_given = true;
    const calib::CapturePrediction ph = calib::PredictCapture(held, all, head, nullptr, po);
    for (int i = 0; i < head.num_errors(); ++i)
      if (p.errors[i].measured) {
        EXPECT_GE(p.errors[i].sigma, ph.errors[i].sigma * (1 - 1e-9)) << head.ErrorLabel(i);
      }
  }
}

// The unmeasured errors of TRICLOPS are the last links against their mounts: the planner says
// TRICLOPS's candidates in triclops-sim's scene (20000 random positions, 0.01° encoders).
calib::CandidateInformation TriclopsSimCandidates(const Head& head) {
  const calib::SimulationConfig cfg = calib::LoadSimulationConfig("datasets/triclops-sim/simulation.yaml");
  const calib::PlanScene scene = calib::SceneFromSimulation(cfg);
  calib::PlanNoise noise;
  noise.joint_sigma = Eigen::VectorXd::Constant(head.num_joints(), DegToRad(0.01));
  return calib::EvaluateCandidates(scene, calib::RandomCandidates(head, 20000, 1), noise, false);
}

// so, with identify's words, and no capture of candidates can change it.
TEST(CapturePlan, TriclopsLastLinksNeverDecidable) {
  const Head& head = Triclops();
  const io::PlanFile plans = io::LoadPlanFile("datasets/plans/triclops-table1.yaml", head);
  const TolerancePlan& plan = *plans.Find("1");
  const calib::CandidateInformation info = TriclopsSimCandidates(head);
  ASSERT_GT(info.size(), 50);
  const calib::Reach reach = calib::AnalyseReach(info, plan.ToleranceVector(head), calib::PlanOptions{});
  ASSERT_FALSE(reach.never.empty());
  for (size_t k = 0; k < reach.never.size(); ++k) {
    SCOPED_TRACE(head.ErrorLabel(reach.never[k]));
    const std::string& why = reach.never_why[k];
    EXPECT_TRUE(why.find("mount") != std::string::npos || why.find("target") != std::string::npos) << why;
  }
  // Every error of the last links (3L, 3R) trades with its camera's mount; the base link's
  // dθ and dd with the target pose (the base frame exists only through the target).
  for (const char* link : {"3L", "3R"})
    for (const char* e : {"dtheta", "dd", "dr", "dalpha"}) {
      const std::string label = std::string(e) + "[" + link + "]";
      bool found = false;
      for (size_t k = 0; k < reach.never.size(); ++k)
        if (head.ErrorLabel(reach.never[k]) == label) found = reach.never_why[k].find("mount") != std::string::npos;
      EXPECT_TRUE(found) << label;
    }
  EXPECT_FALSE(reach.targets.empty());
}

// A tolerance of 0 is a tolerance, as in avs check: the planner never plans for it (no capture
// shows an error is exactly 0), lists it as never decidable, and its part is not decidable, even
// for an error every candidate measures well (dθ[2L], a target of plan 1).
TEST(CapturePlan, ToleranceZeroIsNeverDecidable) {
  const Head& head = Triclops();
  const io::PlanFile plans = io::LoadPlanFile("datasets/plans/triclops-table1.yaml", head);
  TolerancePlan plan = *plans.Find("1");
  const calib::CandidateInformation info = TriclopsSimCandidates(head);
  int index = 0;
  while (head.ErrorLabel(index) != "dtheta[2L]") ++index;
  const calib::Reach before = calib::AnalyseReach(info, plan.ToleranceVector(head), calib::PlanOptions{});
  ASSERT_NE(std::find(before.targets.begin(), before.targets.end(), index), before.targets.end());
  std::string part_name;
  for (PlanPart& part : plan.parts)
    for (int link : part.links)
      if (4 * link == index - (index % 4)) part.features[index % 4].tolerance = 0, part_name = part.name;
  ASSERT_FALSE(part_name.empty());
  const calib::Reach reach = calib::AnalyseReach(info, plan.ToleranceVector(head), calib::PlanOptions{});
  EXPECT_EQ(std::find(reach.targets.begin(), reach.targets.end(), index), reach.targets.end());
  const auto it = std::find(reach.never.begin(), reach.never.end(), index);
  ASSERT_NE(it, reach.never.end());
  EXPECT_NE(reach.never_why[it - reach.never.begin()].find("tolerance 0"), std::string::npos);
  std::vector<int> all(info.size());
  std::iota(all.begin(), all.end(), 0);
  const calib::CapturePrediction p = calib::PredictCapture(info, all, head, &plan, calib::PlanOptions{});
  bool seen = false;
  for (const calib::PartPrediction& pp : p.parts)
    if (pp.name == part_name) {
      seen = true;
      EXPECT_FALSE(pp.decidable);
      EXPECT_NE(pp.reason.find("dtheta[2L]: tolerance 0"), std::string::npos) << pp.reason;
    }
  EXPECT_TRUE(seen);
}

// Visibility is avs simulate's rule: every kept candidate shows every camera at least min_tags
// whole tags inside the image (checked here by projecting the corners directly), and the
// candidates dropped show some camera fewer.
TEST(CapturePlan, VisibilityFollowsTheSimulationRule) {
  const calib::SimulationConfig cfg = calib::LoadSimulationConfig("datasets/triclops-sim/simulation.yaml");
  calib::PlanScene scene = calib::SceneFromSimulation(cfg);
  scene.visibility.max_tilt = DegToRad(90);
  scene.visibility.min_tag_px = 0;
  const Head& head = *scene.head;
  const std::vector<Eigen::VectorXd> grid = calib::RandomCandidates(head, 20000, 2);
  std::vector<int> kept;
  const CaptureData d = calib::PredictedObservations(scene, grid, calib::NominalPoint(scene, false), false, &kept);
  KinematicsData kin(head);
  size_t next = 0;
  int corners = 0;
  for (size_t i = 0; i < grid.size(); ++i) {
    ForwardKinematics(head, grid[i], nullptr, &kin);
    int worst = 1 << 30;
    for (int c = 0; c < head.num_cameras(); ++c) {
      const Eigen::Isometry3d cam = (kin.base_from_link[head.cameras()[c].link] * head.cameras()[c].link_from_camera).inverse();
      int whole = 0;
      for (int id : scene.target.TagIds()) {
        bool in = true;
        const auto tag_corners = *calib::TagCorners(scene.target, id);
        for (const Eigen::Vector3d& x : tag_corners) {
          const Eigen::Vector3d p = cam * scene.base_from_target * x;
          const Eigen::Vector2d u = Project(scene.intrinsics[c], p);
          in = in && p.z() > 1 && u.x() >= 1 && u.y() >= 1 && u.x() <= scene.intrinsics[c].width - 2 &&
               u.y() <= scene.intrinsics[c].height - 2;
        }
        whole += in;
      }
      worst = std::min(worst, whole);
      if (next < kept.size() && kept[next] == static_cast<int>(i)) corners += 4 * whole;
    }
    const bool expect = worst >= scene.min_tags;
    const bool got = next < kept.size() && kept[next] == static_cast<int>(i);
    EXPECT_EQ(got, expect) << "candidate " << i;
    if (got) ++next;
  }
  EXPECT_EQ(static_cast<int>(d.observations.size()), corners);
  EXPECT_GT(kept.size(), 10u);
}

// The selection's guarantee on a case small enough for brute force: bound <= the best subset's
// max σ/tol <= achieved, and the achieved is the best or close to it.
TEST(CapturePlan, SelectionBoundHoldsAgainstBruteForce) {
  std::mt19937_64 rng(21);
  const Head head = testing::RandomCameraHead(testing::HeadFamily::kParallelRig, &rng);
  testing::RandomCaptureOptions o;
  o.frames = 12;
  o.seed = 8;
  const testing::RandomCapture s = testing::MakeRandomCapture(head, Eigen::VectorXd::Zero(head.num_errors()), o);
  calib::PlanNoise noise;
  noise.pixel_sigma = 0.3;
  noise.joint_sigma = testing::EncoderSigma(head, o);
  const calib::CandidateInformation info =
      calib::InformationOfCapture(s.data, s.base_from_target, TruthPoint(head, s), noise, false);
  const Eigen::VectorXd tol = Eigen::VectorXd::Constant(head.num_errors(), DegToRad(0.5));
  const calib::PlanOptions po;
  const calib::Reach reach = calib::AnalyseReach(info, tol, po);
  ASSERT_FALSE(reach.targets.empty());
  for (int n : {4, 6}) {
    SCOPED_TRACE(n);
    double best = std::numeric_limits<double>::infinity();
    std::vector<int> pick;
    std::function<void(int)> rec = [&](int from) {
      if (static_cast<int>(pick.size()) == n) {
        best = std::min(best, calib::MaxSigmaRatio(info, pick, tol, reach.targets, po));
        return;
      }
      for (int f = from; f < info.size(); ++f) pick.push_back(f), rec(f + 1), pick.pop_back();
    };
    rec(0);
    const calib::Selection sel = calib::SelectFrames(info, tol, reach.targets, n, po);
    ASSERT_EQ(static_cast<int>(sel.chosen.size()), n);
    EXPECT_LE(sel.bound, best * (1 + 1e-6));
    EXPECT_GE(sel.achieved, best * (1 - 1e-9));
    EXPECT_LE(sel.achieved, 1.10 * best);
    EXPECT_LE(sel.bound, sel.relaxed * (1 + 1e-9));
  }
}

// The joint list: what FormatJointList writes ParseJointList reads back exactly; every mistake
// names the file, line and field.
TEST(CapturePlan, JointListRoundTripAndErrors) {
  const Head& head = Triclops();
  const std::vector<Eigen::VectorXd> q = calib::RandomCandidates(head, 5, 3);
  const std::string text = calib::FormatJointList(head, q, "test\nsecond line");
  const std::vector<Eigen::VectorXd> back = calib::ParseJointList(text, "j.txt", head);
  ASSERT_EQ(back.size(), q.size());
  for (size_t i = 0; i < q.size(); ++i) EXPECT_LE((back[i] - q[i]).cwiseAbs().maxCoeff(), 1e-15) << i;
  // Columns in another order are fine.
  const auto swapped = calib::ParseJointList("frame tilt pan verge_right verge_left\nf 1 2 3 4\n", "j.txt", head);
  EXPECT_NEAR(swapped[0][head.FindJoint("pan")], DegToRad(2), 1e-15);
  EXPECT_NEAR(swapped[0][head.FindJoint("verge_left")], DegToRad(4), 1e-15);
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"f0 1 2 3 4\n", "j.txt:1: expected the header line"},
      {"frame pan tilt verge_left\n", "j.txt:1: joint 'verge_right' has no column"},
      {"frame pan tilt verge_left wrist\n", "j.txt:1: wrist: the head has no joint"},
      {"frame pan tilt verge_left verge_right\nf0 1 2 3\n", "j.txt:2: expected a frame id and 4 joint values"},
      {"frame pan tilt verge_left verge_right\n# c\nf0 1 2 x 4\n", "j.txt:3: verge_left: expected a number"},
      {"frame pan tilt verge_left verge_right\nf0 1 200 3 4\n", "j.txt:2: tilt: outside the joint's limits"},
      {"frame pan tilt verge_left verge_right\n", "no joint positions listed"},
  };
  for (const auto& [t, want] : bad) {
    try {
      calib::ParseJointList(t, "j.txt", head);
      ADD_FAILURE() << "accepted: " << t;
    } catch (const io::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
    }
  }
}

// The manifest skeleton is a simulation file avs simulate loads as it stands, with the planned
// joints exactly; a joints list that disagrees with `frames` is an error naming the field.
TEST(CapturePlan, SkeletonLoadsAsASimulationFile) {
  const calib::SimulationConfig cfg = calib::LoadSimulationConfig("datasets/triclops-sim/simulation.yaml");
  const std::vector<Eigen::VectorXd> q = calib::RandomCandidates(cfg.head->head, 3, 9);
  const std::string dir = testing::UniqueTempDir("skeleton");
  const std::string text = calib::FormatSimulationSkeleton(cfg, cfg.head_path, cfg.plan_path, "1", q, DegToRad(0.01), dir,
                                                           "a \"quoted\" description");
  {
    std::ofstream(dir + "/simulation.yaml") << text;
  }
  const calib::SimulationConfig back = calib::LoadSimulationConfig(dir + "/simulation.yaml");
  ASSERT_EQ(back.joints.size(), q.size());
  EXPECT_EQ(back.frames, 3);
  for (size_t i = 0; i < q.size(); ++i) EXPECT_LE((back.joints[i] - q[i]).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(back.encoder_noise_sigma, DegToRad(0.01), 1e-15);
  EXPECT_LE((back.base_from_target.matrix() - cfg.base_from_target.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(back.description, "a \"quoted\" description");
  std::string wrong = text;
  wrong.replace(wrong.find("frames: 3"), 9, "frames: 4");
  std::ofstream(dir + "/wrong.yaml") << wrong;
  try {
    calib::LoadSimulationConfig(dir + "/wrong.yaml");
    ADD_FAILURE() << "accepted a joints list of the wrong length";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("frames is 4 but 3 joint positions are listed"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

// `--estimate_intrinsics` plans for an identification that estimates the intrinsics: the command
// says so and records it, and the lengths need more frames (dd[2L]'s σ/tol grows).
TEST(CapturePlan, CommandPlansForEstimatedIntrinsics) {
  const std::string dir = testing::UniqueTempDir("plan-intr");
  const std::string base = std::string(AVS_BINARY) +
                           " plan-capture --progress=never --head=datasets/heads/triclops.yaml "
                           "--plans=datasets/plans/triclops-table1.yaml --plan=1 --frames=24 --smallest=false "
                           "--candidates=random:3000 --target=datasets/triclops-sim/simulation.yaml ";
  double dd2l[2] = {0, 0};
  for (int e = 0; e < 2; ++e) {
    const std::string json = dir + "/p" + std::to_string(e) + ".json", out = dir + "/out.txt";
    const int rc = std::system((base + "--estimate_intrinsics=" + (e ? "true" : "false") + " --json=" + json + " > " +
                                out + " 2>&1").c_str());
    std::stringstream text;
    text << std::ifstream(out).rdbuf();
    ASSERT_EQ(WEXITSTATUS(rc), 0) << text.str();
    EXPECT_NE(text.str().find(e ? "intrinsics: estimated by identify" : "intrinsics: held"), std::string::npos) << text.str();
    std::stringstream js;
    js << std::ifstream(json).rdbuf();
    const nlohmann::json j = nlohmann::json::parse(js.str());
    EXPECT_EQ(j["estimate_intrinsics"].get<bool>(), e == 1);
    for (const auto& err : j["errors"])
      if (err["error"] == "dd[2L]") dd2l[e] = err["sigma_over_tol"].get<double>();
  }
  EXPECT_GT(dd2l[0], 0);
  EXPECT_GT(dd2l[1], 1.5 * dd2l[0]);
  std::filesystem::remove_all(dir);
}

// The command: missing or bad flags exit 2 with a message that says what is expected.
TEST(CapturePlan, CommandRejectsBadInput) {
  const std::string dir = testing::UniqueTempDir("plan-cmd");
  const std::string base = std::string(AVS_BINARY) +
                           " plan-capture --progress=never --head=datasets/heads/triclops.yaml "
                           "--plans=datasets/plans/triclops-table1.yaml --plan=1 ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--frames=12", "--target is required"},
      {"--target=datasets/triclops-sim/simulation.yaml --frames=-1", "--frames: expected"},
      {"--target=datasets/triclops-sim/simulation.yaml --frames=12 --candidates=pan=3", "no levels for joint 'tilt'"},
      {"--target=datasets/triclops-sim/simulation.yaml --frames=12 --candidates=random:x", "expected a whole number"},
      {"--target=datasets/triclops-sim/simulation.yaml --frames=12 --encoder_noise=-1", "--encoder_noise: expected a positive number"},
      {"--target=datasets/targets/triclops-6x8.yaml --frames=12", "triclops-6x8.yaml"},
  };
  for (const auto& [args, want] : cases) {
    const std::string out = dir + "/out.txt";
    const int rc = std::system((base + args + " > " + out + " 2>&1").c_str());
    std::stringstream text;
    text << std::ifstream(out).rdbuf();
    EXPECT_EQ(WEXITSTATUS(rc), 2) << args << "\n" << text.str();
    EXPECT_NE(text.str().find(want), std::string::npos) << args << "\n" << text.str();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace avs
