// Adversarial tests of the identification's trust (the project's first priority: a false PASS
// from `avs check` is the worst bug, a wrong number printed as measured the next). On random heads
// unlike TRICLOPS (tests/model/random_head.h: skew axes, a fixed offset link, a prismatic slide,
// cameras on other links, a parallel rig), simulated captures (random_capture.h) are made hostile
// in one way each, and what the identification prints as measured is compared with the simulated
// truth: z = (x̂ − x*)/σ of every measured link error and combination, and the verdicts of
// CheckAsBuilt on plans whose tolerances are placed AT the truth (|x*|), where an honest σ gives
// PASS with probability Φ(−k) = 2.5 % at γ = 0.95 (docs/identification.md says ≤ 1 − γ).
// Every expected number comes from the simulation, never from the code under test.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "arrangement_synthetic.h"
#include "calib/as_built.h"
#include "pose_simulation.h"
#include "calib/identify.h"
#include "model/statistics.h"
#include "model/units.h"
#include "random_capture.h"
#include "random_head.h"

namespace avs {
namespace {

using testing::HeadFamily;
using testing::RandomCapture;
using testing::RandomCaptureOptions;

constexpr double kConfidence = 0.95;

// Truth: every link error uniform in ±(0.5°, 3 mm), mounts as random_capture draws them.
Eigen::VectorXd DrawTruth(const Head& head, std::mt19937_64* rng, double angle = DegToRad(0.5), double length = 3) {
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::VectorXd x(head.num_errors());
  for (int k = 0; k < x.size(); ++k) x[k] = (DhIsAngular(k % 4) ? angle : length) * u(*rng);
  return x;
}

// What one hostile identification printed, scored against the simulated truth.
struct Score {
  std::vector<double> z;   // measured link errors and link-error combinations
  int boundary_parts = 0;  // parts with one measured error toleranced at |x*| (truth on the boundary)
  int boundary_pass = 0;   // ... of which PASSed
  int refused = 0, untrusted = 0, runs = 0;
  double pixel_sigma_sum = 0;
  std::string first_refusal;

