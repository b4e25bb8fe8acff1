// `avs detect --overlay` (calib/overlay.h): the overlay is the image, same size, with a mark at
// every detected corner, and reads back as a PNG.
#include <gtest/gtest.h>

#include "calib/apriltag_adapter.h"
#include "calib/dataset.h"
#include "calib/detection.h"
#include "calib/overlay.h"
#include "model/io/input_file.h"

namespace avs::calib {
namespace {

TEST(Overlay, MarksEveryDetectedCorner) {
  const Dataset d = LoadDataset(std::string(AVS_SOURCE_DIR) + "/datasets/triclops-sim");
  const cv::Mat gray = DecodeGrayImage(io::ReadInputFile(d.dir + "/" + d.frames[0].images[0]));
  ASSERT_FALSE(gray.empty());
  DetectOptions options;
  AprilTagDetector detector(d.target.family, options.detector);
  std::vector<TagDetection> tags;
  std::vector<DroppedTag> dropped;
  DetectImage(detector, d.target, gray, &tags, &dropped);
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
