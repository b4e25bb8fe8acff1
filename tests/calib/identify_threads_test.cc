// Identification on several threads gives the one-thread answer bit for bit: the solve and the
// analysis split their work by frame (never by thread) and sum the frames' parts in frame order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "calib/identify.h"
#include "identify_synthetic.h"
#include "calib/random_capture.h"
#include "model/units.h"
#include "random_head.h"
#include "model/io/head_file.h"

namespace avs {
namespace {

void ExpectSameBits(const CaptureData& data, IdentifyOptions opt, int threads) {
  opt.num_threads = 1;
  const IdentificationResult one = IdentifyHead(data, opt);
  opt.num_threads = threads;
  const IdentificationResult two = IdentifyHead(data, opt);
  ASSERT_TRUE(one.converged && two.converged);
  ASSERT_EQ(one.estimate.size(), two.estimate.size());
  EXPECT_EQ(one.measured, two.measured);
  EXPECT_EQ(one.summary.iterations, two.summary.iterations);
  for (int i = 0; i < one.estimate.size(); ++i) {
    EXPECT_EQ(one.estimate[i], two.estimate[i]) << one.layout.labels[i];
    if (std::isnan(one.sigma[i]))  // not measured
      EXPECT_TRUE(std::isnan(two.sigma[i])) << one.layout.labels[i];
    else
      EXPECT_EQ(one.sigma[i], two.sigma[i]) << one.layout.labels[i];
  }
  for (size_t f = 0; f < one.joint_offsets.size(); ++f)
    for (int j = 0; j < one.joint_offsets[f].size(); ++j) EXPECT_EQ(one.joint_offsets[f][j], two.joint_offsets[f][j]);
  EXPECT_EQ(one.noise.pixel_sigma, two.noise.pixel_sigma);
  EXPECT_EQ(one.rms_after, two.rms_after);
}

TEST(IdentifyThreads, TwoThreadsGiveTheOneThreadResult) {
  const io::HeadFile file = io::LoadHeadFile("datasets/heads/triclops.yaml");
  testing::SyntheticOptions so;
  so.seed = 5;
  ExpectSameBits(testing::MakeSyntheticCapture(file.head, so).data, IdentifyOptions(), 2);
}

// Random heads (a prismatic slide with cameras on different links, skew vergence axes), outliers
// under the Huber loss, intrinsics estimated, on 2 and 3 threads.
TEST(IdentifyThreads, RandomHeadsGiveTheOneThreadResult) {
  uint64_t seed = 3;
  for (testing::HeadFamily family : {testing::HeadFamily::kSlide, testing::HeadFamily::kSkewVergence}) {
    SCOPED_TRACE(testing::HeadFamilyName(family));
    std::mt19937_64 rng(seed);
    const Head head = testing::RandomCameraHead(family, &rng);
    testing::RandomCaptureOptions co;
    co.seed = seed++;
    co.outlier_fraction = 0.02;
    co.intrinsics_start_error = 0.01;
    const testing::RandomCapture cap = testing::MakeRandomCapture(head, testing::RandomErrors(head, &rng, DegToRad(0.3), 0.3), co);
    IdentifyOptions opt;
    opt.estimate_intrinsics = true;
    ExpectSameBits(cap.data, opt, 2);
    ExpectSameBits(cap.data, opt, 3);
  }
}

}  // namespace
}  // namespace avs
