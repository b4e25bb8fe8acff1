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

#include "calib/as_built.h"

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

// The directions corner observations cannot see on TRICLOPS, counted from its structure: the
// base frame exists only through the target, so the pan link's dθ and dd (a rotation about and
// a translation along the first joint axis) trade with the target pose (2); each camera's last
// link carries that camera alone and its four errors trade with the camera's mount (4 each).
int ExpectedTriclopsNullity() { return 2 + 4 * Triclops().num_cameras(); }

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
  EXPECT_EQ(static_cast<int>(r.before.resolved.size()), ExpectedTriclopsNullity());
  // Every link error off those directions is measured on its own: 4 per link minus the nullity.
  EXPECT_EQ(std::count(r.measured.begin(), r.measured.begin() + Triclops().num_errors(), true),
            Triclops().num_errors() - ExpectedTriclopsNullity());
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
  EXPECT_EQ(static_cast<int>(r.before.resolved.size()), ExpectedTriclopsNullity());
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
  ASSERT_GE(r.warnings.size(), 2u);
  EXPECT_EQ(std::count_if(r.warnings.begin(), r.warnings.end(),
                          [](const std::string& w) { return w.find("sees no tag") != std::string::npos; }), 2);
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

// TRICLOPS with a fixed offset link between tilt and each vergence link (θ, d, r, α all away from
// 0 and ±90°): the offset link's errors and the vergence link's trade with each other, so null
// directions mix link errors of several links, as on heads with non-intersecting axes.
const Head& OffsetTriclops() {
  static const Head head = [] {
    const Head& t = Triclops();
    std::vector<Link> links;
    for (const Link& l : t.links()) links.push_back(l);
    std::vector<Link> out = {links[0], links[1], links[2]};
    for (int side = 0; side < 2; ++side) {
      Link off;
      off.name = side ? "oR" : "oL";
      off.parent = 1 + side;
      off.joint = -1;
      off.nominal = {DegToRad(2.0), 3.0, 4.0, DegToRad(3.0)};
      out.push_back(off);
    }
    for (int side = 0; side < 2; ++side) {
      Link v = links[3 + side];
      v.parent = 3 + side;
      out.push_back(v);
    }
    std::vector<Camera> cams = t.cameras();
    for (Camera& c : cams) c.link = c.link + 2;
    return Head("offset-triclops", t.joints(), out, cams);
  }();
  return head;
}

// The exact corner model, written here (ForwardKinematics of the head with the errors, the mount
// and target corrections, Project): its central-difference Jacobian over link errors, mounts and
// target at x, column-scaled; returns the orthonormal null space (scaled coordinates) and scales.
void IndependentNullSpace(const IdentificationResult& r, const CaptureData& data, Eigen::MatrixXd* null_space,
                          Eigen::VectorXd* scale) {
  const Head& head = *data.head;
  const IdentifyLayout& layout = r.layout;
  const int n = layout.TargetOffset() + 6;
  auto corner = [&](const Eigen::VectorXd& x, const CornerObservation& o) {
    std::vector<Eigen::Isometry3d> mounts;
    for (int c = 0; c < head.num_cameras(); ++c)
      mounts.push_back(head.cameras()[c].link_from_camera * PoseFromBlock(x.data() + layout.MountOffset(c)));
    const Head h = head.WithErrors(x.head(head.num_errors()), mounts);
    KinematicsData kin(h);
    ForwardKinematics(h, data.frame_joints[o.frame], nullptr, &kin);
    const Eigen::Vector3d pb = PoseFromBlock(x.data() + layout.TargetOffset()) * (r.start_base_from_target * o.target_point);
    return Project(data.intrinsics[o.camera], BaseFromCamera(h, kin, o.camera).inverse() * pb);
  };
  const Eigen::VectorXd x0 = r.estimate.head(n);
  std::vector<int> rows;
  for (size_t i = 0; i < data.observations.size(); i += 3) rows.push_back(static_cast<int>(i));
  Eigen::MatrixXd j(2 * rows.size(), n);
  for (int k = 0; k < n; ++k) {
    const double h = layout.IsLinkError(k) ? (DhIsAngular(k % 4) ? 1e-6 : 1e-4) : ((k - layout.MountOffset(0)) % 6 < 3 ? 1e-4 : 1e-6);
    Eigen::VectorXd xp = x0, xm = x0;
    xp[k] += h, xm[k] -= h;
    for (size_t i = 0; i < rows.size(); ++i) {
      const CornerObservation& o = data.observations[rows[i]];
      j.block<2, 1>(2 * i, k) = (corner(xp, o) - corner(xm, o)) / (2 * h);
    }
  }
  *scale = j.colwise().norm().transpose();
  const Eigen::MatrixXd js = j * scale->cwiseInverse().asDiagonal();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(js, Eigen::ComputeThinV);
  const Eigen::VectorXd sv = svd.singularValues();
  int rank = 0;
  for (int i = 0; i < sv.size(); ++i)
    if (sv[i] > 1e-6 * sv[0]) ++rank;
  *null_space = svd.matrixV().rightCols(n - rank);
}

