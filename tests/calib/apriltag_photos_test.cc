// The detection front end on real photographs (tests/data/apriltag-photos, CC BY-SA 2.0, see
// its README.md): decoding, grey conversion, the pixel-convention shift and the corner order
// must give what the upstream AprilTag test suite (release 3.4.2) expects.
//
// With Debian's libapriltag 3.3.0 every reference tag is found and every corner agrees to
// better than 1e-4 px after the shift (the reference files print four decimals): the detector
// code these photos exercise gives the same numbers in 3.3.0 as in 3.4.2. We still test at the
// suite's own tolerance of 0.1 px, so a later library with small numerical changes passes
// while a convention error (0.5 px) or a decoder change (up to ~0.14 px) fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>

#include "calib/apriltag_adapter.h"

namespace avs::calib {
namespace {

const std::string kDir = std::string(AVS_SOURCE_DIR) + "/tests/data/apriltag-photos/";

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Ref {
  int id;
  std::array<Eigen::Vector2d, 4> c;
};

std::vector<Ref> LoadReference(const std::string& path) {
  std::vector<Ref> out;
  std::ifstream in(path);
  std::string line;
  const std::regex re(R"((\d+), \(([-\d.]+) ([-\d.]+)\), \(([-\d.]+) ([-\d.]+)\), \(([-\d.]+) ([-\d.]+)\), \(([-\d.]+) ([-\d.]+)\))");
  while (std::getline(in, line)) {
    std::smatch m;
    if (!std::regex_search(line, m, re)) continue;
    Ref r;
    r.id = std::stoi(m[1]);
    for (int k = 0; k < 4; ++k) r.c[k] = Eigen::Vector2d(std::stod(m[2 + 2 * k]), std::stod(m[3 + 2 * k]));
    out.push_back(r);
  }
  return out;
}

class Photos : public ::testing::TestWithParam<std::string> {};

TEST_P(Photos, FrontEndReproducesReferenceDetections) {
  const std::string name = GetParam();
  const cv::Mat gray = DecodeGrayImage(ReadAll(kDir + name + ".jpg"));
  ASSERT_FALSE(gray.empty());
  EXPECT_EQ(gray.cols, 799);
  EXPECT_EQ(gray.rows, 533);
  const std::vector<Ref> ref = LoadReference(kDir + name + ".txt");
  ASSERT_FALSE(ref.empty());
  // The suite's settings: detector defaults, tag36h11 only.
  AprilTagDetector detector("tag36h11");
  const std::vector<RawTagDetection> found = detector.Detect(gray);
  EXPECT_EQ(found.size(), ref.size());
  // Match each reference tag to a detection (the suite sorts; we match by nearest centre).
  double worst = 0;
  for (const Ref& r : ref) {
    Eigen::Vector2d rc = Eigen::Vector2d::Zero();
    for (const auto& p : r.c) rc += p / 4;
    const RawTagDetection* best = nullptr;
    double best_d = 1e9;
    for (const RawTagDetection& d : found) {
      Eigen::Vector2d dc = Eigen::Vector2d::Zero();
      for (const auto& p : d.corners) dc += p / 4;
      const double dist = (dc + Eigen::Vector2d(0.5, 0.5) - rc).norm();
      if (dist < best_d) best_d = dist, best = &d;
    }
    ASSERT_TRUE(best && best_d < 2) << "reference tag at " << rc.transpose() << " not found";
    EXPECT_EQ(best->tag_id, r.id);
    for (int k = 0; k < 4; ++k) {
      // Reference corners are in libapriltag's convention (centres at +0.5).
      const Eigen::Vector2d expected = r.c[k] - Eigen::Vector2d(0.5, 0.5);
      const double e = (best->corners[k] - expected).norm();
      worst = std::max(worst, e);
      EXPECT_LT(e, 0.1) << "corner " << k << " of the tag at " << rc.transpose();
    }
  }
  RecordProperty("worst_corner_difference_px", std::to_string(worst));
  std::cout << name << ": " << found.size() << " tags, worst corner difference " << worst << " px\n";
}

INSTANTIATE_TEST_SUITE_P(Real, Photos,
                         ::testing::Values("33369213973_9d9bb4cc96_c", "34085369442_304b6bafd9_c",
                                           "34139872896_defdb2f8d9_c"));

}  // namespace
}  // namespace avs::calib
