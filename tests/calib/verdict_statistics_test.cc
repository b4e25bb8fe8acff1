// Issue 9's proof that identification answers can be trusted on heads unlike TRICLOPS: on
// random camera heads of three structurally different families (tests/model/random_head.h),
// simulated captures with pixel and encoder noise (random_capture.h), with 12, 24 and 45
// frames, with and without intrinsics estimation, in both gauge modes:
//   - z = (x̂ − x)/σ of everything reported as measured has RMS in [0.8, 1.25] and at most 1 %
//     beyond 3;
//   - false PASS (PASS on a part whose truth is out of tolerance) and false FAIL (FAIL on a part
//     whose truth is within) each at most 1 − confidence of the parts on that side;
//   - nothing the independent oracle (ComputeEstimabilityOracle) finds not estimable is
//     reported as measured.
// Tests ending in Slow run the full grid (3 families × 30 seeds × 3 frame counts × 2 × 2 =
// 1080 identifications); the reduced test runs 4 seeds. AVS_STAT_DEBUG=1 prints every quantity
// flagged as measured but not estimable, with its null fraction, gauge leak and z.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <string>

#include "calib/as_built.h"
#include "calib/identify.h"
#include "model/kinematics.h"
#include "model/statistics.h"
#include "model/units.h"
#include "random_capture.h"
#include "random_head.h"

