#include "model/worst_case.h"

#include <gtest/gtest.h>

#include <random>

namespace avs {
namespace {

double BruteForce(const Eigen::Matrix3Xd& g) {
  const int n = static_cast<int>(g.cols());
  double best = 0;
  for (long mask = 0; mask < (1L << n); ++mask) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    for (int k = 0; k < n; ++k) e += ((mask >> k) & 1 ? 1.0 : -1.0) * g.col(k);
    best = std::max(best, e.norm());
  }
  return best;
}

TEST(WorstCase, MatchesEnumerationOnRandomGenerators) {
  std::mt19937_64 rng(17);
  std::normal_distribution<double> n01;
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + trial % 13;
    Eigen::Matrix3Xd g(3, n);
    for (int k = 0; k < n; ++k) g.col(k) = Eigen::Vector3d(n01(rng), n01(rng), n01(rng)) * std::exp(n01(rng));
    Eigen::VectorXd s;
    const WorstSigns w = MaxNormOverSigns(g, &s);
    const double brute = BruteForce(g);
    EXPECT_NEAR(w.norm, brute, 1e-12 * brute) << "n = " << n;
    EXPECT_NEAR((g * s).norm(), w.norm, 1e-12 * brute);
    EXPECT_LE(w.norm, SumOfNorms(g) * (1 + 1e-12));
  }
}

// Degenerate sets: parallel, coplanar, repeated and zero generators (TRICLOPS has all of them:
// dd and dr of a link often act along the same line, and tied branches repeat columns).
TEST(WorstCase, MatchesEnumerationOnDegenerateGenerators) {
  std::mt19937_64 rng(23);
  std::normal_distribution<double> n01;
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + trial % 10;
    Eigen::Matrix3Xd g(3, n);
    const Eigen::Vector3d a(n01(rng), n01(rng), n01(rng)), b(n01(rng), n01(rng), n01(rng));
    for (int k = 0; k < n; ++k) {
      switch ((trial + k) % 5) {
        case 0: g.col(k) = n01(rng) * a; break;                       // parallel to a
        case 1: g.col(k) = n01(rng) * a + n01(rng) * b; break;        // in the plane (a, b)
        case 2: g.col(k).setZero(); break;                            // no effect
        case 3: g.col(k) = k > 0 ? g.col(k - 1).eval() : a; break;    // repeated
        default: g.col(k) = trial % 3 ? Eigen::Vector3d(n01(rng), n01(rng), n01(rng)) : n01(rng) * b;
      }
    }
    const double brute = BruteForce(g);
    EXPECT_NEAR(MaxNormOverSigns(g).norm, brute, 1e-10 * std::max(1.0, brute)) << "trial " << trial;
  }
}

}  // namespace
}  // namespace avs
