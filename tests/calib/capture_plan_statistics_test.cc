// Issue 14's evidence for the capture planner (calib/capture_plan.h), label slow:
//   Honesty       planned captures simulated and identified over many seeds: the spread of each
//                 measured estimate around the truth over the seeds, divided by the planner's σ
//                 (predicted at the NOMINAL head, before anything is "built"), lies in 0.8-1.25.
//                 Corner-level simulation (tests/calib/random_capture.h's ExactPixel through the
//                 true kinematics, Gaussian pixel and encoder noise), plus a few full
//                 render + detect runs on TRICLOPS (`avs simulate`'s renderer and detector).
//   PlanningPays  planned N frames against the best of 20 random N-subsets of the candidates and
//                 a regular grid of N positions, max σ/tol, N = 12, 24, 45, on TRICLOPS and two
//                 random heads (the table of docs/capture-planning.md; AVS_PLAN_TABLE=1 prints it).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "calib/capture_plan.h"
#include "calib/identify.h"
#include "calib/identify_input.h"
#include "calib/simulate.h"
#include "model/io/head_file.h"
#include "model/io/plan_file.h"
#include "model/kinematics.h"
#include "model/units.h"
#include "random_capture.h"
#include "random_head.h"
#include "temp_dir.h"

namespace avs {
namespace {

struct Scenario {
  std::string name;
  Head head;
  calib::PlanScene scene;
  Eigen::VectorXd tolerance;  // per link error
  std::vector<Eigen::VectorXd> candidates;
  std::string sim_config;     // TRICLOPS only: the placement file
  int max_kept = 0;           // candidates kept (0: all the cameras see)
};

Scenario TriclopsScenario() {
  static const calib::SimulationConfig cfg = calib::LoadSimulationConfig("datasets/triclops-sim/simulation.yaml");
  Scenario s{"TRICLOPS", cfg.head->head, {}, {}, {}, {}, 0};
  s.sim_config = cfg.path;
  s.scene = calib::SceneFromSimulation(cfg);
  const io::PlanFile plans = io::LoadPlanFile("datasets/plans/triclops-table1.yaml", s.head);
  s.tolerance = plans.Find("1")->ToleranceVector(s.head);
  s.candidates = calib::RandomCandidates(s.head, 200000, 1);  // about 2 % are seen: keep the first 2000
  s.max_kept = 2000;
  return s;
}

// A random camera head (tests/model/random_head.h) with random_capture.h's board where its
// cameras look; tolerances 0.1° and 0.5 mm on every link error.
Scenario RandomScenario(testing::HeadFamily family, uint64_t seed) {
  std::mt19937_64 rng(seed);
  Scenario s{testing::HeadFamilyName(family), testing::RandomCameraHead(family, &rng), {}, {}, {}, {}, 0};
  testing::RandomCaptureOptions o;
  o.frames = 1;
  o.seed = seed;
  const testing::RandomCapture rc = testing::MakeRandomCapture(s.head, Eigen::VectorXd::Zero(s.head.num_errors()), o);
  calib::Target t;
  t.rows = o.tag_rows, t.cols = o.tag_cols;
  t.tag_size_mm = rc.board[0].corners[1].x() - rc.board[0].corners[0].x();
  t.spacing_mm = rc.board[1].corners[0].x() - rc.board[0].corners[1].x();
  s.scene.target = t;
  s.scene.base_from_target = rc.base_from_target;
  s.scene.intrinsics = rc.intrinsics;
  s.scene.visibility.min_tag_px = 10;
  s.scene.min_tags = 4;
  s.scene.name = s.name;
  s.tolerance.resize(s.head.num_errors());
  for (int i = 0; i < s.head.num_errors(); ++i) s.tolerance[i] = DhIsAngular(i % 4) ? DegToRad(0.1) : 0.5;
  std::vector<int> levels(s.head.num_joints(), 7);
  s.candidates = calib::GridCandidates(s.head, levels);
  return s;
}

calib::PlanNoise Noise(const Head& head, double pixel) {
  calib::PlanNoise n;
  n.pixel_sigma = pixel;
  n.joint_sigma.resize(head.num_joints());
  for (int j = 0; j < head.num_joints(); ++j)
    n.joint_sigma[j] = head.joints()[j].type == JointType::kRevolute ? DegToRad(0.01) : 0.01;
  return n;
}

// ---------------------------------------------------------------------------------------------
// Honesty, corner level.

struct Spread {
  std::vector<double> ratio;  // per measured target error: RMS(x̂ − x) / σ_predicted
  double rms_z = 0;
  int values = 0;
};

Spread CornerLevelSpread(Scenario& sc, int frames, int seeds, double pixel) {
  sc.scene.head = &sc.head;
  const Head& head = sc.head;
  const calib::PlanNoise noise = Noise(head, pixel);
  const calib::CandidateInformation info = calib::EvaluateCandidates(sc.scene, sc.candidates, noise, false, {}, {}, sc.max_kept);
  calib::PlanOptions po;
  po.joint_noise_given = true;
  const calib::Reach reach = calib::AnalyseReach(info, sc.tolerance, po);
  const calib::Selection sel = calib::SelectFrames(info, sc.tolerance, reach.targets, frames, po);
  const calib::CapturePrediction pred = calib::PredictCapture(info, sel.chosen, head, nullptr, po);
  // The planned corners: which (frame, camera, tag, corner) the nominal head shows.
  std::vector<Eigen::VectorXd> planned;
  for (int f : sel.chosen) planned.push_back(info.joints[f]);
  std::vector<int> kept;
  const CaptureData shown = calib::PredictedObservations(sc.scene, planned, calib::NominalPoint(sc.scene, false), false, &kept);
  EXPECT_EQ(kept.size(), planned.size());

  // One as-built head (errors within ±tol, mounts 1 mm / 0.5° off); the noise varies by seed.
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::VectorXd truth(head.num_errors());
  for (int i = 0; i < head.num_errors(); ++i) truth[i] = sc.tolerance[i] * u(rng);
  std::vector<Eigen::Isometry3d> mounts;
  for (const Camera& c : head.cameras()) {
    Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
    d.linear() = Eigen::AngleAxisd(DegToRad(0.5) * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
    d.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
    mounts.push_back(c.link_from_camera * d);
  }
  std::vector<Eigen::Vector2d> exact(shown.observations.size());
  KinematicsData kin(head);
  for (size_t i = 0; i < shown.observations.size(); ++i) {
    const CornerObservation& o = shown.observations[i];
    ForwardKinematics(head, planned[o.frame], &truth, &kin);
    EXPECT_TRUE(testing::ExactPixel(kin.base_from_link[head.cameras()[o.camera].link], mounts[o.camera],
                                    sc.scene.base_from_target, sc.scene.intrinsics[o.camera], o.target_point, &exact[i]));
  }
  std::vector<double> sum2(head.num_errors(), 0);
  int runs = 0;
  for (int seed = 0; seed < seeds; ++seed) {
    std::mt19937_64 r(1000 + seed);
    std::normal_distribution<double> g(0, 1);
    CaptureData d = shown;
    for (size_t i = 0; i < d.observations.size(); ++i) d.observations[i].pixel = exact[i] + pixel * Eigen::Vector2d(g(r), g(r));
    for (size_t f = 0; f < planned.size(); ++f)
      for (int j = 0; j < head.num_joints(); ++j) d.frame_joints[f][j] = planned[f][j] + noise.joint_sigma[j] * g(r);
    IdentifyOptions io;
    io.joint_noise = noise.joint_sigma;
    const IdentificationResult res = IdentifyHead(d, io);
    EXPECT_TRUE(res.converged) << res.message;
    if (!res.converged) continue;
    ++runs;
    for (int i : reach.targets)
      if (pred.errors[i].measured) sum2[i] += std::pow(res.estimate[i] - truth[i], 2);
  }
  Spread s;
  double z2 = 0;
  for (int i : reach.targets) {
    if (!pred.errors[i].measured) continue;
    s.ratio.push_back(std::sqrt(sum2[i] / runs) / pred.errors[i].sigma);
    z2 += sum2[i] / (pred.errors[i].sigma * pred.errors[i].sigma);
    s.values += runs;
  }
  s.rms_z = std::sqrt(z2 / s.values);
  return s;
}

TEST(CapturePlanSlow, HonestyCornerLevel) {
  std::vector<Scenario> scenarios = {TriclopsScenario(), RandomScenario(testing::HeadFamily::kSkewVergence, 31),
                                     RandomScenario(testing::HeadFamily::kSlide, 32)};
  for (Scenario& sc : scenarios) {
    SCOPED_TRACE(sc.name);
    const Spread s = CornerLevelSpread(sc, 24, 60, 0.1);
    ASSERT_FALSE(s.ratio.empty());
    double lo = 1e9, hi = 0;
    for (double r : s.ratio) lo = std::min(lo, r), hi = std::max(hi, r);
    std::printf("honesty %-14s 24 frames, 60 seeds: %zu errors, spread/sigma %.3f-%.3f, RMS z %.3f over %d values\n",
                sc.name.c_str(), s.ratio.size(), lo, hi, s.rms_z, s.values);
    for (double r : s.ratio) {
      EXPECT_GE(r, 0.8);
      EXPECT_LE(r, 1.25);
    }
  }
}

// Full render + detect: `avs simulate`'s renderer on the plan's manifest skeleton, the
// detector, then identify. Few seeds (each renders 2 × 24 images): pooled z of every measured
// error, against σ predicted with the pixel σ the identification estimates (the detector's
// noise is what it is; the planner is told it with --pixel_noise).
TEST(CapturePlanSlow, HonestyRendered) {
  Scenario sc = TriclopsScenario();
  sc.scene.head = &sc.head;
  const int frames = 24, seeds = 3;
  calib::SimulationConfig cfg = calib::LoadSimulationConfig(sc.sim_config);
  const calib::PlanNoise noise = Noise(sc.head, 0.07);
  const calib::CandidateInformation info = calib::EvaluateCandidates(sc.scene, sc.candidates, noise, false, {}, {}, sc.max_kept);
  calib::PlanOptions po;
  po.joint_noise_given = true;
  const calib::Reach reach = calib::AnalyseReach(info, sc.tolerance, po);
  const calib::Selection sel = calib::SelectFrames(info, sc.tolerance, reach.targets, frames, po);
  cfg.joints.clear();
  for (int f : sel.chosen) cfg.joints.push_back(info.joints[f]);
  cfg.frames = frames;
  double z2 = 0;
  int values = 0;
  std::vector<double> pixel;
  for (int seed = 1; seed <= seeds; ++seed) {
    const std::string dir = testing::UniqueTempDir("plan-render");
    const calib::SimulationResult sim = calib::Simulate(cfg, seed, dir, 2);
    const auto input = LoadCaptureForIdentification(dir);
    IdentifyOptions io;
    io.joint_noise = Eigen::VectorXd::Constant(sc.head.num_joints(), cfg.encoder_noise_sigma);
    const IdentificationResult res = IdentifyHead(input->data, io);
    ASSERT_TRUE(res.converged);
    pixel.push_back(res.noise.pixel_sigma);
    // The planner's σ at the pixel σ the detector turned out to have.
    calib::PlanNoise n2 = noise;
    n2.pixel_sigma = res.noise.pixel_sigma;
    const calib::CandidateInformation i2 = calib::EvaluateCandidates(sc.scene, cfg.joints, n2, false);
    std::vector<int> all(i2.size());
    for (int f = 0; f < i2.size(); ++f) all[f] = f;
    const calib::CapturePrediction pred = calib::PredictCapture(i2, all, sc.head, nullptr, po);
    for (int i : reach.targets) {
      if (!pred.errors[i].measured || !res.measured[i]) continue;
      z2 += std::pow((res.estimate[i] - sim.dataset.truth->link_errors[i]) / pred.errors[i].sigma, 2);
      ++values;
    }
    std::filesystem::remove_all(dir);
  }
  const double rms_z = std::sqrt(z2 / values);
  std::printf("honesty TRICLOPS rendered: %d frames, %d seeds, pixel sigma %.3f-%.3f px, RMS z %.3f over %d values\n", frames,
              seeds, *std::min_element(pixel.begin(), pixel.end()), *std::max_element(pixel.begin(), pixel.end()), rms_z, values);
  // 30 values: RMS z has a standard error of about 13 %.
  EXPECT_GT(rms_z, 0.6);
  EXPECT_LT(rms_z, 1.5);
}

// ---------------------------------------------------------------------------------------------
// Planning pays.

TEST(CapturePlanSlow, PlanningPays) {
  std::vector<Scenario> scenarios = {TriclopsScenario(), RandomScenario(testing::HeadFamily::kSkewVergence, 31),
                                     RandomScenario(testing::HeadFamily::kSlide, 32)};
  const bool print = std::getenv("AVS_PLAN_TABLE") != nullptr;
  if (print) std::printf("| head | candidates seen | N | planned | bound | best of 20 random | regular grid | farthest-point | gain | max possible gain | planning s |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (Scenario& sc : scenarios) {
    SCOPED_TRACE(sc.name);
    sc.scene.head = &sc.head;
    const calib::PlanNoise noise = Noise(sc.head, 0.1);
    const calib::CandidateInformation info = calib::EvaluateCandidates(sc.scene, sc.candidates, noise, false, {}, {}, sc.max_kept);
    const calib::PlanOptions po;
    const calib::Reach reach = calib::AnalyseReach(info, sc.tolerance, po);
    ASSERT_FALSE(reach.targets.empty());
    for (int n : {12, 24, 45}) {
      SCOPED_TRACE(n);
      const auto t0 = std::chrono::steady_clock::now();
      const calib::Selection sel = calib::SelectFrames(info, sc.tolerance, reach.targets, n, po);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::mt19937_64 rng(100 + n);
      double best_random = std::numeric_limits<double>::infinity();
      std::vector<int> idx(info.size());
      for (int f = 0; f < info.size(); ++f) idx[f] = f;
      for (int trial = 0; trial < 20; ++trial) {
        std::shuffle(idx.begin(), idx.end(), rng);
        std::vector<int> subset(idx.begin(), idx.begin() + n);
        best_random = std::min(best_random, calib::MaxSigmaRatio(info, subset, sc.tolerance, reach.targets, po));
      }
      const calib::CandidateInformation grid =
          calib::EvaluateCandidates(sc.scene, calib::RegularGridPositions(sc.scene, n), noise, false);
      std::vector<int> all(grid.size());
      for (int f = 0; f < grid.size(); ++f) all[f] = f;
      const double grid_ratio = calib::MaxSigmaRatio(grid, all, sc.tolerance, reach.targets, po);
      const double farthest =
          calib::MaxSigmaRatio(info, calib::FarthestPointSubset(info, sc.head, n), sc.tolerance, reach.targets, po);
      if (print)
        std::printf("| %s | %d of %zu | %d | %.3g | %.3g | %.3g | %.3g | %.3g | %.2f | %.2f | %.2f |\n", sc.name.c_str(),
                    info.size(), sc.candidates.size(), n, sel.achieved, sel.bound, best_random, grid_ratio, farthest,
                    std::min(best_random, grid_ratio) / sel.achieved, std::min(best_random, grid_ratio) / sel.bound, seconds);
      // The plan is within 5 % of what any N of these candidates can do (the relaxation bound),
      // beats both baselines, and is 2× better than them unless the bound proves 2× impossible.
      const double baseline = std::min(best_random, grid_ratio);
      EXPECT_LE(sel.bound, sel.achieved * (1 + 1e-9));
      EXPECT_LE(sel.achieved, 1.05 * sel.bound);
      EXPECT_LT(sel.achieved, baseline);
      EXPECT_TRUE(2 * sel.achieved <= baseline || 2 * sel.bound > baseline)
          << "planned " << sel.achieved << ", bound " << sel.bound << ", baseline " << baseline;
    }
  }
}

}  // namespace
}  // namespace avs
