// Issue 10, defect 13: libapriltag's family setup fails only through errno (and a line on
// stderr); the adapter must turn that into an error instead of building a detector without a
// decode table.
#include "calib/apriltag_adapter.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <thread>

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

std::vector<RawTagDetection> DetectFile(const AprilTagDetector& d, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  return d.Detect(DecodeGrayImage(bytes.str()));
}

void ExpectSame(const std::vector<RawTagDetection>& a, const std::vector<RawTagDetection>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].tag_id, b[i].tag_id);
    EXPECT_EQ(a[i].hamming, b[i].hamming);
    EXPECT_EQ(a[i].decision_margin, b[i].decision_margin);
    for (int k = 0; k < 4; ++k) EXPECT_EQ(a[i].corners[k], b[i].corners[k]);
  }
}

// Detectors of one family share its decode table (built once): concurrent detection on two
// threads gives exactly one detector's answer, and the table outlives whichever detector built
// it, until the last one goes (then a new detector builds it again). Run under TSan by CI.
TEST(AprilTagAdapter, DetectorsShareOneDecodeTableAcrossThreads) {
  AprilTagSettings s;
  s.quad_decimate = 1;
  const std::string left = "datasets/triclops-sim/images/f000-left.png", right = "datasets/triclops-sim/images/f001-right.png";
  std::vector<RawTagDetection> ref_left, ref_right;
  {
    const AprilTagDetector reference("tag36h11", s);
    ref_left = DetectFile(reference, left), ref_right = DetectFile(reference, right);
  }
  ASSERT_GT(ref_left.size(), 10u);
  auto first = std::make_unique<AprilTagDetector>("tag36h11", s);
  const AprilTagDetector second("tag36h11", s);
  std::vector<RawTagDetection> a, b;
  std::thread t1([&] { a = DetectFile(*first, left); });
  std::thread t2([&] { b = DetectFile(second, right); });
  t1.join();
  t2.join();
  ExpectSame(a, ref_left);
  ExpectSame(b, ref_right);
  first.reset();  // the detector the table was first shared from goes: the table stays
  ExpectSame(DetectFile(second, left), ref_left);
  AprilTagSettings other = s;
  other.max_hamming = 1;  // another table (fewer corrected bits), beside the first
  ExpectSame(DetectFile(AprilTagDetector("tag36h11", other), left), ref_left);
}

}  // namespace
}  // namespace avs::calib