namespace avs {
namespace {

using testing::EstimabilityOracle;
using testing::HeadFamily;
using testing::RandomCapture;

constexpr double kConfidence = 0.95;
// Tolerances the data can decide for some parts and not for others: with a 12-tag board and
// joint ranges of a few degrees, σ of a measured error is 0.05°-0.4° and 0.5-2 mm.
const double kAngleTolerance = DegToRad(0.5);
constexpr double kLengthTolerance = 3;  // mm

Eigen::VectorXd DesignTolerance(const Head& head) {
  Eigen::VectorXd t(head.num_errors());
  for (int k = 0; k < t.size(); ++k) t[k] = DhIsAngular(k % 4) ? kAngleTolerance : kLengthTolerance;
  return t;
}

// One part per link with its four errors toleranced: its verdict can be FAIL through estimable
// combinations, PASS only if all four are estimable alone. And, for every link where some but
// not all errors are estimable on their own (per the oracle), a part "<link>:measured" that
// tolerances only those (tolerance 0: not toleranced), so PASS verdicts are exercised too.
TolerancePlan MakePlan(const Head& head, const EstimabilityOracle* oracle) {
  TolerancePlan plan;
  plan.name = "random";
  const Eigen::VectorXd tol = DesignTolerance(head);
  for (int i = 0; i < head.num_links(); ++i) {
    PlanPart part;
    part.name = head.links()[i].name;
    part.links = {i};
    int estimable = 0;
    for (int p = 0; p < 4; ++p) {
      part.features[p].tolerance = tol[4 * i + p];
      estimable += oracle && oracle->error_estimable[4 * i + p];
    }
    plan.parts.push_back(part);
    if (estimable == 0 || estimable == 4) continue;
    part.name += ":measured";
    for (int p = 0; p < 4; ++p)
      if (!oracle->error_estimable[4 * i + p]) part.features[p].tolerance = INFINITY;  // not toleranced (0 is: calib/as_built.h)
    plan.parts.push_back(part);
  }
  return plan;
}

// Half the links out of tolerance on purpose (errors uniform in ±2·tol), the others within
// (uniform in ±0.6·tol), so both false-PASS and false-FAIL rates have cases.
Eigen::VectorXd DrawTruth(const Head& head, const Eigen::VectorXd& tol, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::VectorXd x(head.num_errors());
  for (int i = 0; i < head.num_links(); ++i) {
    const double scale = u(*rng) < 0 ? 2.0 : 0.6;
    for (int p = 0; p < 4; ++p) x[4 * i + p] = scale * tol[4 * i + p] * u(*rng);
  }
  return x;
}

// What an identification reports, in words independent of the API that produced it.
struct Measured {
  std::string label;
  Eigen::VectorXd c;  // coefficients over the result's parameter vector (IdentifyLayout order)
  double value = 0, sigma = 0;
  double truth = 0;   // cᵀx* for the simulated truth
  bool link_only = true;
};
struct Outcome {
  std::string failure;             // non-empty: the identification refused (message)
  std::vector<Measured> measured;  // single parameters and combinations printed as measured
  std::vector<Verdict> parts;      // per plan part, in plan order
  Verdict head = Verdict::kUndetermined;  // the union of every part (FAIL: some part is out)
  bool trusted = true;             // the noise model: false means no PASS/FAIL anywhere
  int block_disagrees = 0;         // link errors the as-built block marks differently
  Eigen::VectorXd estimate, truth; // layout order, as presented / simulated
  RandomCapture identified;        // the capture with the identified head, mounts, target, K
};

struct Setting {
  int frames = 24;
  bool intrinsics = false;
  GaugeMode gauge = GaugeMode::kFix;
};

// The simulated truth in the result's parameter vector: link errors; mounts as the correction
// D(t; ω) right-multiplied to the nominal mount; the target as the correction left-multiplied to
// the identification's start pose; the intrinsics.
Eigen::VectorXd TruthVector(const Head& head, const RandomCapture& cap, const IdentificationResult& r) {
  const IdentifyLayout& l = r.layout;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(l.size());
  x.head(head.num_errors()) = cap.link_errors;
  auto put = [&](int at, const Eigen::Isometry3d& d) {
    const Eigen::AngleAxisd w(d.linear());
    x.segment<3>(at) = d.translation();
    x.segment<3>(at + 3) = w.angle() * w.axis();
  };
  for (int c = 0; c < head.num_cameras(); ++c)
    put(l.MountOffset(c), head.cameras()[c].link_from_camera.inverse() * cap.link_from_camera[c]);
  put(l.TargetOffset(), cap.base_from_target * r.start_base_from_target.inverse());
  if (l.intrinsics)
    for (int c = 0; c < head.num_cameras(); ++c) {
      const auto a = cap.intrinsics[c].ToArray();
      for (int i = 0; i < kIntrinsicsSize; ++i) x[l.IntrinsicsOffset(c) + i] = a[i];
    }
  return x;
}

Measured Single(const IdentificationResult& r, const Eigen::VectorXd& truth, int i) {
  Measured m;
  m.label = r.layout.labels[i];
  m.c = Eigen::VectorXd::Unit(r.layout.size(), i);
  m.value = r.estimate[i], m.sigma = r.sigma[i], m.truth = truth[i];
  m.link_only = r.layout.IsLinkError(i);
  return m;
}

// The identification as it is called by `avs identify --joint_noise ...` + `avs check`.
Outcome Identify(const Head& head, const RandomCapture& cap, const CaptureData& data, const TolerancePlan& plan,
                 const Eigen::VectorXd& joint_noise, const Setting& s) {
  IdentifyOptions opt;
  opt.estimate_intrinsics = s.intrinsics;
  opt.gauge = s.gauge;
  opt.link_error_tolerance = DesignTolerance(head);
  opt.joint_noise = joint_noise;
  Outcome out;
  try {
    const IdentificationResult r = IdentifyHead(data, opt);
    const Eigen::VectorXd truth = TruthVector(head, cap, r);
    out.estimate = r.estimate, out.truth = truth;
    out.identified = cap;
    out.identified.link_errors = r.link_errors;
    out.identified.link_from_camera = r.link_from_camera;
    out.identified.base_from_target = r.base_from_target;
    if (s.intrinsics) out.identified.intrinsics = r.intrinsics;
    for (int i = 0; i < r.layout.size(); ++i)
      if (r.measured[i]) out.measured.push_back(Single(r, truth, i));
    for (const EstimableCombination& c : r.combinations) {
      Measured m;
      m.label = c.Describe(r.layout.labels);
      m.c = c.Vector(r.layout.size());
      m.value = c.value, m.sigma = c.sigma, m.truth = m.c.dot(truth);
      for (const auto& [i, coefficient] : c.terms) m.link_only = m.link_only && r.layout.IsLinkError(i);
      out.measured.push_back(m);
    }
    const io::AsBuiltBlock block = MakeAsBuiltBlock(r, "statistics");
    // What `avs check` reads must call measured exactly what the identification does.
    for (int k = 0; k < head.num_errors(); ++k) out.block_disagrees += block.determined[k] != r.measured[k];
    const CheckReport rep = CheckAsBuilt(head, block, plan, kConfidence);
    for (const PartVerdict& p : rep.parts) out.parts.push_back(p.verdict);
    out.head = rep.head.verdict;
    out.trusted = r.noise.trusted;
  } catch (const std::exception& e) {
    out.failure = e.what();
  }
  return out;
}

struct Tally {
  std::vector<double> z;       // every measured quantity
  std::vector<double> z_link;  // those over link errors only (singles and combinations)
  int cases = 0, refused = 0;
  int no_sigma = 0;            // measured but σ not finite and positive
  int untrusted = 0, block_disagrees = 0;
  int head_in = 0, head_false_fail = 0, head_out = 0, head_fail = 0;
  int measured_not_estimable = 0;      // null fraction over 0.02 at the estimate
  int inconsistent_with_estimate = 0;  // |cᵀx̂ − value| > σ/4
  double max_null_fraction = 0, max_null_fraction_truth = 0;
  int out_parts = 0, false_pass = 0, in_parts = 0, false_fail = 0;
  int pass = 0, fail = 0, undetermined = 0;
  double seconds = 0;
  std::string example;  // first measured-but-not-estimable quantity seen

