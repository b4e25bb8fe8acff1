// Identification on several threads (Ceres evaluates residual blocks in parallel and sums the
// per-thread parts) gives the one-thread answer to rounding: every estimate, sigma and verdict.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "calib/identify.h"
#include "identify_synthetic.h"
#include "model/io/head_file.h"

namespace avs {
namespace {

TEST(IdentifyThreads, TwoThreadsGiveTheOneThreadResult) {
  const io::HeadFile file = io::LoadHeadFile("datasets/heads/triclops.yaml");
  testing::SyntheticOptions so;
  so.seed = 5;
  const auto cap = testing::MakeSyntheticCapture(file.head, so);
  IdentifyOptions opt;
  opt.num_threads = 1;
  const IdentificationResult one = IdentifyHead(cap.data, opt);
  opt.num_threads = 2;
  const IdentificationResult two = IdentifyHead(cap.data, opt);
  ASSERT_TRUE(one.converged && two.converged);
  ASSERT_EQ(one.estimate.size(), two.estimate.size());
  EXPECT_EQ(one.measured, two.measured);
  for (int i = 0; i < one.estimate.size(); ++i) {
    // 1e-12 of the value's scale (at least 1 mm or 1 rad): far below any digit avs prints.
    const double scale = std::max(1.0, std::abs(one.estimate[i]));
    EXPECT_NEAR(one.estimate[i], two.estimate[i], 1e-12 * scale) << one.layout.labels[i];
    if (std::isnan(one.sigma[i]))  // not measured
      EXPECT_TRUE(std::isnan(two.sigma[i])) << one.layout.labels[i];
    else
      EXPECT_NEAR(one.sigma[i], two.sigma[i], 1e-12 * std::max(1.0, one.sigma[i])) << one.layout.labels[i];
  }
  EXPECT_NEAR(one.rms_after, two.rms_after, 1e-12);
}

}  // namespace
}  // namespace avs