TEST(Identify, MixedNullDirectionsNothingUnestimableIsMeasured) {
  testing::SyntheticOptions so;
  so.seed = 17;
  so.frames = 40;
  so.joint_noise = DegToRad(0.01);
  const auto cap = testing::MakeSyntheticCapture(OffsetTriclops(), so);
  IdentifyOptions opt;
  opt.joint_noise = Eigen::VectorXd::Constant(OffsetTriclops().num_joints(), so.joint_noise);
  const IdentificationResult r = IdentifyHead(cap.data, opt);
  ASSERT_TRUE(r.converged) << r.message;
  Eigen::MatrixXd null_space;
  Eigen::VectorXd scale;
  IndependentNullSpace(r, cap.data, &null_space, &scale);
  const int ng = static_cast<int>(scale.size());
  std::printf("independent null space: %d directions; estimability: %d weak; %d combinations\n",
              static_cast<int>(null_space.cols()), r.estimability.weak_dimension(), static_cast<int>(r.combinations.size()));
  // The mixing is real: some null direction moves link errors of two different links.
  bool mixed = false;
  for (int d = 0; d < null_space.cols(); ++d) {
    std::set<int> links;
    for (int k = 0; k < OffsetTriclops().num_errors(); ++k)
      if (std::abs(null_space(k, d)) > 0.05) links.insert(k / 4);
    mixed = mixed || links.size() >= 2;
  }
  EXPECT_TRUE(mixed);
  // A functional c is estimable iff c̃ = D⁻¹c has no component in the null space (relative).
  auto null_part = [&](const Eigen::VectorXd& c) {
    const Eigen::VectorXd ct = c.head(ng).cwiseQuotient(scale);
    return (null_space.transpose() * ct).norm() / ct.norm();
  };
  const int n = r.layout.size();
  int measured_links = 0;
  for (int i = 0; i < ng; ++i) {
    const double part = null_part(Eigen::VectorXd::Unit(n, i));
    if (r.measured[i]) {
      EXPECT_LT(part, 1e-3) << r.layout.labels[i] << " is printed as measured but is not estimable";
      measured_links += r.layout.IsLinkError(i);
    } else if (r.layout.IsLinkError(i)) {
      EXPECT_GT(part, 1e-3) << r.layout.labels[i] << " is estimable but not reported as measured";
    }
  }
  EXPECT_GT(measured_links, 0);
  ASSERT_FALSE(r.combinations.empty());
  double sum = 0;
  for (const EstimableCombination& c : r.combinations) {
    const Eigen::VectorXd v = c.Vector(n);
    EXPECT_LT(null_part(v), 1e-3) << c.Describe(r.layout.labels);
    const double truth = v.head(OffsetTriclops().num_errors()).dot(cap.link_errors);
    const double z = (c.value - truth) / c.sigma;
    std::printf("  %-70s z = %+.2f\n", c.Describe(r.layout.labels).c_str(), z);
    EXPECT_LE(std::abs(z), 3.0) << c.Describe(r.layout.labels);
    sum += z * z;
  }
  std::string log;
  EXPECT_EQ(CountBeyond(r, cap.link_errors, 3.0, &log), 0) << log;
  std::printf("combination z rms %.2f over %zu\n", std::sqrt(sum / r.combinations.size()), r.combinations.size());
}

