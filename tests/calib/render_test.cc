// The renderer against the projection model, through the detector: corner order, pixel
// convention and accuracy of rendered corners (small renders, so CI stays fast).
#include <gtest/gtest.h>

#include <iostream>
#include <map>

#include "calib/apriltag_adapter.h"
#include "calib/render.h"

namespace avs::calib {
namespace {

CameraIntrinsics Camera(int w, int h, double f) {
  CameraIntrinsics k;
  k.width = w, k.height = h, k.fx = f, k.fy = f * 1.002, k.cx = w / 2.0 - 0.3, k.cy = h / 2.0 + 0.7;
  k.k1 = -0.15, k.k2 = 0.08, k.p1 = 0.0005, k.p2 = -0.0004;
  return k;
}

Target Board(int rows, int cols, double size) {
  Target t;
  t.rows = rows, t.cols = cols, t.tag_size_mm = size, t.spacing_mm = size / 4;
  return t;
}

// camera_from_target looking at the board centre from `distance` mm, the board turned by
// `tilt` rad about its vertical axis then `roll` about the optical axis.
Eigen::Isometry3d Pose(const Target& t, double distance, double tilt, double roll, double dx = 0, double dy = 0) {
  const Eigen::Vector3d centre(t.width_mm() / 2, t.height_mm() / 2, 0);
  Eigen::Isometry3d camera_from_target = Eigen::Isometry3d::Identity();
  camera_from_target.linear() = (Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(0.3 * tilt, Eigen::Vector3d::UnitX()))
                                    .toRotationMatrix();
  camera_from_target.translation() = Eigen::Vector3d(dx, dy, distance) - camera_from_target.linear() * centre;
  return camera_from_target;
}

struct Stats {
  double sum_sq = 0;
  int corners = 0, expected_tags = 0, found_expected = 0, wrong_ids = 0;
  double big_sum_sq = 0;  // tags above 80 px
  int big_corners = 0;
};

// Detector settings of `avs detect` (calib/detection.h): library defaults but quad_decimate 1.
AprilTagSettings DatasetSettings() {
  AprilTagSettings s;
  s.quad_decimate = 1.0;
  return s;
}

// Renders one view, detects, and scores the tags that are fully in view and at least min_px
// across (every edge): corner error against the projection of the true corners.
void Measure(const Target& t, const CameraIntrinsics& k, const Eigen::Isometry3d& pose, const RenderOptions& o,
             uint64_t frame, Stats* s, const AprilTagSettings& settings = DatasetSettings(), double min_px = 20) {
  const BoardTexture board(t);
  const cv::Mat img = RenderView(board, k, pose, o, RenderKey{3, frame, 0});
  AprilTagDetector det(t.family, settings);
  std::map<int, RawTagDetection> found;
  for (const RawTagDetection& d : det.Detect(img)) {
    if (!t.HasTag(d.tag_id)) {
      ++s->wrong_ids;
      continue;
    }
    found[d.tag_id] = d;
  }
  for (int id : t.TagIds()) {
    const auto corners = *TagCorners(t, id);
    std::array<Eigen::Vector2d, 4> px;
    bool in_view = true;
    double min_edge = 1e9, max_edge = 0;
    for (int c = 0; c < 4; ++c) {
      const Eigen::Vector3d p = pose * corners[c];
      px[c] = Project(k, p);
      in_view = in_view && p.z() > 0 && px[c].x() >= 2 && px[c].y() >= 2 && px[c].x() <= k.width - 3 &&
                px[c].y() <= k.height - 3;
    }
    for (int c = 0; c < 4; ++c) {
      min_edge = std::min(min_edge, (px[c] - px[(c + 1) % 4]).norm());
      max_edge = std::max(max_edge, (px[c] - px[(c + 1) % 4]).norm());
    }
    if (!in_view || min_edge < min_px) continue;
    ++s->expected_tags;
    auto it = found.find(id);
    if (it == found.end()) continue;
    ++s->found_expected;
    for (int c = 0; c < 4; ++c) {
      const double e2 = (it->second.corners[c] - px[c]).squaredNorm();
      if (max_edge > 80) {
        s->big_sum_sq += e2;
        ++s->big_corners;
      } else {
        s->sum_sq += e2;
        ++s->corners;
      }
    }
  }
}

// Tags 20-200 px across, up to 60° of tilt, noise, blur and uneven lighting.
Stats Sweep(bool distortion) {
  CameraIntrinsics k = Camera(480, 360, 520);
  if (!distortion) k.k1 = k.k2 = k.p1 = k.p2 = 0;
  RenderOptions o;
  o.noise_sigma = 0.5;
  o.blur_sigma_px = 0.8;
  o.lighting = 0.3;
  Stats s;
  uint64_t frame = 0;
  // Small tags far away (about 20-30 px), medium tags (40-70 px), one big tag (about 200 px).
  const Target small = Board(4, 5, 20), medium = Board(3, 4, 40), big = Board(1, 1, 100);
  for (double tilt : {0.0, 0.5, 0.8, 1.047}) {
    Measure(small, k, Pose(small, 480, tilt, 0.2), o, frame++, &s);
    Measure(medium, k, Pose(medium, 520, tilt, -0.4), o, frame++, &s);
    Measure(medium, k, Pose(medium, 320, -tilt, 1.2, 20, -10), o, frame++, &s);
    Measure(big, k, Pose(big, 250, tilt, 0.7), o, frame++, &s);
  }
  return s;
}

TEST(Render, CornerOrderAndConventionMatchProjection) {
  const Target t = Board(2, 3, 40);
  const CameraIntrinsics k = Camera(320, 240, 400);
  RenderOptions o;
  o.noise_sigma = 0;
  o.lighting = 0;
  Stats s;
  Measure(t, k, Pose(t, 500, 0.2, 0.1), o, 0, &s);
  ASSERT_EQ(s.expected_tags, 6);
  EXPECT_EQ(s.found_expected, 6);
  EXPECT_EQ(s.wrong_ids, 0);
  // A wrong corner order would be tens of px off; a half-pixel shift 0.7 px.
  EXPECT_LT(std::sqrt(s.sum_sq / s.corners), 0.15);
}

TEST(Render, IsDeterministic) {
  const Target t = Board(2, 2, 30);
  const CameraIntrinsics k = Camera(160, 120, 200);
  const BoardTexture board(t);
  const RenderOptions o;
  const cv::Mat a = RenderView(board, k, Pose(t, 400, 0.3, 0), o, RenderKey{5, 1, 0});
  const cv::Mat b = RenderView(board, k, Pose(t, 400, 0.3, 0), o, RenderKey{5, 1, 0});
  const cv::Mat c = RenderView(board, k, Pose(t, 400, 0.3, 0), o, RenderKey{5, 2, 0});
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 0);  // noise differs per frame
}

// The accuracy figure of issue 3, on a pinhole camera: the detector fits straight edges, so this
// measures renderer + detector without the lens.
TEST(Render, DetectedCornersAgreeWithTruth) {
  const Stats s = Sweep(false);
  const double rms = std::sqrt((s.sum_sq + s.big_sum_sq) / (s.corners + s.big_corners));
  const double rate = static_cast<double>(s.found_expected) / s.expected_tags;
  std::cout << "pinhole: corner RMS " << rms << " px over " << s.corners + s.big_corners << " corners; detected "
            << s.found_expected << " of " << s.expected_tags << " tags fully in view and >= 20 px (" << 100 * rate
            << " %)\n";
  RecordProperty("corner_rms_px", std::to_string(rms));
  RecordProperty("detection_rate", std::to_string(rate));
  EXPECT_GT(s.expected_tags, 100);
  EXPECT_LE(rms, 0.15);
  EXPECT_GE(rate, 0.99);
  EXPECT_EQ(s.wrong_ids, 0);
}

// The same with the lens distortion of the shipped dataset (k1 = -0.15). Tags up to 80 px meet
// the same bound. Big tags do not: a tag's edges are curved in a distorted image and
// libapriltag fits straight lines, which moves corners of a 200 px tag by 0.3-0.6 px. That
// is the detector's model, not the renderer (the pinhole test above has 0.02-0.06 px on the
// same big tag); identification should prefer small tags or undistort first.
TEST(Render, DetectedCornersWithDistortion) {
  const Stats s = Sweep(true);
  const double rms = std::sqrt(s.sum_sq / s.corners), big = std::sqrt(s.big_sum_sq / std::max(1, s.big_corners));
  const double rate = static_cast<double>(s.found_expected) / s.expected_tags;
  std::cout << "distorted: corner RMS " << rms << " px (tags <= 80 px, " << s.corners << " corners), " << big
            << " px (tags > 80 px); detected " << 100 * rate << " %\n";
  EXPECT_LE(rms, 0.15);
  EXPECT_GE(rate, 0.99);
  EXPECT_LT(big, 1.0);
}

}  // namespace
}  // namespace avs::calib
