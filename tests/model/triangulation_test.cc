#include "model/triangulation.h"

#include <gtest/gtest.h>

#include <limits>

#include "fd.h"
#include "model/depth_error.h"
#include "model/units.h"
#include "random_head.h"

namespace avs {
namespace {

using testing::RandomErrors;
using testing::RandomStereoHead;

Eigen::Isometry3d RandomPose(std::mt19937_64* rng, const Eigen::Vector3d& centre) {
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(u(*rng), Eigen::Vector3d(u(*rng), u(*rng), u(*rng)).normalized())
                   .toRotationMatrix();
  t.translation() = centre;
  return t;
}

CameraView ViewOf(const Eigen::Isometry3d& base_from_camera, double f, const Eigen::Vector3d& point) {
  CameraView v;
  v.camera_from_base = CameraFromBase(base_from_camera);
  v.focal_length = f;
  const Eigen::Vector3d pc = base_from_camera.inverse() * point;
  v.image_point = f * pc.head<2>() / pc.z();
  return v;
}

// Noiseless projections of a known point give the point back (eq. 36 is exact then).
TEST(Triangulation, ExactOnNoiselessData) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-200, 200);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d point(u(rng), u(rng), 1000 + u(rng));
    std::vector<CameraView> views;
    const int n = 2 + trial % 3;
    for (int c = 0; c < n; ++c) {
      // Cameras near the origin, looking roughly along +z.
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng) * 0.1);
      pose.linear() = Eigen::AngleAxisd(0.2 * u(rng) / 200, Eigen::Vector3d::UnitY()).toRotationMatrix();
      views.push_back(ViewOf(pose, 8 + trial % 5, point));
    }
    const Triangulation t = Triangulate(views.data(), n);
    ASSERT_EQ(t.status, TriangulationStatus::kOk);
    EXPECT_LT((t.point - point).norm(), 1e-9 * point.norm());
  }
}

// Parallel rays (the same image point, the same orientation) are reported, not solved.
TEST(Triangulation, ParallelRaysAreDegenerate) {
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity(), b = a;
  b.translation().x() = 100;
  CameraView va{CameraFromBase(a), 10, {0.5, -0.3}}, vb{CameraFromBase(b), 10, {0.5, -0.3}};
  CameraView views[] = {va, vb};
  EXPECT_EQ(Triangulate(views, 2).status, TriangulationStatus::kDegenerate);
}

// The implicit-function derivative against central differences of re-triangulation, with rays
// that do not meet (the image points do not come from one point), so the residual term counts.
TEST(Triangulation, JacobianMatchesFiniteDifferences) {
  std::mt19937_64 rng(8);
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<Eigen::Isometry3d> poses = {RandomPose(&rng, {-50, 0, 0}), RandomPose(&rng, {50, 0, 0})};
    poses[0].linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                        Eigen::AngleAxisd(0.05 * trial / 30.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
    poses[1].linear() = Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Vector3d point(3, -4, 150);
    std::vector<CameraView> views = {ViewOf(poses[0], 10, point), ViewOf(poses[1], 12, point)};
    views[0].image_point += Eigen::Vector2d(0.05, -0.08);  // rays now miss each other
    const Triangulation t = Triangulate(views.data(), 2);
    ASSERT_EQ(t.status, TriangulationStatus::kOk);
    Matrix36d jac[2];
    TriangulationJacobian(views.data(), 2, t, jac);
    for (int c = 0; c < 2; ++c) {
      for (int k = 0; k < 6; ++k) {
        const double h = 1e-6;
        auto moved = [&](double s) {
          Vector6d xi = Vector6d::Zero();
          xi[k] = s;
          Eigen::Isometry3d dt = Eigen::Isometry3d::Identity();
          // exp of the twist: rotation about the axis, then translation (first order suffices
          // for a central difference of a smooth function; use the exact SE(3) exp for clarity)
          const Eigen::Vector3d w = xi.tail<3>(), v = xi.head<3>();
          if (w.norm() > 0) dt.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
          dt.translation() = v;
          std::vector<CameraView> vs = views;
          vs[c].camera_from_base = CameraFromBase(Eigen::Isometry3d(poses[c] * dt));
          return Triangulate(vs.data(), 2).point;
        };
        const Eigen::Vector3d fd = (moved(h) - moved(-h)) / (2 * h);
        EXPECT_LT((jac[c].col(k) - fd).norm(), 1e-7 * std::max(1.0, fd.norm()))
            << "trial " << trial << " camera " << c << " component " << k;
      }
    }
  }
}

// G = ∂P/∂e (first-order model) against central differences of exact perturbed kinematics, and
// the first-order error against the exact one: half the errors, a quarter of the difference.
TEST(DepthError, GradientMatchesExactModel) {
  std::mt19937_64 rng(31);
  int checked = 0;
  for (int trial = 0; trial < 60 && checked < 20; ++trial) {
    const Head head = RandomStereoHead(&rng);
    Eigen::VectorXd q(4);
    std::uniform_real_distribution<double> u(0, 1);
    q << 0.3 * (u(rng) - 0.5), -0.5 * u(rng), -0.1 - 0.4 * u(rng), 0.1 + 0.4 * u(rng);
    const Eigen::Vector2d uv(0.3 * (u(rng) - 0.5), 0.3 * (u(rng) - 0.5));
    DepthErrorWorkspace ws(head);
    const Triangulation nominal = NominalPointAndGradient(head, q, uv, &ws);
    if (nominal.status != TriangulationStatus::kOk) continue;
    ++checked;
    const Eigen::Matrix3Xd g = ws.gradient;
    for (int k = 0; k < head.num_errors(); ++k) {
      const double h = 1e-6;
      Eigen::VectorXd ep = Eigen::VectorXd::Zero(head.num_errors()), em = ep;
      ep[k] = h;
      em[k] = -h;
      const Eigen::Vector3d pp = PointWithErrors(head, q, uv, ep, ErrorModel::kExact, &ws).point;
      const Eigen::Vector3d pm = PointWithErrors(head, q, uv, em, ErrorModel::kExact, &ws).point;
      const Eigen::Vector3d fd = (pp - pm) / (2 * h);
      // Per column: relative to that column's size, plus the central difference's rounding
      // floor (a few ulps of the point, divided by h), never the whole matrix's norm, which let
      // an error in a small column (dd, dr: ~1) hide behind the large angular ones (~|P|).
      const double tol = 1e-7 * std::max(1.0, fd.norm()) +
                         10 * std::numeric_limits<double>::epsilon() * nominal.point.norm() / h;
      EXPECT_LT((g.col(k) - fd).norm(), tol) << head.ErrorLabel(k);
    }
    const Eigen::VectorXd e = RandomErrors(head, &rng, 0.004, 0.2);
    auto gap = [&](double s, ErrorModel m) {
      const Eigen::VectorXd es = s * e;
      NominalPointAndGradient(head, q, uv, &ws);
      const Eigen::Vector3d linear = nominal.point + g * es;
      return (PointWithErrors(head, q, uv, es, m, &ws).point - linear).norm();
    };
    for (ErrorModel m : {ErrorModel::kExact, ErrorModel::kEq20}) {
      const double d1 = gap(1, m), d2 = gap(0.5, m), d4 = gap(0.25, m);
      EXPECT_NEAR(d1 / d2, 4.0, 0.5) << ErrorModelName(m);
      EXPECT_NEAR(d2 / d4, 4.0, 0.25) << ErrorModelName(m);
    }
  }
  EXPECT_GE(checked, 10);
}

}  // namespace
}  // namespace avs