  void Add(const Score& s) {
    z.insert(z.end(), s.z.begin(), s.z.end());
    boundary_parts += s.boundary_parts, boundary_pass += s.boundary_pass;
    refused += s.refused, untrusted += s.untrusted, runs += s.runs, pixel_sigma_sum += s.pixel_sigma_sum;
    if (first_refusal.empty()) first_refusal = s.first_refusal;
  }
  double Rms() const {
    double s = 0;
    for (double v : z) s += v * v;
    return z.empty() ? NAN : std::sqrt(s / z.size());
  }
  double Beyond3() const {
    int n = 0;
    for (double v : z) n += std::abs(v) > 3;
    return z.empty() ? 0 : double(n) / z.size();
  }
  double PassRate() const { return boundary_parts ? double(boundary_pass) / boundary_parts : 0; }
  void Print(const char* name) const {
    std::printf("%-34s runs %3d refused %d untrusted %2d | measured %4zu RMS z %.3f >3: %.1f%% | boundary PASS %d/%d "
                "(%.1f%%) | mean pixel sigma %.3f\n",
                name, runs, refused, untrusted, z.size(), Rms(), 100 * Beyond3(), boundary_pass, boundary_parts,
                100 * PassRate(), runs - refused ? pixel_sigma_sum / (runs - refused) : NAN);
  }
};

// One identification of `data` (a capture of `head` whose truth is `cap`), scored.
Score IdentifyAndScore(const Head& head, const RandomCapture& cap, const CaptureData& data, const IdentifyOptions& opt,
                       const Eigen::VectorXd& truth_errors) {
  Score s;
  s.runs = 1;
  IdentificationResult r;
  try {
    r = IdentifyHead(data, opt);
  } catch (const std::exception& e) {
    s.refused = 1, s.first_refusal = e.what();
    return s;
  }
  const int ne = head.num_errors();
  s.untrusted = !r.noise.trusted;
  s.pixel_sigma_sum = r.noise.pixel_sigma;
  if (std::getenv("AVS_ADV_DEBUG")) {
    std::printf("  joints:");
    for (int j = 0; j < head.num_joints(); ++j) {
      double t = 0;
      for (const Eigen::VectorXd& q : r.joint_offsets) t += q[j] * q[j];
      std::printf(" [T %.2f r %.2f of %zu]", t / std::pow(r.noise.joint_sigma[j], 2), r.noise.joint_redundancy[j],
                  r.joint_offsets.size());
    }
    std::printf(" pixel red %.0f\n", r.noise.pixel_redundancy);
  }
  for (int k = 0; k < ne; ++k)
    if (r.measured[k]) s.z.push_back((r.estimate[k] - truth_errors[k]) / r.sigma[k]);
  for (const EstimableCombination& c : r.combinations) {
    double truth = 0;
    bool links = true;
    for (const auto& [i, coef] : c.terms) links = links && i < ne, truth += i < ne ? coef * truth_errors[i] : 0;
    if (links) s.z.push_back((c.value - truth) / c.sigma);
  }
  // Tolerances at the truth: one part per measured link error, only that error toleranced.
  const io::AsBuiltBlock block = MakeAsBuiltBlock(r, "adversarial");
  TolerancePlan plan;
  plan.name = "boundary";
  for (int k = 0; k < ne; ++k) {
    if (!block.determined[k] || std::abs(truth_errors[k]) == 0) continue;
    PlanPart part;
    part.name = head.ErrorLabel(k);
    part.links = {k / 4};
    for (Feature& f : part.features) f.tolerance = INFINITY;  // not toleranced (0 would be: as_built.h)
    part.features[k % 4].tolerance = std::abs(truth_errors[k]);
    plan.parts.push_back(part);
  }
  if (!plan.parts.empty()) {
    const CheckReport rep = CheckAsBuilt(head, block, plan, kConfidence);
    for (const PartVerdict& p : rep.parts) ++s.boundary_parts, s.boundary_pass += p.verdict == Verdict::kPass;
  }
  (void)cap;
  return s;
}

// A hostile variant: how the capture is made, how its data are tampered with, and the options.
struct Attack {
  RandomCaptureOptions capture;
  std::function<Head(const Head&)> head = nullptr;                      // the true head's changes
  std::function<void(const Head&, CaptureData*)> tamper = nullptr;      // what the data lie about
  std::function<void(const Head&, IdentifyOptions*)> options = nullptr;
  bool give_joint_noise = true;                                         // --joint_noise = the true σ
  double angle = DegToRad(0.5), length = 3;                            // truth ranges of the link errors
};

Score RunAttack(const Attack& a, int seeds, uint64_t salt) {
  Score all;
  for (HeadFamily family : testing::kHeadFamilies)
    for (int seed = 1; seed <= seeds; ++seed) {
      std::mt19937_64 rng(salt + 100 * static_cast<int>(family) + seed);
      Head head = testing::RandomCameraHead(family, &rng, std::uniform_real_distribution<double>(700, 1300)(rng));
      if (a.head) head = a.head(head);
      const Eigen::VectorXd truth = DrawTruth(head, &rng, a.angle, a.length);
      RandomCaptureOptions co = a.capture;
      co.seed = rng();
      const RandomCapture cap = testing::MakeRandomCapture(head, truth, co);
      CaptureData data = cap.data;
      if (a.tamper) a.tamper(head, &data);
      IdentifyOptions opt;
      if (a.give_joint_noise) opt.joint_noise = testing::EncoderSigma(head, co);
      if (a.options) a.options(head, &opt);
      all.Add(IdentifyAndScore(head, cap, data, opt, truth));
    }
  return all;
}

// A joint-reading σ given smaller than the truth (an encoder's resolution taken for its accuracy)
// made every σ too small: RMS z 1.9 at half the truth, 4.3 at a tenth, 6.5 at 1 %, with 6-19 %
// of the parts PASSed whose truth sits on the tolerance (2.5 % for an honest σ). The frames'
// joint offsets contradict such a σ (calib/plausibility.h GivenJointNoiseLimit): the noise model
// is then not trusted and `avs check` gives no PASS or FAIL.
TEST(VerdictAdversarial, JointNoiseGivenTooSmallIsNotTrusted) {
  for (double factor : {0.3, 0.1, 0.01}) {
    SCOPED_TRACE("joint noise given x" + std::to_string(factor));
    Attack a;
    a.options = [factor](const Head&, IdentifyOptions* o) { o->joint_noise *= factor; };
    const Score s = RunAttack(a, 3, 40);
    s.Print(("given x" + std::to_string(factor)).c_str());
    EXPECT_EQ(s.refused, 0) << s.first_refusal;
    EXPECT_GT(s.Rms(), 1.5);  // the harm: the σ printed would be far too small
    EXPECT_EQ(s.untrusted, s.runs);
    EXPECT_EQ(s.boundary_pass, 0);
  }
  // Half the truth is caught in most captures (16 of 18 in the exploration).
  Attack a;
  a.options = [](const Head&, IdentifyOptions* o) { o->joint_noise *= 0.5; };
  const Score s = RunAttack(a, 3, 40);
  EXPECT_GE(s.untrusted, 7);
}

// The test above raises no false alarm: with the true encoder σ given (24 frames; 12 frames
// with the intrinsics estimated, where the globals correlate the frames' offsets most) no
// capture is untrusted, and the σ are honest.
TEST(VerdictAdversarial, TrueJointNoiseIsTrusted) {
  Attack a;
  const Score s24 = RunAttack(a, 8, 1);
  s24.Print("24 frames, true joint noise");
  Attack b;
  b.capture.frames = 12;
  b.options = [](const Head&, IdentifyOptions* o) { o->estimate_intrinsics = true; };
  const Score s12 = RunAttack(b, 8, 12);
  s12.Print("12 frames, intrinsics, true joint noise");
  for (const Score* s : {&s24, &s12}) {
    EXPECT_EQ(s->refused, 0) << s->first_refusal;
    EXPECT_EQ(s->untrusted, 0);
    EXPECT_GE(s->Rms(), 0.8);
    EXPECT_LE(s->Rms(), 1.25);
    EXPECT_LE(s->Beyond3(), 0.02);
  }
}

// The false-PASS rate the docs state, measured where it is largest: each measured link error
// toleranced exactly at its true value |x*| (one part each), truth errors up to 2° and 6 mm so
// that |x*| is many σ. PASS needs |x̂| + kσ ≤ |x*|: probability Φ(−k) = 2.5 % per error at
// γ = 0.95 for an honest σ; docs/identification.md promises ≤ 1 − γ per part.
TEST(VerdictAdversarial, PassRateWithTheTruthOnTheToleranceIsAsDocumented) {
  Attack a;
  a.angle = DegToRad(2), a.length = 6;
  const Score s = RunAttack(a, 16, 70);
  s.Print("truth on the tolerance");
  EXPECT_EQ(s.refused, 0) << s.first_refusal;
  EXPECT_EQ(s.untrusted, 0);
  ASSERT_GT(s.boundary_parts, 150);  // 192 parts: an honest σ PASSes about 5
  EXPECT_LE(s.PassRate(), 1 - kConfidence);
  EXPECT_LE(s.Rms(), 1.25);
}

// Pixel noise near the robust loss's scale (0.6 and 0.8 px under the default 1 px Huber): the
// inliers (|r| ≤ 1 px) are a truncated sample and their RMS read 0.44 and 0.47 px, printed as
// the estimated pixel σ. calib/plausibility.h UntruncatedPixelSigma undoes the truncation.
TEST(VerdictAdversarial, PixelNoiseNearTheLossScaleIsEstimatedAsItIs) {
  for (double noise : {0.6, 0.8}) {
    SCOPED_TRACE("pixel noise " + std::to_string(noise));
    Attack a;
    a.capture.pixel_noise = noise;
    const Score s = RunAttack(a, 4, 2);
    s.Print(("pixel noise " + std::to_string(noise)).c_str());
    EXPECT_EQ(s.refused, 0) << s.first_refusal;
    EXPECT_EQ(s.untrusted, 0);
    const double mean = s.pixel_sigma_sum / s.runs;
    EXPECT_GT(mean, 0.97 * noise);
    EXPECT_LT(mean, 1.15 * noise);  // inliers only: conservative when half the corners are beyond 1 px
    EXPECT_LE(s.Rms(), 1.25);
  }
  // Noise well above the scale: nothing can be read from the inliers; said, not guessed.
  Attack a;
  a.capture.pixel_noise = 2.5;
  const Score s = RunAttack(a, 1, 3);
  EXPECT_EQ(s.untrusted + s.refused, s.runs);
}

// An encoder whose zero is off by a constant reads q + o: the identified dθ (revolute) or dd
// (prismatic) of every link the joint drives is the link's error minus o. The kinematics cannot
// tell the two apart, and the as-built head with that value is exact; what `avs check` judges
// is the link error together with the encoder's zero (docs/identification.md). A constant is not
// reading noise: the noise model stays trusted.
TEST(VerdictAdversarial, EncoderZeroOffsetIsMeasuredAsPartOfTheLinkError) {
  std::vector<double> z_shifted;
  int runs = 0, untrusted = 0, offset_links = 0;
  for (HeadFamily family : testing::kHeadFamilies)
    for (int seed = 1; seed <= 5; ++seed) {
      std::mt19937_64 rng(500 + 10 * static_cast<int>(family) + seed);
      const Head head = testing::RandomCameraHead(family, &rng, 1000);
      const Eigen::VectorXd truth = DrawTruth(head, &rng);
      RandomCaptureOptions co;
      co.seed = rng();
      const RandomCapture cap = testing::MakeRandomCapture(head, truth, co);
      CaptureData data = cap.data;
      Eigen::VectorXd offset = Eigen::VectorXd::Zero(head.num_joints());
      for (int j = 1; j < head.num_joints(); ++j)
        offset[j] = head.joints()[j].type == JointType::kPrismatic ? 5 : DegToRad(2.5);
      for (Eigen::VectorXd& q : data.frame_joints) q += offset;
      Eigen::VectorXd seen = truth;  // what the data define: the link error less the encoder's zero
      for (int l = 0; l < head.num_links(); ++l) {
        const int j = head.links()[l].joint;
        if (j < 0 || offset[j] == 0) continue;
        seen[4 * l + (head.joints()[j].type == JointType::kPrismatic ? kD : kTheta)] -= offset[j];
      }
      IdentifyOptions opt;
      opt.joint_noise = testing::EncoderSigma(head, co);
      const IdentificationResult r = IdentifyHead(data, opt);
      ++runs, untrusted += !r.noise.trusted;
      for (int k = 0; k < head.num_errors(); ++k) {
        if (!r.measured[k]) continue;
        z_shifted.push_back((r.estimate[k] - seen[k]) / r.sigma[k]);
        if (seen[k] != truth[k]) {
          ++offset_links;
          EXPECT_GT(std::abs(r.estimate[k] - truth[k]), 3 * r.sigma[k]) << head.ErrorLabel(k);
        }
      }
    }
  double ss = 0;
  for (double v : z_shifted) ss += v * v;
  const double rms = std::sqrt(ss / z_shifted.size());
  std::printf("encoder zero offsets: %d runs, %zu measured, %d shifted by an offset, RMS z %.3f\n", runs,
              z_shifted.size(), offset_links, rms);
  EXPECT_EQ(untrusted, 0);
  EXPECT_GE(offset_links, 4);
  EXPECT_LE(rms, 1.25);
  for (double v : z_shifted) EXPECT_LT(std::abs(v), 4.5);
}

// A tolerance of 0 in a plan: the design took that error as exactly 0 (it adds nothing to the
// predicted depth error). `avs check` used to leave such an error out of the part, so a part
// PASSed beside a printed FAIL line for it, with exit status 0. Now it is toleranced at 0: FAIL
// when the error is shown non-zero, otherwise UNDETERMINED, never PASS.
TEST(VerdictAdversarial, ToleranceZeroIsToleratedAtZeroAndNeverPasses) {
  std::mt19937_64 rng(3);
  const Head head = testing::RandomCameraHead(HeadFamily::kSlide, &rng, 1000);
  const int ne = head.num_errors();
  auto block_with = [&](double dd_value) {
    io::AsBuiltBlock b;
    b.link_errors = Eigen::VectorXd::Zero(ne);
    b.link_error_sigma = Eigen::VectorXd::Constant(ne, NAN);
    b.determined.assign(ne, false);
    b.weak.assign(ne, "");
    // Link 1's four errors measured: dθ 0.01° ± 0.005°, dd as given ± 0.01 mm, dr, dα 0 ± small.
    const double value[4] = {DegToRad(0.01), dd_value, 0, 0}, sigma[4] = {DegToRad(0.005), 0.01, 0.01, DegToRad(0.005)};
    b.estimable_covariance = Eigen::MatrixXd::Zero(4, 4);
    for (int p = 0; p < 4; ++p) {
      b.link_errors[4 + p] = value[p], b.link_error_sigma[4 + p] = sigma[p], b.determined[4 + p] = true;
      b.estimable_covariance(p, p) = sigma[p] * sigma[p];
    }
    b.covariance = Eigen::MatrixXd::Zero(ne, ne);
    return b;
  };
  TolerancePlan plan;
  plan.name = "zero";
  PlanPart part;
  part.name = head.links()[1].name;
  part.links = {1};
  part.features[kTheta].tolerance = DegToRad(0.5);
  part.features[kD].tolerance = 0;  // the design assumes dd exact
  part.features[kR].tolerance = part.features[kAlpha].tolerance = INFINITY;  // not toleranced (code only)
  plan.parts.push_back(part);
  // dd = 0.5 mm ± 0.01 mm: shown non-zero, so the part is out of its plan.
  const CheckReport out = CheckAsBuilt(head, block_with(0.5), plan, kConfidence);
  ASSERT_EQ(out.parts.size(), 1u);
  EXPECT_EQ(out.parts[0].verdict, Verdict::kFail) << out.parts[0].reason;
  EXPECT_NE(out.parts[0].reason.find(head.ErrorLabel(4 + kD)), std::string::npos) << out.parts[0].reason;
  EXPECT_TRUE(out.any_fail);
  // dd = 0.005 ± 0.01 mm: consistent with 0, yet no measurement shows it exactly 0.
  const CheckReport open = CheckAsBuilt(head, block_with(0.005), plan, kConfidence);
  EXPECT_EQ(open.parts[0].verdict, Verdict::kUndetermined) << open.parts[0].reason;
  EXPECT_NE(open.parts[0].reason.find("tolerance 0"), std::string::npos) << open.parts[0].reason;
  EXPECT_FALSE(open.any_fail);
  // Without the zero (dd untoleranced) the same block PASSes on dθ alone: the rule itself is intact.
  plan.parts[0].features[kD].tolerance = INFINITY;
  EXPECT_EQ(CheckAsBuilt(head, block_with(0.5), plan, kConfidence).parts[0].verdict, Verdict::kPass);

  // Two parts on one link (possible in code, as verdict_statistics_test.cc builds its plans):
  // each part's box is its own. The part that allows dd = ±0.5 mm does not FAIL on dd = 0.2 mm
  // because a later part tolerances dd at 0 (the box used to take the last part's tolerances).
  TolerancePlan two;
  two.name = "overlap";
  PlanPart loose = part, zero = part;
  loose.name = "loose", zero.name = "zero";
  loose.features[kD].tolerance = 0.5;
  zero.features[kD].tolerance = 0;
  two.parts = {loose, zero};
  const CheckReport rep = CheckAsBuilt(head, block_with(0.2), two, kConfidence);
  EXPECT_EQ(rep.parts[0].verdict, Verdict::kPass) << rep.parts[0].reason;
  EXPECT_EQ(rep.parts[1].verdict, Verdict::kFail) << rep.parts[1].reason;
  EXPECT_EQ(rep.head.verdict, Verdict::kFail) << rep.head.reason;  // the tightest box: 'zero' is out
  // And the head's box counts an error once: dd = 0.9 mm against two parts of ±0.5 mm FAILs the
  // head (a duplicated column used to let the error reach ±1 mm).
  loose.name = "loose2";
  two.parts = {loose, loose};
  two.parts[1].name = "loose3";
  for (PlanPart& q : two.parts) q.features[kTheta].tolerance = INFINITY;
  const CheckReport dup = CheckAsBuilt(head, block_with(0.9), two, kConfidence);
  EXPECT_EQ(dup.head.verdict, Verdict::kFail) << dup.head.reason;

  // An as-built file edited to sigma: 0 on a determined error (the loader reads any σ ≥ 0) is no
  // measurement: the error and its part are UNDETERMINED, not PASSed on |x| ≤ tol.
  io::AsBuiltBlock edited = block_with(0.2);
  edited.link_error_sigma[4 + kTheta] = 0;
  plan.parts[0].features[kD].tolerance = INFINITY;
  const CheckReport e = CheckAsBuilt(head, edited, plan, kConfidence);
  EXPECT_EQ(e.parts[0].verdict, Verdict::kUndetermined) << e.parts[0].reason;
  EXPECT_EQ(JudgeError(0.0, 0.0, true, 1.0, 1.96), Verdict::kUndetermined);
}

// Eye-to-hand with a prismatic last link: a pan-tilt positioner with a slide (skew axes) carries a
// board before a static camera. The camera's pose absorbs the pan's dθ and dd and the board's
// mount the slide's four errors: the data cannot see them. They are made far out of tolerance
// (3° and 8 mm against 0.3° and 0.5 mm) and must never be PASSed, in either gauge (the prior gauge
// presents them inside their tolerance), nor reported as measured.
TEST(VerdictAdversarial, EyeToHandAbsorbedErrorsAreNeverPassed) {
  std::vector<Joint> joints = {{"pan", JointType::kRevolute, DegToRad(-30), DegToRad(30)},
                               {"tilt", JointType::kRevolute, DegToRad(-20), DegToRad(20)},
                               {"slide", JointType::kPrismatic, -40, 40}};
  std::vector<Link> links(3);
  links[0] = {"pan", -1, 0, {0, 280, 4, DegToRad(88)}};
  links[1] = {"tilt", 0, 1, {0, 3, 35, DegToRad(-2)}};
  links[2] = {"slide", 1, 2, {DegToRad(1), 0, 6, DegToRad(4)}};
  Camera cam;
  cam.name = "cam", cam.link = -1, cam.focal_length = 8;
  cam.link_from_camera = Eigen::Isometry3d::Identity();
  cam.link_from_camera.linear() = testing::LookRotation(Eigen::Vector3d(-1, 0, -0.04), Eigen::Vector3d(0, 0, -1));
  cam.link_from_camera.translation() = Eigen::Vector3d(1200, 0, 330);
  const Head bare("slide-positioner", joints, links, {cam});
  KinematicsData kin(bare);
  ForwardKinematics(bare, bare.MidJoints(), nullptr, &kin);
  Eigen::Isometry3d base_from_board = Eigen::Isometry3d::Identity();
  base_from_board.linear() = testing::LookRotation(Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(0, 0, -1));
  base_from_board.translation() = Eigen::Vector3d(150, 0, 290) - base_from_board.linear() * Eigen::Vector3d(80, 60, 0);
  TargetMount board;
  board.name = "board", board.placement = TargetPlacement::kOnLink, board.link = 2;
  board.link_from_target = kin.base_from_link[2].inverse() * base_from_board;
  const Head head("slide-positioner", joints, links, {cam}, {board});
  const double tol_angle = DegToRad(0.3), tol_length = 0.5;
  CameraIntrinsics lens;
  lens.width = 640, lens.height = 480, lens.fx = lens.fy = 900, lens.cx = 322, lens.cy = 238;
  // Absorbed: dθ[pan], dd[pan] (camera pose) and the slide's four (board mount).
  const std::vector<int> absorbed = {0, 1, 8, 9, 10, 11};
  int runs = 0, passes_on_absorbed = 0, absorbed_measured = 0;
  std::vector<double> z;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    std::mt19937_64 rng(900 + seed);
    std::uniform_real_distribution<double> u(-1, 1);
    testing::SyntheticTruth t;
    t.link_errors = Eigen::VectorXd(head.num_errors());
    for (int k = 0; k < t.link_errors.size(); ++k)
      t.link_errors[k] = 0.5 * (DhIsAngular(k % 4) ? tol_angle : tol_length) * u(rng);
    const double big[6] = {DegToRad(3), 8, DegToRad(2), 5, 5, DegToRad(2)};
    for (int i = 0; i < 6; ++i) t.link_errors[absorbed[i]] = (u(rng) < 0 ? -1 : 1) * big[i];
    t.link_from_camera = {cam.link_from_camera * testing::SmallPose(&rng, 5, DegToRad(1))};
    t.target_pose = {board.link_from_target * testing::SmallPose(&rng, 3, DegToRad(1))};
    t.free_pose.resize(1);
    t.intrinsics = {lens};
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 4; ++j)
        for (double s : {-35.0, 35.0}) t.true_joints.push_back(Eigen::Vector3d(DegToRad(-25 + 12.5 * i), DegToRad(-18 + 12 * j), s));
    const Eigen::VectorXd joint_sigma = Eigen::Vector3d(DegToRad(0.01), DegToRad(0.01), 0.01);
    CaptureData data;
    data.head = &head;
    data.intrinsics = {lens};
    testing::ProjectCapture(head, t, {board}, testing::BoardGrid(7, 9, 20), 0.3, joint_sigma, &rng, &data);
    for (GaugeMode gauge : {GaugeMode::kFix, GaugeMode::kPrior}) {
      IdentifyOptions o;
      o.joint_noise = joint_sigma;
      o.gauge = gauge;
      o.link_error_tolerance = Eigen::VectorXd(head.num_errors());
      for (int k = 0; k < head.num_errors(); ++k) o.link_error_tolerance[k] = DhIsAngular(k % 4) ? tol_angle : tol_length;
      const IdentificationResult r = IdentifyHead(data, o);
      ASSERT_TRUE(r.converged) << r.message;
      ++runs;
      for (int k : absorbed) absorbed_measured += r.measured[k];
      for (int k = 0; k < head.num_errors(); ++k)
        if (r.measured[k]) z.push_back((r.estimate[k] - t.link_errors[k]) / r.sigma[k]);
      const io::AsBuiltBlock block = MakeAsBuiltBlock(r, "eye-to-hand");
      // One part per link (all four toleranced), and parts that tolerance the absorbed errors only.
      TolerancePlan plan;
      plan.name = "positioner";
      for (int l = 0; l < head.num_links(); ++l) {
        PlanPart part;
        part.name = head.links()[l].name;
        part.links = {l};
        for (int p = 0; p < 4; ++p) part.features[p].tolerance = DhIsAngular(p) ? tol_angle : tol_length;
        plan.parts.push_back(part);
      }
      PlanPart pan_absorbed = plan.parts[0];
      pan_absorbed.name = "pan:absorbed";
      pan_absorbed.features[kR].tolerance = pan_absorbed.features[kAlpha].tolerance = INFINITY;
      plan.parts.push_back(pan_absorbed);
      const CheckReport rep = CheckAsBuilt(head, block, plan, kConfidence);
      for (const PartVerdict& pv : rep.parts)
        if (pv.name != "tilt") passes_on_absorbed += pv.verdict == Verdict::kPass;
      EXPECT_EQ(rep.parts[3].verdict, Verdict::kUndetermined) << rep.parts[3].reason;
      EXPECT_NE(rep.parts[3].reason.find("mount[cam]"), std::string::npos) << rep.parts[3].reason;
    }
  }
  double ss = 0;
  for (double v : z) ss += v * v;
  std::printf("eye-to-hand with a slide: %d runs, %zu measured link errors, RMS z %.2f\n", runs, z.size(),
              std::sqrt(ss / z.size()));
  EXPECT_EQ(absorbed_measured, 0);
  EXPECT_EQ(passes_on_absorbed, 0);
  EXPECT_GE(z.size(), 8u);
  for (double v : z) EXPECT_LT(std::abs(v), 4);
}