// fix and prior present the same data: measured flags, values, σ, combinations and every verdict
// are identical; only unmeasured parameters may be shown differently. (Identical up to rounding:
// two runs of the same Ceres solve differ in the last bits, Ceres orders blocks by address.)
TEST(Identify, PriorGaugeGivesTheSameMeasuredValuesAndVerdicts) {
  for (const Head* head : {&Triclops(), &OffsetTriclops()}) {
    testing::SyntheticOptions so;
    so.seed = 23;
    so.frames = 24;
    so.joint_noise = DegToRad(0.01);
    const auto cap = testing::MakeSyntheticCapture(*head, so);
    IdentifyOptions opt;
    opt.joint_noise = Eigen::VectorXd::Constant(head->num_joints(), so.joint_noise);
    const IdentificationResult fix = IdentifyHead(cap.data, opt);
    opt.gauge = GaugeMode::kPrior;
    // A plan-like tolerance: 0.8° and 0.005 in on every error.
    opt.link_error_tolerance.resize(head->num_errors());
    for (int k = 0; k < head->num_errors(); ++k) opt.link_error_tolerance[k] = DhIsAngular(k % 4) ? DegToRad(0.8) : 0.127;
    const IdentificationResult prior = IdentifyHead(cap.data, opt);
    ASSERT_EQ(fix.measured, prior.measured);
    bool presented_differently = false;
    for (int i = 0; i < fix.layout.size(); ++i) {
      if (fix.measured[i]) {
        EXPECT_NEAR(fix.estimate[i], prior.estimate[i], 1e-9 * fix.sigma[i]) << fix.layout.labels[i];
        EXPECT_NEAR(fix.sigma[i], prior.sigma[i], 1e-9 * fix.sigma[i]) << fix.layout.labels[i];
      } else {
        presented_differently = presented_differently || fix.estimate[i] != prior.estimate[i];
      }
    }
    EXPECT_TRUE(presented_differently);
    ASSERT_EQ(fix.combinations.size(), prior.combinations.size());
    for (size_t c = 0; c < fix.combinations.size(); ++c) {
      EXPECT_EQ(fix.combinations[c].terms.size(), prior.combinations[c].terms.size());
      EXPECT_NEAR(fix.combinations[c].value, prior.combinations[c].value, 1e-9 * fix.combinations[c].sigma);
      EXPECT_NEAR(fix.combinations[c].sigma, prior.combinations[c].sigma, 1e-9 * fix.combinations[c].sigma);
    }
    TolerancePlan plan;
    PlanPart part;
    part.name = "all";
    for (int l = 0; l < head->num_links(); ++l) part.links.push_back(l);
    for (int p = 0; p < 4; ++p) part.features[p].tolerance = opt.link_error_tolerance[p];
    plan.parts.push_back(part);
    const CheckReport a = CheckAsBuilt(*head, MakeAsBuiltBlock(fix, "fix"), plan, 0.95);
    const CheckReport b = CheckAsBuilt(*head, MakeAsBuiltBlock(prior, "prior"), plan, 0.95);
    ASSERT_EQ(a.lines.size(), b.lines.size());
    for (size_t i = 0; i < a.lines.size(); ++i) EXPECT_EQ(a.lines[i].verdict, b.lines[i].verdict);
    EXPECT_EQ(a.parts[0].verdict, b.parts[0].verdict);
    EXPECT_NEAR(a.parts[0].distance, b.parts[0].distance, 1e-9 * (1 + a.parts[0].distance));
  }
}

// Honest σ with encoder noise at few frames and with the intrinsics estimated: the normalised
// errors of every measured link error and combination have RMS in 0.8-1.25 over 20 seeds.
TEST(Identify, SlowNormalisedErrorsWithEncoderNoiseAtFewFrames) {
  struct Config { int frames; bool intrinsics; bool given; };
  for (const Config cfg : {Config{12, false, true}, Config{24, false, true}, Config{24, true, true}, Config{24, false, false}}) {
    double sum = 0;
    int count = 0, beyond3 = 0, untrusted = 0;
    for (uint64_t seed = 300; seed < 320; ++seed) {
      testing::SyntheticOptions so;
      so.seed = seed;
      so.frames = cfg.frames;
      so.tag_rows = 5, so.tag_cols = 6;
      so.joint_noise = DegToRad(0.01);
      auto cap = testing::MakeSyntheticCapture(Triclops(), so);
      IdentifyOptions opt;
      if (cfg.given) opt.joint_noise = Eigen::VectorXd::Constant(Triclops().num_joints(), so.joint_noise);
      opt.estimate_intrinsics = cfg.intrinsics;
      const IdentificationResult r = IdentifyHead(cap.data, opt);
      ASSERT_TRUE(r.converged) << seed;
      untrusted += !r.noise.trusted;
      const int n = r.layout.size();
      for (int i = 0; i < Triclops().num_errors(); ++i) {
        if (!r.measured[i]) continue;
        const double z = (r.estimate[i] - cap.link_errors[i]) / r.sigma[i];
        sum += z * z, ++count, beyond3 += std::abs(z) > 3;
      }
      for (const EstimableCombination& c : r.combinations) {
        const double z = (c.value - c.Vector(n).head(Triclops().num_errors()).dot(cap.link_errors)) / c.sigma;
        sum += z * z, ++count, beyond3 += std::abs(z) > 3;
      }
    }
    const double rms = std::sqrt(sum / count);
    std::printf("%d frames%s, joint noise %s: normalised-error RMS %.3f over %d values (%d beyond 3 sigma), %d untrusted\n",
                cfg.frames, cfg.intrinsics ? " + intrinsics" : "", cfg.given ? "given" : "estimated", rms, count, beyond3, untrusted);
    EXPECT_GT(rms, 0.8);
    EXPECT_LT(rms, 1.25);
  }
}

}  // namespace
}  // namespace avs
