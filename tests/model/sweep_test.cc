#include "model/sweep.h"
#include "model/sensitivity.h"

#include <gtest/gtest.h>

#include "model/io/head_file.h"
#include "model/io/plan_file.h"
#include "model/units.h"
#include "tests/model/random_head.h"

namespace avs {
namespace {

struct Study {
  io::HeadFile hf = io::LoadHeadFile("datasets/heads/triclops.yaml");
  io::PlanFile plans = io::LoadPlanFile("datasets/plans/triclops-table1.yaml", hf.head);
  SweepDomain Coarse() const {
    SweepDomain d = *hf.study;
    d.axes[0].step = DegToRad(4);
    d.axes[1].step = DegToRad(4);
    return d;
  }
};

TEST(SweepDomain, GridIncludesBothEndsAndCountsConfigurations) {
  SweepAxis a;
  a.lower = -1;
  a.upper = 1.05;
  a.step = 0.5;
  const std::vector<double> v = SweepDomain::AxisValues(a);
  ASSERT_EQ(v.size(), 6u);  // -1, -0.5, 0, 0.5, 1, 1.05
  EXPECT_DOUBLE_EQ(v.back(), 1.05);
  Study s;
  const SweepDomain& d = *s.hf.study;
  // tilt −65.3..27.5 step 0.5: 186 steps + the end = 187; vergence −44..44 step 0.5: 177.
  EXPECT_EQ(d.NumConfigurations(), 187u * 177u);
}

TEST(SweepDomain, PathMovesEveryAxisTogether) {
  Study s;
  SweepDomain d = *s.hf.study;
  d.kind = SweepDomain::Kind::kPath;
  d.path_steps = 11;
  Eigen::VectorXd axis, q;
  d.Configuration(0, &axis, &q);
  EXPECT_NEAR(axis[0], d.axes[0].lower, 1e-15);
  d.Configuration(10, &axis, &q);
  EXPECT_NEAR(axis[1], d.axes[1].upper, 1e-15);
  const int vl = s.hf.head.FindJoint("verge_left"), vr = s.hf.head.FindJoint("verge_right");
  EXPECT_NEAR(q[vl], -axis[1], 1e-15);  // the coupling of the study's vergence axis
  EXPECT_NEAR(q[vr], axis[1], 1e-15);
}

// The column records (RecordTable): inputs with different modes in one RunSweeps each read
// what a sweep of their own gives, absent modes read 0, a real head's failed rays change only
// that input's status, and a copy of a result outlives the others (shared storage).
TEST(Sweep, RecordColumnsMatchSeparateSweepsAndOutliveTheirSiblings) {
  Study s;
  const SweepDomain d = s.Coarse();
  const Eigen::VectorXd t = s.plans.plans[0].ToleranceVector(s.hf.head);
  Head built = s.hf.head.WithErrors(0.5 * t);
  std::vector<SweepInput> inputs(3);
  inputs[0].fixed_errors = t;                 // paper only
  inputs[1].tolerances = t;                   // RSS and worst
  inputs[2].true_head = &built;               // a real head: its own status column
  inputs[2].covariance = Eigen::MatrixXd::Identity(t.size(), t.size()) * 1e-6;
  SweepOptions o;
  o.threads = 2;
  SweepResult kept;
  {
    const std::vector<SweepResult> all = RunSweeps(s.hf.head, d, inputs, o);
    kept = all[2];
  }
  for (size_t p = 0; p < inputs.size(); ++p) {
    const SweepResult alone = RunSweep(s.hf.head, d, inputs[p], o);
    const SweepResult together = p == 2 ? kept : RunSweeps(s.hf.head, d, inputs, o)[p];
    ASSERT_EQ(alone.records.size(), d.NumConfigurations() * d.NumPoints());
    ASSERT_EQ(together.records.size(), alone.records.size());
    size_t i = 0;
    for (const ConfigurationRecord& x : together.records) {
      const ConfigurationRecord y = alone.records[i];
      ASSERT_EQ(x.configuration, i / d.NumPoints());
      EXPECT_EQ(x.status, y.status) << p << " " << i;
      EXPECT_EQ(x.nominal_point, y.nominal_point);
      EXPECT_EQ(x.fixed_error, y.fixed_error);
      EXPECT_EQ(x.worst, y.worst);
      EXPECT_EQ(x.rss, y.rss);
      EXPECT_EQ(x.covariance_rms, y.covariance_rms);
      EXPECT_EQ(x.mc_mean, 0);
      if (p == 0) {
        EXPECT_EQ(x.rss, 0);
      }
      if (p == 1) {
        EXPECT_EQ(x.fixed_error, Eigen::Vector3d::Zero());
      }
      EXPECT_EQ(together.records.status(i), x.status);
      ++i;
    }
    EXPECT_EQ(i, alone.records.size());
  }
}

// The same bytes on 1 and 2 threads, Monte Carlo included.
TEST(Sweep, ResultsDoNotDependOnThreads) {
  Study s;
  const SweepDomain d = s.Coarse();
  SweepInput in;
  in.fixed_errors = s.plans.plans[0].ToleranceVector(s.hf.head);
  in.tolerances = in.fixed_errors;
  SweepOptions o;
  o.monte_carlo.samples = 20;
  o.monte_carlo.seed = 5;
  o.threads = 1;
  const SweepResult one = RunSweep(s.hf.head, d, in, o);
  o.threads = 2;
  const SweepResult two = RunSweep(s.hf.head, d, in, o);
  ASSERT_EQ(one.records.size(), two.records.size());
  for (size_t i = 0; i < one.records.size(); ++i) {
    EXPECT_EQ(one.records[i].fixed_error, two.records[i].fixed_error);
    EXPECT_EQ(one.records[i].worst, two.records[i].worst);
    EXPECT_EQ(one.records[i].mc_percentile, two.records[i].mc_percentile);
  }
  EXPECT_EQ(one.monte_carlo.max_rel, two.monte_carlo.max_rel);
}

// Mode relations that must hold at every configuration: |E_paper| ≤ worst ≤ Σ|g_k t_k|,
// RSS ≤ worst (RSS² is the mean of |Σ s_k g_k t_k|² over random signs, never above the maximum),
// and a Monte Carlo sample can never beat the exact worst case of the linear model.
TEST(Sweep, ModesAreOrdered) {
  Study s;
  const SweepDomain d = s.Coarse();
  SweepInput in;
  in.fixed_errors = s.plans.plans[3].ToleranceVector(s.hf.head);
  in.tolerances = in.fixed_errors;
  SweepOptions o;
  o.monte_carlo.samples = 50;
  const SweepResult r = RunSweep(s.hf.head, d, in, o);
  ASSERT_GT(r.coverage.valid, 50u);
  DepthErrorWorkspace ws(s.hf.head);
  Eigen::VectorXd axis, q;
  for (const ConfigurationRecord& rec : r.records) {
    if (rec.status != PointStatus::kOk) continue;
    // Σ_k |g_k t_k| from the gradient, summed here column by column.
    d.Configuration(rec.configuration, &axis, &q);
    Triangulation tri;
    ASSERT_EQ(NominalStudyPoint(s.hf.head, d, rec.point, q, &ws, true, &tri), PointStatus::kOk);
    double sum_of_norms = 0;
    for (int k = 0; k < ws.gradient.cols(); ++k) sum_of_norms += (ws.gradient.col(k) * in.tolerances[k]).norm();
    EXPECT_LE(rec.fixed_error.norm(), rec.worst * (1 + 1e-12));
    EXPECT_LE(rec.rss, rec.worst * (1 + 1e-12));
    EXPECT_LE(rec.worst, sum_of_norms * (1 + 1e-12));
    EXPECT_LE(rec.mc_max, rec.worst * (1 + 1e-12));
  }
}

// First-order minus exact shrinks as O(tol²) over the whole TRICLOPS sweep: half the
// tolerances, a quarter of the largest difference.
TEST(Sweep, FirstOrderMinusExactIsSecondOrder) {
  Study s;
  const SweepDomain d = s.Coarse();
  auto largest_gap = [&](double scale) {
    SweepInput in;
    in.fixed_errors = scale * s.plans.plans[0].ToleranceVector(s.hf.head);
    SweepOptions o;
    o.worst = false;
    o.model = ErrorModel::kFirstOrder;
    const SweepResult lin = RunSweep(s.hf.head, d, in, o);
    o.model = ErrorModel::kExact;
    const SweepResult ex = RunSweep(s.hf.head, d, in, o);
    double gap = 0;
    for (size_t i = 0; i < lin.records.size(); ++i)
      if (lin.records[i].status == PointStatus::kOk)
        gap = std::max(gap, (lin.records[i].fixed_error - ex.records[i].fixed_error).norm());
    return gap;
  };
  const double g1 = largest_gap(0.5), g2 = largest_gap(0.25);
  EXPECT_NEAR(g1 / g2, 4.0, 0.3);
}

// The real-head path (as-built feedback) equals the link-error path when the mounts are nominal.
TEST(Sweep, TrueHeadEqualsExactErrors) {
  Study s;
  const SweepDomain d = s.Coarse();
  const Eigen::VectorXd e = s.plans.plans[0].ToleranceVector(s.hf.head);
  const Head built = s.hf.head.WithErrors(e);
  SweepInput a, b;
  a.fixed_errors = e;
  b.true_head = &built;
  SweepOptions o;
  o.model = ErrorModel::kExact;
  o.worst = false;
  const SweepResult ra = RunSweep(s.hf.head, d, a, o), rb = RunSweep(s.hf.head, d, b, o);
  for (size_t i = 0; i < ra.records.size(); ++i)
    if (ra.records[i].status == PointStatus::kOk) {
      EXPECT_LT((ra.records[i].fixed_error - rb.records[i].fixed_error).norm(), 1e-9);
    }
}


// ---- Task-space study points (issue 11 §1) ----

SweepInput ZeroErrors(const Head& head) {
  SweepInput in;
  in.fixed_errors = Eigen::VectorXd::Zero(head.num_errors());
  return in;
}

io::HeadFile ParallelHead() { return io::LoadHeadFile("datasets/heads/parallel-pan-tilt.yaml"); }

// One configuration of the head file's study: every axis held at `value` (rad).
SweepDomain AtOneConfiguration(SweepDomain d, double value = 0) {
  for (SweepAxis& a : d.axes) a.lower = a.upper = value;
  return d;
}

Eigen::Vector3d CameraCentre(const Head& head, const Eigen::VectorXd& q, int c) {
  KinematicsData data(head);
  ForwardKinematics(head, q, nullptr, &data);
  return BaseFromCamera(head, data, c).translation();
}

// The paper's image-point study cannot triangulate a parallel rig: an error naming the remedy.
TEST(TaskSpaceStudy, ParallelRigImagePointsAreAnErrorNamingTheRemedy) {
  const io::HeadFile hf = ParallelHead();
  SweepDomain d = *hf.study;
  d.point_kind = StudyPointKind::kImage;
  d.image_points = {Eigen::Vector2d::Zero()};
  d.half_angle_x = d.half_angle_y = 0;
  SweepInput in;
  in.fixed_errors = Eigen::VectorXd::Constant(hf.head.num_errors(), 1e-4);
  const SweepResult r = RunSweep(hf.head, d, in, {});
  EXPECT_EQ(r.coverage.valid, 0u);
  EXPECT_EQ(r.coverage.degenerate, r.coverage.total);
  const CoverageVerdict v = CheckCoverage(r.coverage, d, hf.head);
  EXPECT_TRUE(v.error);
  EXPECT_NE(v.message.find("nothing evaluated"), std::string::npos) << v.message;
  EXPECT_NE(v.message.find("gaze_distances"), std::string::npos) << v.message;
}

// A baseline error of a parallel rig against the closed-form stereo formula. The right camera
// moves by δ along the baseline (dd of link "right": d is along the tilt axis, which carries the
// baseline). With the image points fixed, Z = f·b/disparity becomes Z·(b + δ)/b, and a point on
// the cyclopean ray at depth Z moves δ/2 along the baseline: E = (δ/2)·ê_b + (Z·δ/b)·ê_gaze,
// exactly (linear in δ), so first-order, eq20 and exact models all give it.
TEST(TaskSpaceStudy, ParallelRigBaselineErrorMatchesTheStereoFormula) {
  const io::HeadFile hf = ParallelHead();
  const Head& head = hf.head;
  const double b = 120, delta = 0.05;
  for (double angle : {0.0, DegToRad(20)}) {
    SweepDomain d = AtOneConfiguration(*hf.study, angle);
    d.gaze_distances = {300, 1000, 2400};
    Eigen::VectorXd e = Eigen::VectorXd::Zero(head.num_errors());
    e[4 * head.FindLink("right") + kD] = delta;
    Eigen::VectorXd axis, q;
    d.Configuration(0, &axis, &q);
    const Eigen::Vector3d left = CameraCentre(head, q, 0), right = CameraCentre(head, q, 1);
    ASSERT_NEAR((right - left).norm(), b, 1e-9);
    const Eigen::Vector3d eb = (right - left).normalized();
    for (ErrorModel m : {ErrorModel::kFirstOrder, ErrorModel::kEq20, ErrorModel::kExact}) {
      SweepInput in;
      in.fixed_errors = e;
      SweepOptions o;
      o.model = m;
      o.worst = false;
      const SweepResult r = RunSweep(head, d, in, o);
      ASSERT_EQ(r.coverage.valid, 3u);
      for (const ConfigurationRecord& rec : r.records) {
        const double z = d.gaze_distances[rec.point];
        const Eigen::Vector3d centre = (left + right) / 2;
        EXPECT_NEAR((rec.nominal_point - centre).norm(), z, 1e-9 * z);
        const Eigen::Vector3d gaze = (rec.nominal_point - centre).normalized();
        EXPECT_NEAR(gaze.dot(eb), 0, 1e-12);
        const Eigen::Vector3d expected = delta / 2 * eb + z * delta / b * gaze;
        EXPECT_NEAR((rec.fixed_error - expected).norm(), 0, 1e-9 * expected.norm())
            << ErrorModelName(m) << " Z " << z << " got " << rec.fixed_error.transpose() << " expected "
            << expected.transpose();
      }
    }
  }
}

// A verging head (TRICLOPS, in task-space mode): the same baseline error, against the two rays
// intersected by hand. At tilt 0 both optical axes, the baseline and the cyclopean ray lie in one
// plane, so the left ray L + t·l and the shifted right ray R + δ·ê_b + s·r meet: solve the 2 × 2
// system [l, −r]·(t, s) = R + δ·ê_b − L in that plane (Cramer's rule).
TEST(TaskSpaceStudy, VergingHeadBaselineErrorMatchesTheRayIntersection) {
  const io::HeadFile hf = io::LoadHeadFile("datasets/heads/triclops.yaml");
  const Head& head = hf.head;
  const double delta = 0.01 * 25.4;
  for (double vergence : {DegToRad(2), DegToRad(10), DegToRad(30)}) {
    SweepDomain d = *hf.study;
    d.axes[0].lower = d.axes[0].upper = 0;
    d.axes[1].lower = d.axes[1].upper = vergence;
    d.point_kind = StudyPointKind::kGaze;
    d.gaze_distances = {100, 300, 600};
    Eigen::VectorXd axis, q;
    d.Configuration(0, &axis, &q);
    const Eigen::Vector3d L = CameraCentre(head, q, 0), R = CameraCentre(head, q, 1);
    const Eigen::Vector3d eb = (R - L).normalized();
    Eigen::VectorXd e = Eigen::VectorXd::Zero(head.num_errors());
    e[4 * head.FindLink("2R") + kD] = delta;  // d of 2R is along the tilt axis: the baseline
    SweepInput in;
    in.fixed_errors = e;
    SweepOptions o;
    o.worst = false;
    const SweepResult r = RunSweep(head, d, in, o);
    ASSERT_EQ(r.coverage.valid, 3u) << "vergence " << vergence;
    for (const ConfigurationRecord& rec : r.records) {
      const Eigen::Vector3d X = rec.nominal_point;
      const Eigen::Vector3d l = (X - L).normalized(), rr = (X - R).normalized();
      // In-plane coordinates: ê_b and the in-plane normal to it.
      const Eigen::Vector3d n = l.cross(rr).normalized(), ey = n.cross(eb);
      auto p2 = [&](const Eigen::Vector3d& v) { return Eigen::Vector2d(v.dot(eb), v.dot(ey)); };
      const Eigen::Vector2d a = p2(l), c = p2(-rr), rhs = p2(R + delta * eb - L);
      const double det = a.x() * c.y() - a.y() * c.x();
      const double t = (rhs.x() * c.y() - rhs.y() * c.x()) / det;
      const Eigen::Vector3d P = L + t * l;
      const Eigen::Vector3d expected = P - X;
      // First order against the exact intersection: they differ by O(δ²).
      EXPECT_NEAR((rec.fixed_error - expected).norm(), 0, 2e-3 * expected.norm())
          << "vergence " << vergence << " point " << rec.point << ": " << rec.fixed_error.transpose() << " vs "
          << expected.transpose();
      EXPECT_GT(expected.norm(), delta / 2);
    }
  }
}

// A head of another shape (random tree, prismatic joints, three cameras) in gaze mode: the
// first-order error against the exact perturbed kinematics re-triangulated, O(|e|²) apart.
TEST(TaskSpaceStudy, RandomHeadsFirstOrderAgreesWithExactToSecondOrder) {
  std::mt19937_64 rng(7);
  int studied = 0;
  for (int trial = 0; trial < 12 && studied < 4; ++trial) {
    testing::RandomHeadOptions ho;
    ho.cameras = 2 + trial % 2;
    const Head head = testing::RandomHead(&rng, ho);
    SweepDomain d;
    d.base_joints = testing::RandomJoints(head, &rng);
    d.point_kind = StudyPointKind::kGaze;
    d.gaze_distances = {400, 1500};
    const Eigen::VectorXd e = testing::RandomErrors(head, &rng, 1e-4, 0.005);
    auto gap = [&](double scale) {
      SweepInput in;
      in.fixed_errors = scale * e;
      SweepOptions lin, ex;
      lin.worst = ex.worst = false;
      ex.model = ErrorModel::kExact;
      const SweepResult a = RunSweep(head, d, in, lin), b = RunSweep(head, d, in, ex);
      double worst = 0, size = 0;
      for (size_t i = 0; i < a.records.size(); ++i) {
        if (a.records[i].status != PointStatus::kOk) continue;
        worst = std::max(worst, (a.records[i].fixed_error - b.records[i].fixed_error).norm());
        size = std::max(size, b.records[i].fixed_error.norm());
      }
      return std::make_pair(worst, size);
    };
    SweepInput probe;
    probe.fixed_errors = e;
    const SweepResult r = RunSweep(head, d, probe, {});
    if (r.coverage.valid < 2) continue;  // the random mounts look away from each other
    ++studied;
    const auto [g1, s1] = gap(1);
    const auto [g2, s2] = gap(0.5);
    EXPECT_GT(s1, 0);
    EXPECT_LT(g1, 0.05 * s1) << "trial " << trial << " gap " << g1 << " size " << s1 << " half " << g2;
    EXPECT_NEAR(g2 / g1, 0.25, 0.08) << "trial " << trial << " gap " << g1 << " size " << s1;
  }
  EXPECT_GE(studied, 2);
}

// The covariance column (an identified head's compensated error: rms |E| = sqrt(tr(J Σ Jᵀ)) with
// J = [G | ∂P/∂ξ_c], link errors then a pose correction per camera, right-multiplied in the
// camera frame) against a Monte Carlo of the exact model: link errors and camera corrections
// drawn from N(0, Σ) with correlations, each draw's head built (nominal + errors, mounts
// link_from_camera·exp(ξ_c)) and its point triangulated exactly; the rms of |P − P^N| over the
// draws. Random heads with cameras on different links and a random stereo head, gaze points.
TEST(Sweep, CovarianceRmsMatchesMonteCarloOfTheExactModel) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(0, 1);
  int compared = 0;
  double worst_ratio = 0;
  for (int trial = 0; trial < 6; ++trial) {
    testing::RandomHeadOptions ho;
    ho.shared_links = 1 + trial % 2;
    const Head head = trial % 3 == 2 ? testing::RandomStereoHead(&rng) : testing::RandomHead(&rng, ho);
    SweepDomain d;
    d.base_joints = testing::RandomJoints(head, &rng);
    d.point_kind = StudyPointKind::kGaze;
    d.gaze_distances = {300, 700, 1500};
    const int n = head.num_errors(), m = n + 6 * head.num_cameras();
    // Σ = D·(B·Bᵀ/m)·D: correlated, σ about 1e-4 rad and 0.01 mm per coordinate.
    Eigen::VectorXd scale(m);
    for (int k = 0; k < m; ++k) {
      const bool angle = k < n ? DhIsAngular(k % 4) : (k - n) % 6 >= 3;
      scale[k] = angle ? 1e-4 : 0.01;
    }
    const Eigen::MatrixXd b = Eigen::MatrixXd::NullaryExpr(m, m, [&] { return normal(rng); });
    const Eigen::MatrixXd sigma = scale.asDiagonal() * (b * b.transpose() / m) * scale.asDiagonal();
    SweepInput in;
    in.covariance = sigma;
    const SweepResult predicted = RunSweep(head, d, in, {});
    if (predicted.coverage.valid < 2) continue;  // random mounts that look away from each other
    const Eigen::MatrixXd l = sigma.llt().matrixL();
    const int draws = 3000;
    std::vector<double> sum_sq(predicted.records.size(), 0);
    for (int s = 0; s < draws; ++s) {
      const Eigen::VectorXd x = l * Eigen::VectorXd::NullaryExpr(m, [&] { return normal(rng); });
      std::vector<Eigen::Isometry3d> mounts;
      for (int c = 0; c < head.num_cameras(); ++c) {
        const Eigen::Vector3d v = x.segment<3>(n + 6 * c), w = x.segment<3>(n + 6 * c + 3);
        Eigen::Isometry3d correction = Eigen::Isometry3d::Identity();
        if (w.norm() > 0) correction.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
        correction.translation() = v;
        mounts.push_back(head.cameras()[c].link_from_camera * correction);
      }
      const Head drawn = head.WithErrors(x.head(n), mounts);
      SweepInput exact;
      exact.true_head = &drawn;
      SweepOptions o;
      o.model = ErrorModel::kExact;
      o.worst = false;
      const SweepResult r = RunSweep(head, d, exact, o);
      for (size_t i = 0; i < r.records.size(); ++i)
        if (r.records[i].status == PointStatus::kOk) sum_sq[i] += r.records[i].fixed_error.squaredNorm();
    }
    for (size_t i = 0; i < predicted.records.size(); ++i) {
      if (predicted.records[i].status != PointStatus::kOk) continue;
      const double mc = std::sqrt(sum_sq[i] / draws), p = predicted.records[i].covariance_rms;
      // The rms of 3000 draws is within ~2 % of its expectation (χ-type spread, 3 dof).
      worst_ratio = std::max(worst_ratio, std::abs(mc / p - 1));
      EXPECT_NEAR(mc / p, 1.0, 0.06) << "trial " << trial << " point " << i << ": Monte Carlo " << mc << " mm, predicted " << p;
      ++compared;
    }
  }
  std::printf("%d points: Monte Carlo rms / predicted within %.3f of 1\n", compared, worst_ratio);
  EXPECT_GE(compared, 6);
}

// Visibility: in front of every camera and inside the stated half-angles, checked here with the
// angles computed by hand for the parallel rig at pan = tilt = 0 (cameras at x = ±60 mm along the
// baseline, looking along the gaze).
TEST(TaskSpaceStudy, VisibilityUsesTheStatedFieldOfView) {
  const io::HeadFile hf = ParallelHead();
  SweepDomain d = AtOneConfiguration(*hf.study);
  Eigen::VectorXd axis, q;
  d.Configuration(0, &axis, &q);
  const Eigen::Vector3d L = CameraCentre(hf.head, q, 0), R = CameraCentre(hf.head, q, 1);
  const Eigen::Vector3d c = (L + R) / 2, eb = (R - L).normalized();
  KinematicsData data(hf.head);
  ForwardKinematics(hf.head, q, nullptr, &data);
  const Eigen::Vector3d gaze = BaseFromCamera(hf.head, data, 0).linear().col(2);
  d.point_kind = StudyPointKind::kWorkspace;
  const double z = 500, half = DegToRad(30);
  // Lateral offsets: the left camera sees x + 60 at angle atan((x + 60)/z).
  const double inside = z * std::tan(half) - 60 - 1, outside = z * std::tan(half) - 60 + 1;
  d.workspace_points = {c + z * gaze + inside * eb, c + z * gaze + outside * eb, c - z * gaze};
  d.half_angle_x = half;
  d.half_angle_y = DegToRad(22.5);
  const SweepResult r = RunSweep(hf.head, d, ZeroErrors(hf.head), {});
  ASSERT_EQ(r.records.size(), 3u);
  EXPECT_EQ(r.records[0].status, PointStatus::kOk);
  EXPECT_EQ(r.records[1].status, PointStatus::kNotVisible);
  EXPECT_EQ(r.records[2].status, PointStatus::kBehindCamera);
  EXPECT_NEAR((r.records[0].nominal_point - d.workspace_points[0]).norm(), 0, 1e-9);
  // Depth range: the first point's |P^N| is outside [0, 100 mm].
  d.max_range = 100;
  const SweepResult near = RunSweep(hf.head, d, ZeroErrors(hf.head), {});
  EXPECT_EQ(near.records[0].status, PointStatus::kOutsideDepthRange);
  EXPECT_EQ(near.coverage.outside_depth, 1u);
}

// Degenerate heads: one camera, two coincident cameras. Nothing evaluated, an error that says why.
TEST(TaskSpaceStudy, DegenerateHeadsAreErrors) {
  const io::HeadFile hf = ParallelHead();
  const Head& h = hf.head;
  Camera twin = h.cameras()[0];
  twin.name = "twin";
  const Head one("one", h.joints(), h.links(), {h.cameras()[0]});
  const Head coincident("coincident", h.joints(), h.links(), {h.cameras()[0], twin});
  for (const Head* head : {&one, &coincident}) {
    SweepInput in;
    in.fixed_errors = Eigen::VectorXd::Constant(head->num_errors(), 1e-4);
    const SweepResult r = RunSweep(*head, *hf.study, in, {});
    EXPECT_EQ(r.coverage.valid, 0u) << head->name();
    const CoverageVerdict v = CheckCoverage(r.coverage, *hf.study, *head);
    EXPECT_TRUE(v.error) << head->name();
    EXPECT_NE(v.message.find(head == &one ? "1 camera(s)" : "coincide"), std::string::npos) << v.message;
  }
}

// A large share left out is a warning, not silence.
TEST(TaskSpaceStudy, LargeShareLeftOutIsAWarning) {
  const io::HeadFile hf = ParallelHead();
  SweepDomain d = *hf.study;
  d.half_angle_x = d.half_angle_y = DegToRad(2);  // only the gaze points near the axis... none at ±60 mm
  d.gaze_distances = {300, 20000};
  const SweepResult r = RunSweep(hf.head, d, ZeroErrors(hf.head), {});
  const CoverageVerdict v = CheckCoverage(r.coverage, d, hf.head);
  EXPECT_GT(r.coverage.valid, 0u);
  EXPECT_TRUE(v.warning);
  EXPECT_NE(v.message.find("field of view"), std::string::npos) << v.message;
}

// The worst case against depth: every evaluated point in one bin, the bins' maximum the summary's.
TEST(TaskSpaceStudy, DepthProfileCoversEveryPoint) {
  const io::HeadFile hf = ParallelHead();
  SweepInput in;
  in.fixed_errors = Eigen::VectorXd::Constant(hf.head.num_errors(), 1e-4);
  const SweepResult r = RunSweep(hf.head, *hf.study, in, {});
  auto value = [](const ConfigurationRecord& rec) { return rec.fixed_error.norm(); };
  const std::vector<DepthBin> bins = DepthProfile(r, value, 5);
  size_t count = 0;
  double max_abs = 0, max_rel = 0;
  for (const DepthBin& b : bins) count += b.count, max_abs = std::max(max_abs, b.max_abs), max_rel = std::max(max_rel, b.max_rel);
  EXPECT_EQ(count, r.coverage.valid);
  EXPECT_DOUBLE_EQ(max_abs, r.fixed.max_abs);
  EXPECT_DOUBLE_EQ(max_rel, r.fixed.max_rel);
}

TEST(DepthError, FirstOrderIsNotARetriangulation) {
  const io::HeadFile hf = ParallelHead();
  DepthErrorWorkspace ws(hf.head);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(hf.head.num_joints());
  EXPECT_THROW(PointWithErrors(hf.head, q, Eigen::Vector2d::Zero(), Eigen::VectorXd::Zero(hf.head.num_errors()),
                               ErrorModel::kFirstOrder, &ws),
               std::invalid_argument);
}

// The study block's task-space syntax, units converted once on load (head-file units: mm, deg).
TEST(TaskSpaceStudy, ReadStudyConvertsUnitsAndRejectsMixedPoints) {
  const io::HeadFile hf = ParallelHead();
  const SweepDomain& d = *hf.study;
  EXPECT_EQ(d.point_kind, StudyPointKind::kGaze);
  ASSERT_EQ(d.gaze_distances.size(), 4u);
  EXPECT_DOUBLE_EQ(d.gaze_distances[1], 600);
  EXPECT_NEAR(d.half_angle_x, 30 * M_PI / 180, 1e-15);
  EXPECT_EQ(d.metric, ErrorMetric::kAbsolute);
  const io::FileUnits inches = io::ParseHeadFile(io::YamlNode::LoadFile("datasets/heads/triclops.yaml")).units;
  auto read = [&](const std::string& text) {
    return io::ReadStudy(io::YamlNode::LoadString(text, "study.yaml"), hf.head, inches);
  };
  const std::string axes = "axes: [{name: pan, joints: {pan: 1}, step: 10}, {name: tilt, joints: {tilt: 1}, step: 10}]\n";
  const SweepDomain g = read("workspace_grid: {x: [-1, 1, 3], y: [0, 0, 1], z: [10, 20, 2]}\n"
                             "depth_range: [5, 30]\nmetric: {working_distance: 12}\n" + axes);
  ASSERT_EQ(g.workspace_points.size(), 6u);
  EXPECT_NEAR(g.workspace_points[5].x(), 25.4, 1e-12);
  EXPECT_NEAR(g.workspace_points[5].z(), 20 * 25.4, 1e-12);
  EXPECT_NEAR(g.min_range, 5 * 25.4, 1e-12);
  EXPECT_EQ(g.metric, ErrorMetric::kWorkingDistance);
  EXPECT_NEAR(g.working_distance, 12 * 25.4, 1e-12);
  EXPECT_THROW(read("gaze_distances: [10]\nimage_points: [[0, 0]]\n" + axes), io::InputError);
  EXPECT_THROW(read("image_points: [[0, 0]]\nfield_of_view: [10, 10]\n" + axes), io::InputError);
  EXPECT_THROW(read("gaze_distances: [-1]\n" + axes), io::InputError);
  EXPECT_THROW(read("gaze_distances: [10]\ndepth_range: [30, 5]\n" + axes), io::InputError);
}


// Issue 15: avs design sweeps every plan and ranks it in one pass, P^N and G once per
// configuration. Each result must be exactly what a sweep and a ranking of its own give.
void ExpectSameRecords(const SweepResult& a, const SweepResult& b, const std::string& what) {
  ASSERT_EQ(a.records.size(), b.records.size()) << what;
  for (size_t i = 0; i < a.records.size(); ++i) {
    const ConfigurationRecord &x = a.records[i], &y = b.records[i];
    ASSERT_EQ(x.status, y.status) << what << " record " << i;
    ASSERT_EQ(x.nominal_point, y.nominal_point) << what << " record " << i;
    ASSERT_EQ(x.fixed_error, y.fixed_error) << what << " record " << i;
    ASSERT_EQ(x.worst, y.worst) << what << " record " << i;
    ASSERT_EQ(x.rss, y.rss) << what << " record " << i;
    ASSERT_EQ(x.mc_percentile, y.mc_percentile) << what << " record " << i;
    ASSERT_EQ(x.covariance_rms, y.covariance_rms) << what << " record " << i;
  }
  EXPECT_EQ(a.worst.max_rel, b.worst.max_rel) << what;
  EXPECT_EQ(a.worst.argmax_rel, b.worst.argmax_rel) << what;
  EXPECT_EQ(a.fixed.argmax_abs, b.fixed.argmax_abs) << what;
}

void ExpectStudyPlansMatchSeparateRuns(const std::string& head_path, const std::string& plans_path,
                                       ErrorModel model, int steps_factor) {
  const io::HeadFile hf = io::LoadHeadFile(head_path);
  const io::PlanFile plans = io::LoadPlanFile(plans_path, hf.head);
  SweepDomain d = *hf.study;
  for (SweepAxis& a : d.axes) a.step *= steps_factor;
  std::vector<const TolerancePlan*> selected;
  for (const TolerancePlan& p : plans.plans) selected.push_back(&p);
  SweepOptions o;
  o.model = model;
  o.monte_carlo.samples = 5;
  o.threads = 2;
  const std::vector<PlanStudy> together = StudyPlans(hf.head, d, selected, o);
  ASSERT_EQ(together.size(), selected.size());
  for (size_t p = 0; p < selected.size(); ++p) {
    SweepInput in;
    in.fixed_errors = in.tolerances = selected[p]->ToleranceVector(hf.head);
    const std::string what = head_path + " plan " + selected[p]->name;
    ExpectSameRecords(together[p].sweep, RunSweep(hf.head, d, in, o), what);
    const SensitivityResult alone = RankSensitivity(hf.head, d, *selected[p], 1);
    const SensitivityResult& s = together[p].sensitivity;
    EXPECT_EQ(s.max_relative, alone.max_relative) << what;
    EXPECT_EQ(s.argmax_configuration, alone.argmax_configuration) << what;
    ASSERT_EQ(s.ranking.size(), alone.ranking.size()) << what;
    for (size_t k = 0; k < s.ranking.size(); ++k) {
      EXPECT_EQ(s.ranking[k].share, alone.ranking[k].share) << what;
      EXPECT_EQ(s.ranking[k].alone, alone.ranking[k].alone) << what;
      EXPECT_EQ(s.ranking[k].without, alone.ranking[k].without) << what;
    }
  }
}

TEST(Sweep, StudyPlansMatchSeparateSweepsAndRankings) {
  ExpectStudyPlansMatchSeparateRuns("datasets/heads/triclops.yaml", "datasets/plans/triclops-table1.yaml",
                                    ErrorModel::kFirstOrder, 4);
  ExpectStudyPlansMatchSeparateRuns("tests/data/skew-head.yaml", "tests/data/skew-plans.yaml",
                                    ErrorModel::kFirstOrder, 1);
  ExpectStudyPlansMatchSeparateRuns("tests/data/skew-head.yaml", "tests/data/skew-plans.yaml", ErrorModel::kEq20, 2);
  ExpectStudyPlansMatchSeparateRuns("datasets/heads/parallel-pan-tilt.yaml", "datasets/plans/parallel-pan-tilt.yaml",
                                    ErrorModel::kExact, 1);
}

// Inputs of every kind in one RunSweeps: each result is its own RunSweep's.
TEST(Sweep, RunSweepsMatchesOneSweepPerInput) {
  Study s;
  const SweepDomain d = s.Coarse();
  const Head& head = s.hf.head;
  std::mt19937_64 rng(3);
  const Eigen::VectorXd e = testing::RandomErrors(head, &rng, 1e-3, 0.05);
  const Head built = head.WithErrors(e);
  std::vector<SweepInput> inputs(4);
  inputs[0].fixed_errors = inputs[0].tolerances = s.plans.plans[0].ToleranceVector(head);
  inputs[1].true_head = &built;
  inputs[2].covariance = Eigen::MatrixXd::Identity(head.num_errors(), head.num_errors()) * 1e-6;
  inputs[3].tolerances = s.plans.plans[4].ToleranceVector(head);
  for (ErrorModel m : {ErrorModel::kFirstOrder, ErrorModel::kEq20}) {
    SweepOptions o;
    o.model = m;
    o.monte_carlo.samples = 4;
    const std::vector<SweepResult> all = RunSweeps(head, d, inputs, o);
    for (size_t p = 0; p < inputs.size(); ++p)
      ExpectSameRecords(all[p], RunSweep(head, d, inputs[p], o), "input " + std::to_string(p) + " " + ErrorModelName(m));
  }
}

}  // namespace
}  // namespace avs