// Pose measurements whose stated σ (the tracker's datasheet) is smaller than their real scatter:
// the two-axis positioner of pose_simulation.h measured by a tracker 2.5 m away, pose-only.
struct PoseAttackScore {
  std::vector<double> z;
  int runs = 0, untrusted = 0;
};
PoseAttackScore PoseAttack(double stated_over_true, bool give_joint_noise, int seeds) {
  const Head head = testing::TwoAxisPositioner();
  Eigen::Isometry3d tracker = Eigen::Isometry3d::Identity();
  tracker.linear() = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                     Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  tracker.translation() = Eigen::Vector3d(2500, 200, 400);
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(20, 30, 60);
  PoseAttackScore out;
  for (uint64_t seed = 1; seed <= static_cast<uint64_t>(seeds); ++seed) {
    testing::PoseSimulationOptions o;
    o.seed = 300 + seed;
    o.sigma_position = 0.05, o.sigma_angle = 2e-4;
    const testing::PoseSimulation sim = testing::SimulatePoses(head, head.FindLink("el"), tracker, tool, o);
    PoseMeasurementSet set = sim.set;
    for (PoseMeasurement& m : set.measurements) m.sigma_position *= stated_over_true, m.sigma_angle *= stated_over_true;
    CaptureData data;
    data.head = &head;
    data.intrinsics.assign(head.num_cameras(), CameraIntrinsics{});
    AddPoseFrames(set, &data);
    IdentifyOptions opt;
    if (give_joint_noise) opt.joint_noise = Eigen::VectorXd::Constant(head.num_joints(), o.encoder_noise_angle);
    const IdentificationResult r = IdentifyFromProblem(BuildIdentifyProblem(data, opt, set), opt);
    ++out.runs, out.untrusted += !r.noise.trusted;
    for (int k = 0; k < head.num_errors(); ++k)
      if (r.measured[k]) out.z.push_back((r.estimate[k] - sim.link_errors[k]) / r.sigma[k]);
  }
  return out;
}

