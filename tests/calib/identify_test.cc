// Identification on synthetic TRICLOPS observations (datasets/heads/triclops.yaml, plan-1 sized
// errors, a 6×8-tag target 0.9 m ahead, 50 joint configurations, 0.3 px noise).
#include "calib/identify.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

#include "model/io/plan_file.h"
#include "model/kinematics.h"
#include "model/triangulation.h"

#include <map>
#include <set>

#include "identify_synthetic.h"
#include "model/io/head_file.h"

namespace avs {
namespace {

const Head& Triclops() {
  static const io::HeadFile file = io::LoadHeadFile("datasets/heads/triclops.yaml");
  return file.head;
}

int CountBeyond(const IdentificationResult& r, const Eigen::VectorXd& truth, double k, std::string* log) {
  int bad = 0;
  for (int i = 0; i < truth.size(); ++i) {
    if (!r.measured[i]) continue;
    const double z = (r.estimate[i] - truth[i]) / r.sigma[i];
    if (std::abs(z) > k) {
      ++bad;
      *log += r.layout.labels[i] + " z=" + std::to_string(z) + "\n";
    }
  }
  return bad;
}

TEST(Identify, TriclopsWithin3SigmaAndNamesTheGauge) {
  testing::SyntheticOptions so;
  so.seed = 5;
  const auto cap = testing::MakeSyntheticCapture(Triclops(), so);
  IdentifyOptions opt;
  const IdentificationResult r = IdentifyHead(cap.data, opt);
  std::printf("%s\n%s", r.message.c_str(), r.before.Describe(r.layout.labels).c_str());
  std::printf("gauge: %s\n", r.gauge_resolution.c_str());
  std::printf("noise: px %.4f (red %.1f) joints %g %g %g %g (red %g %g %g %g) %s\n", r.noise.pixel_sigma, r.noise.pixel_redundancy,
              r.noise.joint_sigma[0], r.noise.joint_sigma[1], r.noise.joint_sigma[2], r.noise.joint_sigma[3],
              r.noise.joint_redundancy[0], r.noise.joint_redundancy[1], r.noise.joint_redundancy[2], r.noise.joint_redundancy[3],
              r.message.c_str());
  std::printf("after: %s", r.after.Describe(r.layout.labels).c_str());
  ASSERT_TRUE(r.converged);
  std::string log;
  EXPECT_EQ(CountBeyond(r, cap.link_errors, 3.0, &log), 0) << log;
  for (int i = 0; i < Triclops().num_errors(); ++i)
    if (r.measured[i])
      std::printf("%-12s true %+.6f est %+.6f sigma %.6f\n", r.layout.labels[i].c_str(), cap.link_errors[i], r.estimate[i], r.sigma[i]);
  EXPECT_NEAR(r.rms_after, so.noise, 0.03);
  EXPECT_EQ(r.before.resolved.size(), 10u);
}


// Over 20 seeds the normalised errors (x̂ − x)/σ of the identifiable link errors have RMS ≈ 1:
// the σ are honest.
TEST(Identify, NormalisedErrorsHaveUnitRms) {
  double sum = 0;
  int count = 0, beyond3 = 0;
  for (uint64_t seed = 100; seed < 120; ++seed) {
    testing::SyntheticOptions so;
    so.seed = seed;
    so.frames = 30;
    so.tag_rows = 5, so.tag_cols = 6;
    const auto cap = testing::MakeSyntheticCapture(Triclops(), so);
    const IdentificationResult r = IdentifyHead(cap.data, IdentifyOptions{});
    ASSERT_TRUE(r.converged) << seed;
    for (int i = 0; i < Triclops().num_errors(); ++i) {
      if (!r.measured[i]) continue;
      const double z = (r.estimate[i] - cap.link_errors[i]) / r.sigma[i];
      sum += z * z, ++count, beyond3 += std::abs(z) > 3;
    }
  }
  const double rms = std::sqrt(sum / count);
  std::printf("normalised-error RMS over 20 seeds, %d values: %.3f (%d beyond 3 sigma)\n", count, rms, beyond3);
  EXPECT_GT(rms, 0.8);
  EXPECT_LT(rms, 1.25);
}

struct HeldOutError {
  double identified = 0, truth = 0, nominal = 0;  // RMS mm
  int points = 0;
};

// Triangulates every held-out corner seen by both cameras with three models and compares it,
// in the target frame, with the true corner.
HeldOutError Triangulation(const testing::SyntheticCapture& cap, const IdentificationResult& r) {
  const Head& nominal = Triclops();
  const Head identified = r.CompensatedHead(nominal);
  const Head truth = nominal.WithErrors(cap.link_errors, cap.link_from_camera);
  const CameraIntrinsics& in = cap.held_out.intrinsics[0];
  const cv::Matx33d k(in.fx, 0, in.cx, 0, in.fy, in.cy, 0, 0, 1);
  const std::vector<double> dist = {in.k1, in.k2, in.p1, in.p2, in.k3};
  // Start target pose of the nominal model: what the nominal head would use (solvePnP).
  const Eigen::Isometry3d nominal_target = StartTargetPose(cap.data);
  HeldOutError e;
  double s_id = 0, s_tr = 0, s_no = 0;
  for (int f = 0; f < cap.held_out.num_frames(); ++f) {
    std::map<std::pair<int, int>, std::array<const CornerObservation*, 2>> both;
    for (const CornerObservation& o : cap.held_out.observations)
      if (o.frame == f) both[{o.tag_id, o.corner}][o.camera] = &o;
    struct Model { const Head* head; Eigen::Isometry3d target; double* sum; };
    for (const auto& [key, pair] : both) {
      if (!pair[0] || !pair[1]) continue;
      ++e.points;
      for (Model mdl : {Model{&identified, r.base_from_target, &s_id}, Model{&truth, cap.base_from_target, &s_tr},
                        Model{&nominal, nominal_target, &s_no}}) {
        KinematicsData kin(*mdl.head);
        ForwardKinematics(*mdl.head, cap.held_out.frame_joints[f], nullptr, &kin);
        CameraView views[2];
        for (int c = 0; c < 2; ++c) {
          std::vector<cv::Point2d> src = {{pair[c]->pixel.x(), pair[c]->pixel.y()}}, dst;
          cv::undistortPoints(src, dst, k, dist);
          views[c].camera_from_base = CameraFromBase(BaseFromCamera(*mdl.head, kin, c));
          views[c].focal_length = 1;
          views[c].image_point = Eigen::Vector2d(dst[0].x, dst[0].y);
        }
        const avs::Triangulation t = Triangulate(views, 2);
        const Eigen::Vector3d x = mdl.target.inverse() * t.point;
        *mdl.sum += (x - pair[0]->target_point).squaredNorm();
      }
    }
  }
  e.identified = std::sqrt(s_id / e.points);
  e.truth = std::sqrt(s_tr / e.points);
  e.nominal = std::sqrt(s_no / e.points);
  return e;
}

TEST(Identify, HeldOutTriangulationNearTheTrueModel) {
  testing::SyntheticOptions so;
  so.seed = 21;
  so.frames = 40;
  so.held_out_frames = 12;
  const auto cap = testing::MakeSyntheticCapture(Triclops(), so);
  const IdentificationResult r = IdentifyHead(cap.data, IdentifyOptions{});
  ASSERT_TRUE(r.converged);
  const HeldOutError e = Triangulation(cap, r);
  std::printf("held-out triangulation RMS over %d corners: identified %.3f mm, true %.3f mm (ratio %.3f), "
              "nominal %.3f mm\n", e.points, e.identified, e.truth, e.identified / e.truth, e.nominal);
  ASSERT_GT(e.points, 100);
  EXPECT_LE(e.identified, 1.2 * e.truth);
  EXPECT_GT(e.nominal, e.identified);
}

TEST(Identify, OutliersAreDownWeightedAndNamed) {
  for (LossKind loss : {LossKind::kHuber, LossKind::kCauchy}) {
    testing::SyntheticOptions so;
    so.seed = 31;
    so.outlier_fraction = 0.05;
    const auto cap = testing::MakeSyntheticCapture(Triclops(), so);
    IdentifyOptions opt;
    opt.loss = loss;
    const IdentificationResult r = IdentifyHead(cap.data, opt);
    ASSERT_TRUE(r.converged);
    std::string log;
    EXPECT_EQ(CountBeyond(r, cap.link_errors, 3.0, &log), 0) << LossKindName(loss) << "\n" << log;
    std::set<int> flagged;
    for (const ObservationFlag& f : r.down_weighted) flagged.insert(f.observation);
    int moved = 0, named = 0, false_alarms = 0;
    for (size_t i = 0; i < cap.outlier.size(); ++i) {
      moved += cap.outlier[i];
      named += cap.outlier[i] && flagged.count(static_cast<int>(i));
      false_alarms += !cap.outlier[i] && flagged.count(static_cast<int>(i));
    }
    std::printf("%s: %d corners moved, %d of them named, %d others flagged; RMS %.3f px, sigma %.3f px\n",
                LossKindName(loss), moved, named, false_alarms, r.rms_after, r.residual_sigma);
    EXPECT_EQ(named, moved);
    EXPECT_LT(false_alarms, 0.01 * cap.outlier.size());
  }
}

TEST(Identify, AutodiffAndNumericSolvesAgreeWithAnalytic) {
  testing::SyntheticOptions so;
  so.seed = 41;
  so.frames = 20;
  so.tag_rows = 4, so.tag_cols = 5;
  const auto cap = testing::MakeSyntheticCapture(Triclops(), so);
  IdentifyOptions opt;
  const IdentificationResult a = IdentifyHead(cap.data, opt);
  for (JacobianKind kind : {JacobianKind::kAutodiff, JacobianKind::kNumeric}) {
    opt.jacobian = kind;
    const IdentificationResult b = IdentifyHead(cap.data, opt);
    ASSERT_TRUE(b.converged);
    for (int i = 0; i < a.layout.size(); ++i)
      if (a.measured[i]) {
        EXPECT_LT(std::abs(a.estimate[i] - b.estimate[i]), 1e-3 * a.sigma[i]) << a.layout.labels[i];
      }
  }
}

TEST(Identify, PriorAtTheDesignTolerance) {
  const auto plans = io::LoadPlanFile("datasets/plans/triclops-table1.yaml", Triclops());
  testing::SyntheticOptions so;
  so.seed = 51;
  so.frames = 30;
  const auto cap = testing::MakeSyntheticCapture(Triclops(), so);
  IdentifyOptions opt;
  opt.gauge = GaugeMode::kPrior;
  opt.link_error_tolerance = plans.Find("1")->ToleranceVector(Triclops());
  const IdentificationResult r = IdentifyHead(cap.data, opt);
  ASSERT_TRUE(r.converged);
  EXPECT_NE(r.gauge_resolution.find("prior"), std::string::npos);
  EXPECT_EQ(r.before.resolved.size(), 10u);
  std::string log;
  EXPECT_EQ(CountBeyond(r, cap.link_errors, 3.0, &log), 0) << log;
  for (int i : r.before.resolved) EXPECT_TRUE(std::isnan(r.sigma[i])) << r.layout.labels[i];
}

TEST(Identify, EstimatesIntrinsicsJointly) {
  testing::SyntheticOptions so;
  so.seed = 61;
  auto cap = testing::MakeSyntheticCapture(Triclops(), so);
  const CameraIntrinsics truth = cap.data.intrinsics[0];
  for (CameraIntrinsics& c : cap.data.intrinsics) c.fx += 6, c.fy -= 4, c.cx += 3, c.k1 = 0, c.k2 = 0;
  IdentifyOptions opt;
  opt.estimate_intrinsics = true;
  const IdentificationResult r = IdentifyHead(cap.data, opt);
  ASSERT_TRUE(r.converged);
  std::printf("%s", r.before.Describe(r.layout.labels).c_str());
  std::string log;
  EXPECT_EQ(CountBeyond(r, cap.link_errors, 3.0, &log), 0) << log;
  EXPECT_NEAR(r.intrinsics[0].fx, truth.fx, 4 * r.sigma[r.layout.IntrinsicsOffset(0)]);
  EXPECT_NEAR(r.rms_after, so.noise, 0.03);
}

TEST(Identify, TooFewFramesNamesWhatCannotBeDetermined) {
  testing::SyntheticOptions so;
  so.seed = 71;
  so.frames = 1;
  const auto cap = testing::MakeSyntheticCapture(Triclops(), so);
  try {
    IdentifyHead(cap.data, IdentifyOptions{});
    FAIL() << "expected an IdentifyError";
  } catch (const IdentifyError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot determine"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("mount["), std::string::npos) << e.what();
  }
}

TEST(Identify, ReportsViewsWithoutTagsAndCamerasThatSeeNothing) {
  testing::SyntheticOptions so;
  so.seed = 81;
  so.frames = 30;
  auto cap = testing::MakeSyntheticCapture(Triclops(), so);
  auto& obs = cap.data.observations;
  obs.erase(std::remove_if(obs.begin(), obs.end(), [](const CornerObservation& o) { return o.frame < 2 && o.camera == 1; }), obs.end());
  const IdentificationResult r = IdentifyHead(cap.data, IdentifyOptions{});
  ASSERT_EQ(r.warnings.size(), 2u);
  EXPECT_NE(r.warnings[0].find("frame f0: camera 'right' sees no tag"), std::string::npos) << r.warnings[0];
  obs.erase(std::remove_if(obs.begin(), obs.end(), [](const CornerObservation& o) { return o.camera == 1; }), obs.end());
  try {
    IdentifyHead(cap.data, IdentifyOptions{});
    FAIL() << "expected an IdentifyError";
  } catch (const IdentifyError& e) {
    EXPECT_NE(std::string(e.what()).find("mount[right] cannot be determined"), std::string::npos) << e.what();
  }
}

TEST(Identify, NoConvergenceIsReported) {
  testing::SyntheticOptions so;
  so.seed = 91;
  so.frames = 20;
  const auto cap = testing::MakeSyntheticCapture(Triclops(), so);
  IdentifyOptions opt;
  opt.max_iterations = 1;
  const IdentificationResult r = IdentifyHead(cap.data, opt);
  EXPECT_FALSE(r.converged);
  EXPECT_NE(r.message.find("did not converge"), std::string::npos);
}

}  // namespace
}  // namespace avs
