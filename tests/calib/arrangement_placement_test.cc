// A second target placement for TRICLOPS (issue 13): the same number of frames, all with the
// board at 900 mm, or half at 900 mm and half with a second static board at 1700 mm (two targets,
// each its own pose block, at the CaptureData level). The σ of the length errors (dd, dr) are
// printed for both (quoted in docs/identification.md) and the second placement must shrink them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "calib/identify.h"
#include "identify_synthetic.h"
#include "model/io/head_file.h"

namespace avs {
namespace {

const Head& Triclops() {
  static const io::HeadFile file = io::LoadHeadFile("datasets/heads/triclops.yaml");
  return file.head;
}

testing::SyntheticOptions Options(double distance, int frames, uint64_t seed) {
  testing::SyntheticOptions o;
  o.frames = frames;
  o.target_distance = distance;
  o.seed = seed;
  o.joint_noise = DegToRad(0.005);
  return o;
}

// σ (in) of the measured length errors of a capture; NaN where not measured.
std::vector<double> LengthSigmas(const IdentificationResult& r, const Head& head) {
  std::vector<double> s;
  for (int k = 0; k < head.num_errors(); ++k)
    if (!DhIsAngular(k % 4)) s.push_back(r.measured[k] ? r.sigma[k] / 25.4 : NAN);
  return s;
}

// Half the frames with the board at 900 mm (target "near"), half with a second board at `second`
// mm (target "far"): the same truth (same seed: link errors and mounts are drawn first).
CaptureData TwoPlacements(const Head& head, int frames, double second, testing::SyntheticCapture* near,
                          testing::SyntheticCapture* far) {
  *near = testing::MakeSyntheticCapture(head, Options(900, frames / 2, 21));
  *far = testing::MakeSyntheticCapture(head, Options(second, frames - frames / 2, 21));
  CaptureData two = near->data;
  TargetMount a, b;
  a.name = "near", b.name = "far";
  two.targets = {a, b};
  for (int f = 0; f < far->data.num_frames(); ++f) {
    two.frame_joints.push_back(far->data.frame_joints[f]);
    two.frame_ids.push_back("far-" + far->data.FrameName(f));
  }
  for (CornerObservation o : far->data.observations) {
    o.frame += near->data.num_frames();
    o.target = 1;
    two.observations.push_back(o);
  }
  return two;
}

TEST(ArrangementPlacement, ASecondBoardAtAnotherDistanceAgainstOnePlacement) {
  const Head& head = Triclops();
  const int frames = 40;
  IdentifyOptions opt;
  opt.joint_noise = Eigen::VectorXd::Constant(head.num_joints(), DegToRad(0.005));
  const testing::SyntheticCapture one = testing::MakeSyntheticCapture(head, Options(900, frames, 21));
  const IdentificationResult r1 = IdentifyHead(one.data, opt);
  ASSERT_TRUE(r1.converged);
  const std::vector<double> s1 = LengthSigmas(r1, head);
  std::vector<std::string> names;
  for (int k = 0; k < head.num_errors(); ++k)
    if (!DhIsAngular(k % 4)) names.push_back(head.ErrorLabel(k));
  std::printf("sigma (in) of TRICLOPS' length errors, %d frames, 0.3 px, encoder 0.005 deg\n%-10s %10s", frames,
              "error", "900 only");
  const double seconds[] = {500, 650, 1300, 1700};
  std::vector<std::vector<double>> s2;
  for (double d2 : seconds) {
    testing::SyntheticCapture near, far;
    const CaptureData two = TwoPlacements(head, frames, d2, &near, &far);
    ASSERT_EQ((near.link_errors - far.link_errors).norm(), 0);
    const IdentificationResult r2 = IdentifyHead(two, opt);
    ASSERT_TRUE(r2.converged);
    EXPECT_EQ(r2.layout.labels[r2.layout.TargetOffset(1)], "target[far].tx");
    s2.push_back(LengthSigmas(r2, head));
    // Measured length errors within 3σ of the truth.
    for (int k = 0; k < head.num_errors(); ++k)
      if (!DhIsAngular(k % 4) && r2.measured[k]) {
        EXPECT_LT(std::abs(r2.estimate[k] - near.link_errors[k]), 3 * r2.sigma[k]) << head.ErrorLabel(k) << " " << d2;
      }
    std::printf(" %9.0f", d2);
  }
  std::printf("   (+ 900, half the frames each)\n");
  double best = 1e9;
  for (size_t i = 0; i < names.size(); ++i) {
    if (std::isnan(s1[i]) && std::isnan(s2[0][i])) continue;
    std::printf("%-10s %10.5f", names[i].c_str(), s1[i]);
    for (const auto& s : s2) std::printf(" %9.5f", s[i]);
    std::printf("\n");
  }
  for (size_t j = 0; j < s2.size(); ++j) {
    double lr = 0;
    int n = 0;
    for (size_t i = 0; i < names.size(); ++i)
      if (std::isfinite(s1[i]) && std::isfinite(s2[j][i])) lr += std::log(s2[j][i] / s1[i]), ++n;
    const double geo = std::exp(lr / std::max(n, 1));
    best = std::min(best, geo);
    std::printf("second board at %.0f mm: geometric-mean sigma ratio %.2f over %d length errors\n", seconds[j], geo, n);
  }
  EXPECT_LT(best, 1.0);
}

}  // namespace
}  // namespace avs