// A stated pose σ below the real scatter was trusted: at half the truth RMS z 2.0, at a tenth
// 10.8 (12 seeds, 24 measured values), with the noise model trusted. The whitened pose residuals
// now test it (calib/plausibility.h GivenSigmaLimit): contradicted, no PASS/FAIL. The truth
// stated raises no alarm, with the joint σ given or estimated.
TEST(VerdictAdversarial, PoseSigmaStatedTooSmallIsNotTrusted) {
  for (bool given : {true, false}) {
    for (double f : {1.0, 0.5, 0.1}) {
      const PoseAttackScore s = PoseAttack(f, given, 8);
      double ss = 0;
      for (double v : s.z) ss += v * v;
      const double rms = std::sqrt(ss / s.z.size());
      std::printf("poses stated x%.2f, joint noise %s: runs %d untrusted %d measured %zu RMS z %.2f\n", f,
                  given ? "given" : "estimated", s.runs, s.untrusted, s.z.size(), rms);
      ASSERT_FALSE(s.z.empty());
      if (f == 1.0) {
        EXPECT_EQ(s.untrusted, 0);
        EXPECT_LT(rms, 1.4);
      } else {
        EXPECT_GT(rms, 1.5);  // the harm
        EXPECT_EQ(s.untrusted, s.runs);
      }
    }
  }
}

