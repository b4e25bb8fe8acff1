#include "model/worst_case.h"

#include <gtest/gtest.h>

#include <random>

#include "model/depth_error.h"
#include "model/kinematics.h"
#include "random_head.h"
#include "worst_case_reference.h"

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


// The fast search (one sum per crossing, angles only where three or more circles cross, reused
// buffers) against the pre-issue-15 search kept in tests/model/worst_case_reference.cc: the same
// maximum to rounding, and signs that attain it.
void ExpectSameAsReference(const Eigen::Matrix3Xd& g, WorstSignsWorkspace* ws, const std::string& what) {
  Eigen::VectorXd s, s_ref;
  const WorstSigns w = MaxNormOverSigns(g, &s, ws);
  const WorstSigns ref = testing::ReferenceMaxNormOverSigns(g, &s_ref);
  const double tol = 1e-12 * std::max(ref.norm, 1e-300);
  EXPECT_NEAR(w.norm, ref.norm, tol) << what;
  EXPECT_NEAR((g * s).norm(), ref.norm, tol) << what;
  EXPECT_NEAR((w.error - g * s).norm(), 0, tol) << what;
  EXPECT_NEAR(MaxNormOverSigns(g, nullptr, ws).norm, w.norm, tol) << what;
  EXPECT_EQ(s, s_ref) << what;  // the first of equal maxima, as the reference keeps
  for (int k = 0; k < s.size(); ++k) EXPECT_EQ(std::abs(s[k]), 1.0) << what;
}

TEST(WorstCase, FastSearchMatchesReferenceOnRandomAndDegenerateGenerators) {
  std::mt19937_64 rng(29);
  std::normal_distribution<double> n01;
  WorstSignsWorkspace ws;  // reused across sizes, as a sweep thread does
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + trial % 24;
    Eigen::Matrix3Xd g(3, n);
    const Eigen::Vector3d a(n01(rng), n01(rng), n01(rng)), b(n01(rng), n01(rng), n01(rng));
    for (int k = 0; k < n; ++k) {
      switch (trial % 2 ? 4 : (trial + k) % 5) {
        case 0: g.col(k) = n01(rng) * a; break;
        case 1: g.col(k) = n01(rng) * a + n01(rng) * b; break;
        case 2: g.col(k).setZero(); break;
        case 3: g.col(k) = k > 0 ? g.col(k - 1).eval() : a; break;
        default: g.col(k) = Eigen::Vector3d(n01(rng), n01(rng), n01(rng)) * std::exp(n01(rng));
      }
    }
    ExpectSameAsReference(g, &ws, "trial " + std::to_string(trial));
  }
}

// Generators with real kinematic structure: the translation and rotation rows of a camera's
// error Jacobian (zeros, parallel dd/dr columns, tied links) of random trees with prismatic
// joints and skew axes, and the depth gradient of random stereo heads, times random tolerances
// (some zero).
TEST(WorstCase, FastSearchMatchesReferenceOnRandomHeads) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u01(0, 1);
  WorstSignsWorkspace ws;
  int compared = 0;
  for (int trial = 0; trial < 60; ++trial) {
    testing::RandomHeadOptions opt;
    opt.shared_links = 1 + trial % 3;
    opt.branch_links = 1 + trial % 2;
    const Head head = trial % 3 == 2 ? testing::RandomStereoHead(&rng) : testing::RandomHead(&rng, opt);
    Eigen::VectorXd t(head.num_errors());
    for (int k = 0; k < t.size(); ++k) t[k] = u01(rng) < 0.2 ? 0.0 : 0.01 + u01(rng);
    for (int rep = 0; rep < 5; ++rep) {
      const Eigen::VectorXd q = testing::RandomJoints(head, &rng);
      KinematicsData data(head);
      ForwardKinematics(head, q, nullptr, &data);
      Matrix6Xd j(6, head.num_errors());
      CameraErrorJacobian(head, data, 0, j);
      ExpectSameAsReference(j.topRows<3>() * t.asDiagonal(), &ws, "translation, trial " + std::to_string(trial));
      ExpectSameAsReference(j.bottomRows<3>() * t.asDiagonal(), &ws, "rotation, trial " + std::to_string(trial));
      DepthErrorWorkspace dws(head);
      const Triangulation tri = NominalPointAndGradient(head, q, Eigen::Vector2d(0.3 * u01(rng), -0.2), &dws);
      if (tri.status == TriangulationStatus::kOk) {
        ExpectSameAsReference(dws.gradient * t.asDiagonal(), &ws, "depth, trial " + std::to_string(trial));
        ++compared;
      }
      compared += 2;
    }
  }
  EXPECT_GT(compared, 400);
}

}  // namespace
}  // namespace avs
