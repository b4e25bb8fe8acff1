// Identification on synthetic TRICLOPS observations (datasets/heads/triclops.yaml, plan-1 sized
// errors, a 6×8-tag target 0.9 m ahead, 50 joint configurations, 0.3 px noise).
#include "calib/identify.h"

#include <gtest/gtest.h>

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
    if (!r.determined[i]) continue;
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
  std::printf("after: %s", r.after.Describe(r.layout.labels).c_str());
  ASSERT_TRUE(r.converged);
  std::string log;
  EXPECT_EQ(CountBeyond(r, cap.link_errors, 3.0, &log), 0) << log;
  for (int i = 0; i < Triclops().num_errors(); ++i)
    if (r.determined[i])
      std::printf("%-12s true %+.6f est %+.6f sigma %.6f\n", r.layout.labels[i].c_str(), cap.link_errors[i], r.estimate[i], r.sigma[i]);
  EXPECT_NEAR(r.rms_after, so.noise, 0.03);
  EXPECT_EQ(r.before.resolved.size(), 10u);
}

}  // namespace
}  // namespace avs