  void Add(const Tally& t) {
    z.insert(z.end(), t.z.begin(), t.z.end());
    z_link.insert(z_link.end(), t.z_link.begin(), t.z_link.end());
    no_sigma += t.no_sigma, untrusted += t.untrusted, block_disagrees += t.block_disagrees;
    head_in += t.head_in, head_false_fail += t.head_false_fail, head_out += t.head_out, head_fail += t.head_fail;
    cases += t.cases, refused += t.refused, measured_not_estimable += t.measured_not_estimable;
    inconsistent_with_estimate += t.inconsistent_with_estimate;
    max_null_fraction = std::max(max_null_fraction, t.max_null_fraction);
    max_null_fraction_truth = std::max(max_null_fraction_truth, t.max_null_fraction_truth);
    out_parts += t.out_parts, false_pass += t.false_pass, in_parts += t.in_parts, false_fail += t.false_fail;
    pass += t.pass, fail += t.fail, undetermined += t.undetermined, seconds += t.seconds;
    if (example.empty()) example = t.example;
  }
  static double Rms(const std::vector<double>& z) {
    double s = 0;
    for (double v : z) s += v * v;
    return z.empty() ? NAN : std::sqrt(s / z.size());
  }
  double Rms() const { return Rms(z); }
  double Beyond3() const {
    int n = 0;
    for (double v : z) n += std::abs(v) > 3;
    return z.empty() ? 0 : double(n) / z.size();
  }
  double FalsePassRate() const { return out_parts ? double(false_pass) / out_parts : 0; }
  double FalseFailRate() const { return in_parts ? double(false_fail) / in_parts : 0; }
};

void Score(const Head& head, const RandomCapture& cap, const EstimabilityOracle& oracle, const TolerancePlan& plan,
           const Outcome& o, Tally* t) {
  ++t->cases;
  if (!o.failure.empty()) {
    ++t->refused;
    return;
  }
  const EstimabilityOracle at_estimate =
      testing::ComputeEstimabilityOracle(head, o.identified, o.estimate.size() > head.num_errors() + 6 * head.num_cameras() + 6);
  t->untrusted += !o.trusted;
  t->block_disagrees += o.block_disagrees;
  bool head_in = true;
  for (int k = 0; k < head.num_errors(); ++k)
    head_in = head_in && std::abs(cap.link_errors[k]) <= DesignTolerance(head)[k];
  (head_in ? t->head_in : t->head_out)++;
  (head_in ? t->head_false_fail : t->head_fail) += o.head == Verdict::kFail;
  for (const Measured& m : o.measured) {
    if (!(std::isfinite(m.sigma) && m.sigma > 0)) {
      ++t->no_sigma;
      continue;
    }
    t->z.push_back((m.value - m.truth) / m.sigma);
    if (m.link_only) t->z_link.push_back(t->z.back());
    // Measured means: orthogonal to the null space of the exact model at the point where the
    // identification linearised (its own estimate): the oracle there (`at_estimate`) must give a
    // null fraction below 0.02 (finite-difference noise is ~1e-7; the identification calls a
    // functional measured when its weak part is negligible against σ, and on skew-vergence heads
    // combinations through the fixed offset link keep up to 0.9 % in the null space, with z
    // statistics that show no bias; 0.02 flags anything beyond that). The oracle at the truth
    // differs by the curvature over |x̂ − x*| (degrees, millimetres): its fraction is reported.
    // (Mount, target and intrinsics coordinates are charts at other points than the oracle's:
    // only their z is checked.)
    if (!m.link_only) continue;
    const double fraction = at_estimate.NullFraction(m.c.head(head.num_errors()));
    t->max_null_fraction = std::max(t->max_null_fraction, fraction);
    t->max_null_fraction_truth =
        std::max(t->max_null_fraction_truth, oracle.NullFraction(m.c.head(head.num_errors())));
    // The presented estimate must reproduce the printed value: cᵀx̂ = value (to σ/4).
    t->inconsistent_with_estimate += std::abs(m.c.dot(o.estimate) - m.value) > 0.25 * m.sigma;
    if (fraction > 0.02) {
      ++t->measured_not_estimable;
      if (t->example.empty()) t->example = head.name() + ": " + m.label;
    }
    if (std::getenv("AVS_STAT_DEBUG") && fraction > 1e-4)
      std::printf("null part: %s %s null fraction %.2e at the estimate, z %.2f\n", head.name().c_str(),
                  m.label.c_str(), fraction, (m.value - m.truth) / m.sigma);
  }
  for (size_t p = 0; p < plan.parts.size() && p < o.parts.size(); ++p) {
    bool in = true;
    for (int link : plan.parts[p].links)
      for (int k = 0; k < 4; ++k) {
        const double tol = plan.parts[p].features[k].tolerance;
        in = in && (!(tol > 0) || std::abs(cap.link_errors[4 * link + k]) <= tol);
      }
    const Verdict v = o.parts[p];
    (v == Verdict::kPass ? t->pass : v == Verdict::kFail ? t->fail : t->undetermined)++;
    if (in) {
      ++t->in_parts;
      t->false_fail += v == Verdict::kFail;
    } else {
      ++t->out_parts;
      t->false_pass += v == Verdict::kPass;
    }
  }
}

std::string SettingName(HeadFamily f, const Setting& s) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%-13s %2d frames %-10s %-5s", testing::HeadFamilyName(f), s.frames,
                s.intrinsics ? "intrinsics" : "fixed-K", GaugeModeName(s.gauge));
  return buf;
}

