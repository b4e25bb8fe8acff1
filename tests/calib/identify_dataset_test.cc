// The identification on the shipped synthetic capture, from the detected corners (not the
// ground-truth pixels), judged against the dataset's ground truth.
#include <gtest/gtest.h>

#include <map>

#include "calib/identify.h"
#include "calib/identify_input.h"
#include "calib/identify_report.h"
#include "model/units.h"

namespace avs {
namespace {

TEST(IdentifyDataset, ShippedTriclopsSimWithin3SigmaOfTheTruth) {
  calib::DetectOptions detect;
  detect.write_cache = false;  // the test must not change the dataset folder
  const auto input = LoadCaptureForIdentification("datasets/triclops-sim", detect);
  ASSERT_TRUE(input->truth);
  ASSERT_TRUE(input->detection);
  EXPECT_EQ(input->detection->images_skipped, 0);
  const IdentificationResult r = IdentifyHead(input->data, IdentifyOptions{});
  ASSERT_TRUE(r.converged) << r.message;

  // The same 10 link errors measured as before: all but TRICLOPS' null directions (the pan
  // link's dθ, dd against the target; each last link's four against its mount), every one
  // within 3σ of the truth, with σ from errors in variables (the joint-reading σ estimated).
  const Head& head = input->head_file.head;
  const TruthComparison t = CompareWithTruth(r, input->truth->link_errors);
  ASSERT_EQ(static_cast<int>(t.lines.size()), head.num_errors() - (2 + 4 * head.num_cameras()));
  EXPECT_TRUE(r.noise.trusted) << r.noise.note;
  // The simulation's encoder noise is 0.01° on every joint (datasets/triclops-sim/simulation.yaml).
  for (int j = 0; j < head.num_joints(); ++j) EXPECT_NEAR(RadToDeg(r.noise.joint_sigma[j]), 0.01, 0.003) << j;
  // On TRICLOPS nothing is left for combinations: each null direction is a single link error.
  EXPECT_TRUE(r.combinations.empty());
  for (const auto& l : t.lines)
    EXPECT_LE(std::abs(l.z), 3.0) << input->head_file.head.ErrorLabel(l.index) << " truth " << l.truth << " estimate "
                                  << l.estimate << " sigma " << l.sigma;
  RecordProperty("max_abs_z", std::to_string(t.max_abs_z));

  // Reprojection RMS close to what the data carries: the detected corners' own error against the
  // true pixels (computed here from the ground truth), plus the joint readings' noise.
  std::map<std::tuple<int, int, int, int>, Eigen::Vector2d> truth_pixel;
  for (size_t f = 0; f < input->truth->corners.size(); ++f)
    for (size_t c = 0; c < input->truth->corners[f].size(); ++c)
      for (const calib::TrueCorner& tc : input->truth->corners[f][c])
        truth_pixel[{static_cast<int>(f), static_cast<int>(c), tc.tag_id, tc.corner}] = tc.pixel;
  double sum = 0;
  int n = 0;
  for (const CornerObservation& o : input->data.observations) {
    auto it = truth_pixel.find({o.frame, o.camera, o.tag_id, o.corner});
    if (it == truth_pixel.end()) continue;
    sum += (o.pixel - it->second).squaredNorm();
    ++n;
  }
  ASSERT_GT(n, 1000);
  const double detection_rms = std::sqrt(sum / (2.0 * n));  // per axis, like r.rms_after
  RecordProperty("detection_rms_px", std::to_string(detection_rms));
  RecordProperty("rms_after_px", std::to_string(r.rms_after));
  EXPECT_GT(r.rms_after, 0.8 * detection_rms);  // the model does not fit the noise away
  EXPECT_LT(r.rms_after, 3.0 * detection_rms);  // and leaves no systematic error
  EXPECT_LT(r.rms_after, 0.5);
}

}  // namespace
}  // namespace avs
