// Issue 10, defect 13: libapriltag's family setup fails only through errno (and a line on
// stderr); the adapter must turn that into an error instead of building a detector without a
// decode table.
#include "calib/apriltag_adapter.h"

#include <gtest/gtest.h>

#include <string>

namespace avs::calib {
namespace {

TEST(AprilTagAdapter, MaxHammingOutsideWhatLibapriltagSupportsIsAnError) {
  for (int bits : {-1, 4, 7}) {
    AprilTagSettings s;
    s.max_hamming = bits;
    try {
      AprilTagDetector detector("tag36h11", s);
      ADD_FAILURE() << "max_hamming " << bits << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), "max_hamming must be 0 to 3 (bits corrected), got " + std::to_string(bits));
    }
  }
}

TEST(AprilTagAdapter, SupportedSettingsBuildAWorkingDetector) {
  for (int bits : {0, 1, 2}) {
    AprilTagSettings s;
    s.max_hamming = bits;
    AprilTagDetector detector("tag16h5", s);
    EXPECT_TRUE(detector.Detect(cv::Mat(64, 64, CV_8UC1, cv::Scalar(128))).empty());
  }
}

}  // namespace
}  // namespace avs::calib