// Exploration: every attack, printed (the assertions are in the tests below).
TEST(VerdictAdversarial, DISABLED_Explore) {
  const int seeds = std::getenv("AVS_ADV_SEEDS") ? std::atoi(std::getenv("AVS_ADV_SEEDS")) : 4;
  {
    Attack a;
    RunAttack(a, seeds, 1).Print("baseline 0.3 px");
  }
  {
    Attack a;
    a.capture.frames = 12;
    a.options = [](const Head&, IdentifyOptions* o) { o->estimate_intrinsics = true; };
    RunAttack(a, 3 * seeds, 12).Print("baseline 12 frames intrinsics");
  }
  if (std::getenv("AVS_ADV_ONLY_BASELINE")) return;
  {
    Attack a;
    a.capture.pixel_noise = 0.6;
    RunAttack(a, seeds, 2).Print("pixel noise 0.6 px, loss scale 1");
  }
  {
    Attack a;
    a.capture.pixel_noise = 0.8;
    RunAttack(a, seeds, 3).Print("pixel noise 0.8 px, loss scale 1");
  }
  {
    Attack a;
    a.options = [](const Head&, IdentifyOptions* o) { o->joint_noise *= 0.1; };
    RunAttack(a, seeds, 4).Print("joint noise given 10x too small");
  }
  for (double f : {0.5, 0.3, 0.01}) {
    Attack a;
    a.options = [f](const Head&, IdentifyOptions* o) { o->joint_noise *= f; };
    char name[64];
    std::snprintf(name, sizeof name, "joint noise given x%g", f);
    RunAttack(a, seeds, 40).Print(name);
  }
  {
    Attack a;
    a.capture.encoder_noise_angle *= 5, a.capture.encoder_noise_length *= 5;
    a.options = [](const Head&, IdentifyOptions* o) { o->joint_noise *= 0.2; };
    RunAttack(a, seeds, 5).Print("encoder 0.1 deg, given 0.02");
  }
  {
    Attack a;
    a.capture.mount_rotation_error = DegToRad(8), a.capture.mount_translation_error = 15;
    RunAttack(a, seeds, 6).Print("mounts 8 deg, 15 mm off");
  }
  {
    Attack a;
    a.angle = DegToRad(4), a.length = 8;
    RunAttack(a, seeds, 7).Print("link errors 4 deg, 8 mm");
  }
  {
    Attack a;
    a.capture.outlier_fraction = 0.05;
    RunAttack(a, seeds, 8).Print("5 % gross outliers");
  }
  {
    Attack a;
    a.capture.frames = 5;
    a.give_joint_noise = false;
    RunAttack(a, seeds, 9).Print("5 frames, joint noise estimated");
  }
  {
    Attack a;
    a.capture.frames = 6;
    RunAttack(a, seeds, 10).Print("6 frames, joint noise given");
  }
  {
    Attack a;
    a.head = [](const Head& h) {
      std::vector<Joint> j = h.joints();
      for (Joint& jt : j) {
        const double mid = 0.5 * (jt.lower + jt.upper), half = 0.05 * (jt.upper - jt.lower);
        jt.lower = mid - half, jt.upper = mid + half;
      }
      return Head(h.name(), j, h.links(), h.cameras(), h.targets());
    };
    RunAttack(a, seeds, 11).Print("joint ranges 10 %");
  }
}

}  // namespace
}  // namespace avs