void PrintRow(const std::string& name, const Tally& t) {
  std::printf("%s | untrusted %d, max null fraction %.1e at the estimate, %.1e at the truth, c'x(estimate) != value: %d, head FAIL %d/%d out, false %d/%d in, block/result disagree %d\n", name.c_str(),
              t.untrusted, t.max_null_fraction, t.max_null_fraction_truth, t.inconsistent_with_estimate, t.head_fail, t.head_out, t.head_false_fail, t.head_in, t.block_disagrees);
  std::printf("%s | cases %3d refused %2d | measured %5zu RMS z %5.2f (links %5.2f) >3σ %5.1f%% no σ %d not-estimable %4d | "
              "false PASS %3d/%-4d (%4.1f%%) false FAIL %3d/%-4d (%4.1f%%) | P/F/U %d/%d/%d | %.1f s\n",
              name.c_str(), t.cases, t.refused, t.z.size() + t.no_sigma, t.Rms(), Tally::Rms(t.z_link), 100 * t.Beyond3(),
              t.no_sigma, t.measured_not_estimable,
              t.false_pass, t.out_parts, 100 * t.FalsePassRate(), t.false_fail, t.in_parts, 100 * t.FalseFailRate(),
              t.pass, t.fail, t.undetermined, t.seconds);
}

