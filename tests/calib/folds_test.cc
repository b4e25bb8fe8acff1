// K-fold repeatability (calib/folds.h): the jackknife relation it rests on, checked on a toy
// estimator by Monte Carlo, and on a synthetic TRICLOPS capture whose σ are honest (independent
// pixel noise, no encoder noise), where the ratio must come out near 1.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "calib/folds.h"
#include "identify_synthetic.h"
#include "model/io/head_file.h"

namespace avs {
namespace {

TEST(Folds, FramesGoRoundRobin) {
  const auto f = FoldFrames(11, 3);
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[0], (std::vector<int>{0, 3, 6, 9}));
  EXPECT_EQ(f[2], (std::vector<int>{2, 5, 8}));
  EXPECT_THROW(FoldFrames(10, 1), IdentifyError);
  EXPECT_THROW(FoldFrames(2, 2), IdentifyError);  // a fit of 1 frame
}

// The derivation in calib/folds.h: for a mean of N independent values with σ² = Var(mean),
// K leave-one-fold-out means have E[sample variance] = Kσ²/(K−1)². Independent of the code.
TEST(Folds, JackknifeRelationOfTheDocsHolds) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 1);
  for (int k : {3, 5, 10}) {
    const int n = 40, reps = 20000;
    const double sigma2 = 1.0 / n;  // variance of the mean of n unit values
    double mean_s2 = 0;
    for (int rep = 0; rep < reps; ++rep) {
      std::vector<double> z(n);
      for (double& v : z) v = g(rng);
      std::vector<double> est(k, 0);
      std::vector<int> cnt(k, 0);
      for (int i = 0; i < k; ++i)
        for (int f = 0; f < n; ++f)
          if (f % k != i) est[i] += z[f], ++cnt[i];
      double m = 0;
      for (int i = 0; i < k; ++i) est[i] /= cnt[i], m += est[i] / k;
      double ss = 0;
      for (double e : est) ss += (e - m) * (e - m);
      mean_s2 += ss / (k - 1) / reps;
    }
    EXPECT_NEAR(mean_s2 / sigma2, static_cast<double>(k) / ((k - 1) * (k - 1)), 0.03 * k / ((k - 1.0) * (k - 1)))
        << "K = " << k;
  }
}

TEST(Folds, HonestSigmaGiveRatiosNearOne) {
  static const io::HeadFile file = io::LoadHeadFile("datasets/heads/triclops.yaml");
  testing::SyntheticOptions o;
  o.frames = 40;
  o.seed = 8;
  const testing::SyntheticCapture s = MakeSyntheticCapture(file.head, o);
  const IdentifyOptions opt;
  const IdentificationResult full = IdentifyHead(s.data, opt);
  ASSERT_TRUE(full.converged);
  const FoldsReport rep = RunFolds(s.data, opt, 5, full);
  EXPECT_TRUE(rep.warnings.empty()) << rep.Format();
  EXPECT_GE(rep.ratios, 10);  // the 10 link errors TRICLOPS measures on their own
  EXPECT_GT(rep.rms_ratio, 0.7) << rep.Format();
  EXPECT_LT(rep.rms_ratio, 1.4) << rep.Format();
  std::printf("5 folds, %d ratios: RMS %.3f, max %.3f\n", rep.ratios, rep.rms_ratio, rep.max_ratio);
  for (const FoldLine& l : rep.lines) {
    EXPECT_EQ(l.folds.size(), 5u);
    if (l.measured_folds == 5) {
      EXPECT_TRUE(std::isfinite(l.ratio)) << l.label;
    }
  }
  EXPECT_NE(rep.Format().find("jackknife"), std::string::npos);
  EXPECT_NE(rep.Json().find("\"rms_ratio\""), std::string::npos);
}

}  // namespace
}  // namespace avs
