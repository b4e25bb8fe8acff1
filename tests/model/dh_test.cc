#include "model/dh.h"

#include <gtest/gtest.h>

#include <random>

#include "model/units.h"

namespace avs {
namespace {

DhParameters With(DhParameters p, int i, double delta) {
  switch (i) {
    case kTheta: p.theta += delta; break;
    case kD: p.d += delta; break;
    case kR: p.r += delta; break;
    case kAlpha: p.alpha += delta; break;
  }
  return p;
}

TEST(Dh, MatchesRotZTransZTransXRotX) {
  const DhParameters p{0.3, 12.0, -7.0, -1.1};
  const Eigen::Isometry3d expected = Eigen::AngleAxisd(p.theta, Eigen::Vector3d::UnitZ()) *
                                     Eigen::Translation3d(0, 0, p.d) *
                                     Eigen::Translation3d(p.r, 0, 0) *
                                     Eigen::AngleAxisd(p.alpha, Eigen::Vector3d::UnitX());
  EXPECT_LT((DhTransform(p).matrix() - expected.matrix()).norm(), 1e-14);
}

// Eq. 9-12 (with eq. 9 corrected) against central differences of eq. 1.
TEST(Dh, PartialsMatchFiniteDifferences) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-3, 3);
  const double alphas[] = {0, kPi / 2, -kPi / 2, 0.77};
  for (double alpha : alphas) {
    for (int trial = 0; trial < 5; ++trial) {
      const DhParameters p{u(rng), 20 * u(rng), 20 * u(rng), alpha};
      for (int i = 0; i < 4; ++i) {
        const double h = 1e-6;
        const Eigen::Matrix4d fd =
            (DhTransform(With(p, i, h)).matrix() - DhTransform(With(p, i, -h)).matrix()) / (2 * h);
        EXPECT_LT((DhPartial(p, i) - fd).norm(), 1e-7 * std::max(1.0, fd.norm())) << "param " << i;
      }
    }
  }
}

// δA = A⁻¹·∂A/∂p (eq. 7, 13-17 as corrected) is a twist: its 4×4 form must equal A⁻¹·∂A/∂p.
TEST(Dh, LocalTwistsEqualInverseTimesPartial) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int trial = 0; trial < 20; ++trial) {
    const DhParameters p{u(rng), 30 * u(rng), 30 * u(rng), u(rng)};
    const Matrix6x4d twists = DhLocalTwists(p);
    for (int i = 0; i < 4; ++i) {
      const Eigen::Matrix4d delta = DhTransform(p).matrix().inverse() * DhPartial(p, i);
      Eigen::Matrix4d expected = Eigen::Matrix4d::Zero();
      expected.topLeftCorner<3, 3>() = Skew(twists.col(i).tail<3>());
      expected.topRightCorner<3, 1>() = twists.col(i).head<3>();
      EXPECT_LT((delta - expected).norm(), 1e-12) << "param " << i;
    }
  }
}

// The hand-derived entries of eq. 13 for a simple case: r = 2, α = 90°, dθ = 1 gives
// translation (0, r·cα, −r·sα) = (0, 0, −2) and rotation (0, sα, cα) = (0, 1, 0).
TEST(Dh, Eq13HandComputed) {
  const Matrix6x4d t = DhLocalTwists({0.4, 5.0, 2.0, kPi / 2});
  EXPECT_NEAR(t(0, kTheta), 0, 1e-15);
  EXPECT_NEAR(t(1, kTheta), 0, 1e-15);
  EXPECT_NEAR(t(2, kTheta), -2, 1e-15);
  EXPECT_NEAR(t(4, kTheta), 1, 1e-15);
  EXPECT_NEAR(t(5, kTheta), 0, 1e-15);
  // dd with α = 90°: translation (0, sα, cα) = (0, 1, 0)
  EXPECT_NEAR(t(1, kD), 1, 1e-15);
  EXPECT_NEAR(t(2, kD), 0, 1e-15);
}

}  // namespace
}  // namespace avs
