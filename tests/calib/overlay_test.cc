// `avs detect --overlay` (calib/overlay.h): the overlay is the image, same size, with a mark at
// every detected corner, and reads back as a PNG.
#include <gtest/gtest.h>

#include "calib/apriltag_adapter.h"
#include "calib/dataset.h"
#include "calib/detection.h"
#include "calib/identify_input.h"
#include "calib/overlay.h"
#include "model/kinematics.h"
#include "model/io/input_file.h"

namespace avs::calib {
namespace {

TEST(Overlay, MarksEveryDetectedCorner) {
  const Dataset d = LoadDataset(std::string(AVS_SOURCE_DIR) + "/datasets/triclops-sim");
  const cv::Mat gray = DecodeGrayImage(io::ReadInputFile(d.dir + "/" + d.frames[0].images[0]));
  ASSERT_FALSE(gray.empty());
  DetectOptions options;
  AprilTagDetector detector(d.targets[0].family, options.detector);
  std::vector<TagDetection> tags;
  std::vector<DroppedTag> dropped;
  DetectImage(detector, d.targets[0], gray, &tags, &dropped);
  ASSERT_GT(tags.size(), 10u);
  const cv::Mat back = DecodeGrayImage(EncodeOverlayPng(DrawDetections(gray, tags)));
  ASSERT_EQ(back.size(), gray.size());
  // At every corner the drawing (black outline, white core) replaced the image's pixels nearby.
  for (const TagDetection& t : tags)
    for (const Eigen::Vector2d& c : t.corners) {
      const int x = static_cast<int>(std::lround(c.x())), y = static_cast<int>(std::lround(c.y()));
      int changed = 0;
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          const int xx = std::clamp(x + dx, 0, gray.cols - 1), yy = std::clamp(y + dy, 0, gray.rows - 1);
          changed += back.at<uint8_t>(yy, xx) != gray.at<uint8_t>(yy, xx);
        }
      EXPECT_GE(changed, 5) << "tag " << t.tag_id;
    }
  // Far from every tag the image is untouched.
  EXPECT_EQ(back.at<uint8_t>(gray.rows - 2, 2), gray.at<uint8_t>(gray.rows - 2, 2));
}

}  // namespace
}  // namespace avs::calib

namespace avs::calib {
namespace {

// The per-corner residuals of `avs identify` (JSON, overlays) are the reprojection of the
// identified head, recomputed here from the model's forward kinematics and the pinhole model.
TEST(Overlay, IdentifiedCornerResidualsAreTheReprojectionErrors) {
  DetectOptions detect;
  detect.write_cache = false;  // datasets/ is never written
  const auto input = LoadCaptureForIdentification(std::string(AVS_SOURCE_DIR) + "/datasets/triclops-sim", detect);
  IdentifyOptions opt;
  opt.num_threads = 2;
  const IdentificationResult r = IdentifyHead(input->data, opt);
  ASSERT_TRUE(r.converged);
  const std::vector<CornerResidual> res = IdentifiedCornerResiduals(input->data, opt, r);
  ASSERT_EQ(res.size(), input->data.observations.size());
  const Head head = r.CompensatedHead(*input->data.head);
  KinematicsData kd(head);
  double worst = 0, sum2 = 0;
  for (size_t i = 0; i < res.size(); ++i) {
    const CornerObservation& o = input->data.observations[i];
    ForwardKinematics(head, input->data.frame_joints[o.frame] + r.joint_offsets[o.frame], nullptr, &kd);
    const Eigen::Vector3d p = BaseFromCamera(head, kd, o.camera).inverse() * (r.base_from_target * o.target_point);
    const auto k = r.intrinsics[o.camera].ToArray();
    const Eigen::Vector2d projected = ProjectPoint<double>(k.data(), p);
    worst = std::max(worst, (res[i].residual - (projected - o.pixel)).norm());
    sum2 += res[i].residual.squaredNorm();
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_NEAR(std::sqrt(sum2 / (2.0 * res.size())), r.rms_after, 1e-9);
  // Coverage counts every observation once.
  int counted = 0;
  for (const CoverageMap& m : CornerCoverage(input->data))
    for (int v : m.counts) counted += v;
  EXPECT_EQ(counted, static_cast<int>(res.size()));
}

}  // namespace
}  // namespace avs::calib