// Runs the grid and checks every criterion per (family, frames, intrinsics, gauge) cell.
void RunGrid(int seeds, const std::vector<int>& frame_counts) {
  const auto start = std::chrono::steady_clock::now();
  std::map<std::string, Tally> cells;
  std::map<std::string, Tally> families;
  Tally all;
  for (HeadFamily family : testing::kHeadFamilies) {
    for (int seed = 1; seed <= seeds; ++seed) {
      std::mt19937_64 rng(1000 * static_cast<int>(family) + seed);
      const Head head = testing::RandomCameraHead(family, &rng, std::uniform_real_distribution<double>(600, 1400)(rng));
      const Eigen::VectorXd truth = DrawTruth(head, DesignTolerance(head), &rng);
      // The plan is the test's choice: from the structure the oracle finds on a small capture.
      testing::RandomCaptureOptions po;
      po.frames = 12, po.seed = rng();
      const EstimabilityOracle structure =
          testing::ComputeEstimabilityOracle(head, testing::MakeRandomCapture(head, truth, po), false);
      const TolerancePlan plan = MakePlan(head, &structure);
      for (int frames : frame_counts) {
        testing::RandomCaptureOptions co;
        co.frames = frames;
        co.seed = rng();
        const RandomCapture cap = testing::MakeRandomCapture(head, truth, co);
        for (bool intrinsics : {false, true}) {
          const EstimabilityOracle oracle = testing::ComputeEstimabilityOracle(head, cap, intrinsics);
          CaptureData data = cap.data;
          if (intrinsics)  // start 1 % and a few px off the truth
            for (CameraIntrinsics& k : data.intrinsics) k.fx *= 1.01, k.fy *= 0.99, k.cx += 3, k.cy -= 2;
          for (GaugeMode gauge : {GaugeMode::kFix, GaugeMode::kPrior}) {
            const Setting s{frames, intrinsics, gauge};
            const auto t0 = std::chrono::steady_clock::now();
            const Outcome o = Identify(head, cap, data, plan, testing::EncoderSigma(head, co), s);
            Tally t;
            t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            Score(head, cap, oracle, plan, o, &t);
            cells[SettingName(family, s)].Add(t);
            families[testing::HeadFamilyName(family)].Add(t);
            all.Add(t);
          }
        }
      }
    }
  }
  for (const auto& [name, t] : cells) PrintRow(name, t);
  for (const auto& [name, t] : families) PrintRow(name + " (all settings)", t);
  PrintRow("all", all);
  std::printf("wall time %.1f s for %d identifications\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), all.cases);
  if (!all.example.empty()) std::printf("measured but not estimable, e.g. %s\n", all.example.c_str());
  const double allowed = 1 - kConfidence;
  auto check_z = [](const Tally& t) {
    EXPECT_GE(t.Rms(), 0.8);
    EXPECT_LE(t.Rms(), 1.25);
    EXPECT_LE(t.Beyond3(), 0.01);
  };
  for (const auto& [name, t] : cells) {
    SCOPED_TRACE(name);
    EXPECT_EQ(t.refused, 0);
    EXPECT_EQ(t.measured_not_estimable, 0);
    EXPECT_EQ(t.no_sigma, 0);
    EXPECT_EQ(t.block_disagrees, 0);
    EXPECT_EQ(t.inconsistent_with_estimate, 0);
    // Per cell only with enough seeds: a cell of 4 seeds holds ~50 correlated z, whose RMS
    // scatters by more than the 0.8-1.25 band allows; and the share beyond 3 only with ≥ 300
    // values (one z beyond 3 in a cell of 60 is 1.7 %, and happens in one cell of six).
    if (seeds >= 30 && !t.z.empty()) {
      EXPECT_GE(t.Rms(), 0.8);
      EXPECT_LE(t.Rms(), 1.25);
      if (t.z.size() >= 300) {
        EXPECT_LE(t.Beyond3(), 0.01);
      }
    }
  }
  // Per family over every setting, z and the verdict rates (a cell has too few parts on each
  // side of the tolerance for a 5 % rate to mean anything).
  for (const auto& [name, t] : families) {
    SCOPED_TRACE(name);
    check_z(t);
    EXPECT_LE(t.FalsePassRate(), allowed);
    EXPECT_LE(t.FalseFailRate(), allowed);
  }
}

TEST(RandomCameraHead, EveryFamilySeesTheBoardOverItsJointRanges) {
  for (HeadFamily family : testing::kHeadFamilies)
    for (int seed = 1; seed <= 10; ++seed) {
      SCOPED_TRACE(std::string(testing::HeadFamilyName(family)) + " seed " + std::to_string(seed));
      std::mt19937_64 rng(seed);
      const Head head = testing::RandomCameraHead(family, &rng, 600 + 80 * seed);
      bool prismatic = false, fixed = false, far_alpha = false;
      for (const Joint& j : head.joints()) prismatic = prismatic || j.type == JointType::kPrismatic;
      for (const Link& l : head.links()) {
        fixed = fixed || l.joint < 0;
        const double a = std::abs(l.nominal.alpha);
        far_alpha = far_alpha || (a > DegToRad(15) && std::abs(a - kPi / 2) > DegToRad(15));
      }
      EXPECT_TRUE(far_alpha);
      EXPECT_EQ(prismatic, family == HeadFamily::kSlide);
      EXPECT_EQ(fixed, family != HeadFamily::kSlide);
      EXPECT_EQ(head.cameras()[0].link == head.cameras()[1].link, family == HeadFamily::kParallelRig);
      testing::RandomCaptureOptions o;
      o.frames = 30, o.seed = seed;
      const RandomCapture cap = testing::MakeRandomCapture(head, Eigen::VectorXd::Zero(head.num_errors()), o);
      ASSERT_EQ(cap.data.num_frames(), 30);
      // Cameras look ahead: the board is 0.5-1.5 m from each camera, in front of it.
      KinematicsData kin(head);
      ForwardKinematics(head, head.MidJoints(), nullptr, &kin);
      for (int c = 0; c < head.num_cameras(); ++c) {
        const Eigen::Isometry3d cam = BaseFromCamera(head, kin, c);
        const Eigen::Vector3d p = cam.inverse() * cap.base_from_target.translation();
        EXPECT_GT(p.norm(), 450);
        EXPECT_LT(p.norm(), 1600);
        EXPECT_GT(cam.linear().col(2).x(), 0.8);  // optical axis roughly along the base x (ahead)
      }
      // Joint readings differ from the truth by the encoder noise, and frames spread over the ranges.
      const Eigen::VectorXd sigma = testing::EncoderSigma(head, o);
      for (int j = 0; j < head.num_joints(); ++j) {
        double lo = 1e9, hi = -1e9, ss = 0;
        for (int f = 0; f < cap.data.num_frames(); ++f) {
          lo = std::min(lo, cap.true_joints[f][j]), hi = std::max(hi, cap.true_joints[f][j]);
          ss += std::pow((cap.data.frame_joints[f][j] - cap.true_joints[f][j]) / sigma[j], 2);
        }
        const Joint& jt = head.joints()[j];
        EXPECT_GT(hi - lo, 0.4 * (jt.upper - jt.lower)) << jt.name;
        EXPECT_GT(ss / cap.data.num_frames(), 0.3);
        EXPECT_LT(ss / cap.data.num_frames(), 2.5);
      }
    }
}

// The oracle's null directions move no corner of the exact model (checked by moving the
// parameters along them by a finite amount and reprojecting), its determined directions do,
// and it knows the structural facts every head has: the first link's dθ trades with the target
// (the base frame exists only through the target), the last link of a camera trades with the
// camera mounts, and on a parallel rig the bar's errors trade with the common motion of both mounts.
TEST(EstimabilityOracle, NullDirectionsMoveNoCornerAndKnownGaugesAreFound) {
  for (HeadFamily family : testing::kHeadFamilies) {
    SCOPED_TRACE(testing::HeadFamilyName(family));
    std::mt19937_64 rng(7);
    const Head head = testing::RandomCameraHead(family, &rng, 900);
    testing::RandomCaptureOptions o;
    o.frames = 12, o.seed = 3;
    const RandomCapture cap = testing::MakeRandomCapture(head, DrawTruth(head, DesignTolerance(head), &rng), o);
    for (bool intrinsics : {false, true}) {
      const EstimabilityOracle oracle = testing::ComputeEstimabilityOracle(head, cap, intrinsics);
      EXPECT_GT(oracle.gap, 1e3);
      ASSERT_GT(oracle.null_space.cols(), 0);
      EXPECT_FALSE(oracle.error_estimable[0]);  // dθ of the first link
      if (family == HeadFamily::kParallelRig) {
        for (int p = 0; p < 4; ++p) EXPECT_FALSE(oracle.error_estimable[4 * 2 + p]);
      }
      // Moved by 1e-3 (scaled units) along a null vector, the corners of the exact model move by
      // almost nothing; along a unit scaled parameter they move by 1e-3 (unit column norm).
      RandomCapture moved = cap;
      // The norm of the change of every corner (all stacked), px.
      auto corner_change = [&](const Eigen::VectorXd& y) {
        Eigen::VectorXd x = y.cwiseQuotient(oracle.column_norm);
        moved.link_errors = cap.link_errors + x.head(head.num_errors());
        KinematicsData kin(head);
        double sum = 0;
        for (size_t i = 0; i < cap.data.observations.size(); ++i) {
          const CornerObservation& ob = cap.data.observations[i];
          ForwardKinematics(head, cap.true_joints[ob.frame], &moved.link_errors, &kin);
          const int nl = head.num_errors(), nc = head.num_cameras();
          auto motion = [&](int at) {
            Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
            const Eigen::Vector3d w = x.segment<3>(at + 3);
            if (w.norm() > 0) d.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
            d.translation() = x.segment<3>(at);
            return d;
          };
          CameraIntrinsics k = cap.intrinsics[ob.camera];
          if (intrinsics) {
            auto a = k.ToArray();
            for (int q = 0; q < kIntrinsicsSize; ++q) a[q] += x[nl + 6 * nc + 6 + kIntrinsicsSize * ob.camera + q];
            k = CameraIntrinsics::FromArray(a.data(), k.width, k.height);
          }
          Eigen::Vector2d a, b;
          testing::ExactPixel(kin.base_from_link[head.cameras()[ob.camera].link],
                              cap.link_from_camera[ob.camera] * motion(nl + 6 * ob.camera),
                              motion(nl + 6 * nc) * cap.base_from_target, k, ob.target_point, &a);
          ForwardKinematics(head, cap.true_joints[ob.frame], &cap.link_errors, &kin);
          testing::ExactPixel(kin.base_from_link[head.cameras()[ob.camera].link], cap.link_from_camera[ob.camera],
                              cap.base_from_target, cap.intrinsics[ob.camera], ob.target_point, &b);
          sum += (a - b).squaredNorm();
        }
        return std::sqrt(sum);
      };
      for (int n = 0; n < oracle.null_space.cols(); ++n) EXPECT_LT(corner_change(1e-3 * oracle.null_space.col(n)), 1e-7);
      for (int k = 0; k < oracle.num_parameters; ++k)
        EXPECT_NEAR(corner_change(1e-3 * Eigen::VectorXd::Unit(oracle.num_parameters, k)), 1e-3, 2e-5) << k;
      int determined = 0;
      for (int k = 0; k < head.num_errors(); ++k) determined += oracle.error_estimable[k];
      EXPECT_GT(determined, 0);
      std::printf("%s %s: %d parameters, %ld null directions, %d of %d link errors estimable alone, %ld estimable "
                  "link combinations, gap %.1e\n",
                  head.name().c_str(), intrinsics ? "intrinsics" : "fixed-K", oracle.num_parameters,
                  oracle.null_space.cols(), determined, head.num_errors(), oracle.EstimableLinkCombinations().cols(),
                  oracle.gap);
    }
  }
}

// 144 identifications, about a minute: in the quick suite.
TEST(VerdictStatistics, ReducedGrid) { RunGrid(4, {12, 24, 45}); }

// 1080 identifications, 3 families × 30 seeds: label `slow`.
TEST(VerdictStatistics, FullGridSlow) { RunGrid(30, {12, 24, 45}); }

}  // namespace
}  // namespace avs
