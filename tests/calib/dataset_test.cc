// The shipped synthetic dataset: its ground truth against OpenCV's own projection, detection
// against the truth, and the manifest's error messages.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <opencv2/calib3d.hpp>

#include "calib/dataset.h"
#include "calib/detection.h"
#include "model/io/input_error.h"
#include "model/kinematics.h"
#include "temp_dir.h"

namespace avs::calib {
namespace {
namespace fs = std::filesystem;

const std::string kShipped = std::string(AVS_SOURCE_DIR) + "/datasets/triclops-sim";

// camera_from_target of a frame, from the ground truth (as-built errors, true joints, mounts).
Eigen::Isometry3d TrueCameraFromTarget(const Dataset& d, int frame, int camera) {
  const Head& head = d.model();
  KinematicsData data(head);
  ForwardKinematics(head, d.truth->true_joints[frame], &d.truth->link_errors, &data);
  const Eigen::Isometry3d base_from_camera =
      data.base_from_link[head.cameras()[camera].link] * d.truth->link_from_camera[camera];
  return base_from_camera.inverse() * d.truth->base_from_targets[0];
}

TEST(ShippedDataset, LoadsWithGroundTruth) {
  const Dataset d = LoadDataset(kShipped);
  EXPECT_EQ(d.model().name(), "TRICLOPS");
  EXPECT_GE(d.frames.size(), 40u);
  EXPECT_LE(d.frames.size(), 60u);
  ASSERT_EQ(d.model().num_cameras(), 2);
  ASSERT_TRUE(d.truth);
  EXPECT_EQ(d.truth->true_joints.size(), d.frames.size());
  for (int c = 0; c < 2; ++c) ASSERT_TRUE(d.intrinsics[c]);
  // Encoder noise is small: readings within 5 sigma of the truth.
  for (size_t f = 0; f < d.frames.size(); ++f)
    EXPECT_LT((d.frames[f].joints - d.truth->true_joints[f]).cwiseAbs().maxCoeff(), 5 * d.truth->encoder_noise_sigma + 1e-12);
  // Link errors within plan 1 (0.8 deg, 0.005 in).
  for (int k = 0; k < d.model().num_errors(); ++k) {
    const double tol = DhIsAngular(k % 4) ? DegToRad(0.8) : 0.005 * 25.4;
    EXPECT_LE(std::abs(d.truth->link_errors[k]), tol + 1e-12) << d.model().ErrorLabel(k);
  }
}

// avs identify loads a dataset without its true corners (TrueCornerLoad::kSkip, most of the
// manifest): everything else, the rest of the truth included, is what a full load gives.
TEST(ShippedDataset, SkippingTheTrueCornersKeepsEverythingElse) {
  const Dataset all = LoadDataset(kShipped);
  const Dataset some = LoadDataset(kShipped, TrueCornerLoad::kSkip);
  ASSERT_TRUE(all.truth && some.truth);
  EXPECT_TRUE(all.truth->corners_read);
  ASSERT_EQ(all.truth->corners.size(), all.frames.size());
  EXPECT_GT(all.truth->corners[0][0].size(), 0u);
  EXPECT_FALSE(some.truth->corners_read);
  EXPECT_TRUE(some.truth->corners.empty());
  EXPECT_EQ(some.truth->link_errors, all.truth->link_errors);
  EXPECT_EQ(some.truth->true_joints, all.truth->true_joints);
  EXPECT_EQ(some.truth->pixel_noise_sigma, all.truth->pixel_noise_sigma);
  EXPECT_EQ(some.truth->encoder_noise_sigma, all.truth->encoder_noise_sigma);
  ASSERT_EQ(some.truth->link_from_camera.size(), all.truth->link_from_camera.size());
  for (size_t c = 0; c < all.truth->link_from_camera.size(); ++c)
    EXPECT_EQ(some.truth->link_from_camera[c].matrix(), all.truth->link_from_camera[c].matrix());
  ASSERT_EQ(some.truth->base_from_targets.size(), all.truth->base_from_targets.size());
  EXPECT_EQ(some.truth->base_from_targets[0].matrix(), all.truth->base_from_targets[0].matrix());
  ASSERT_EQ(some.frames.size(), all.frames.size());
  for (size_t f = 0; f < all.frames.size(); ++f) {
    EXPECT_EQ(some.frames[f].id, all.frames[f].id);
    EXPECT_EQ(some.frames[f].joints, all.frames[f].joints);
    EXPECT_EQ(some.frames[f].images, all.frames[f].images);
  }
}

// Rendering check: the true corner written to the manifest is cv::projectPoints of the true
// 3-D corner from the same pose and intrinsics.
TEST(ShippedDataset, TrueCornersAreOpenCvProjections) {
  const Dataset d = LoadDataset(kShipped);
  double worst = 0;
  size_t n = 0;
  for (size_t f = 0; f < d.frames.size(); ++f) {
    for (int c = 0; c < 2; ++c) {
      const CameraIntrinsics& k = *d.intrinsics[c];
      const Eigen::Isometry3d pose = TrueCameraFromTarget(d, static_cast<int>(f), c);
      cv::Mat r_cv(3, 3, CV_64F);
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) r_cv.at<double>(i, j) = pose.linear()(i, j);
      cv::Vec3d rvec, tvec(pose.translation().x(), pose.translation().y(), pose.translation().z());
      cv::Rodrigues(r_cv, rvec);
      const cv::Mat camera = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
      const cv::Mat dist = (cv::Mat_<double>(1, 5) << k.k1, k.k2, k.p1, k.p2, k.k3);
      std::vector<cv::Point3d> obj;
      for (const TrueCorner& tc : d.truth->corners[f][c]) {
        const Eigen::Vector3d p = (*TagCorners(d.targets[0], tc.tag_id))[tc.corner];
        obj.emplace_back(p.x(), p.y(), p.z());
      }
      if (obj.empty()) continue;
      std::vector<cv::Point2d> px;
      cv::projectPoints(obj, rvec, tvec, camera, dist, px);
      for (size_t i = 0; i < px.size(); ++i) {
        const Eigen::Vector2d e = d.truth->corners[f][c][i].pixel - Eigen::Vector2d(px[i].x, px[i].y);
        worst = std::max(worst, e.norm());
        ++n;
      }
    }
  }
  std::cout << n << " true corners, worst difference from cv::projectPoints " << worst << " px\n";
  EXPECT_GT(n, 5000u);
  EXPECT_LT(worst, 1e-6);
}

// Detection on the shipped dataset against its ground truth.
TEST(ShippedDataset, DetectionAgreesWithTruth) {
  const Dataset d = LoadDataset(kShipped);
  DetectOptions o;
  o.read_cache = false;
  o.write_cache = false;
  o.threads = 2;
  const DatasetDetections r = DetectDataset(d, o);
  EXPECT_EQ(r.summary.images_ok, static_cast<int>(d.frames.size()) * 2);
  double sum_sq = 0;
  int corners = 0, expected = 0, found = 0;
  for (size_t f = 0; f < d.frames.size(); ++f) {
    for (int c = 0; c < 2; ++c) {
      std::map<int, std::array<Eigen::Vector2d, 4>> truth;
      std::map<int, int> count;
      for (const TrueCorner& tc : d.truth->corners[f][c]) {
        truth[tc.tag_id][tc.corner] = tc.pixel;
        ++count[tc.tag_id];
      }
      std::map<int, const TagDetection*> det;
      for (const TagDetection& t : r.images[f][c].tags) det[t.tag_id] = &t;
      for (const auto& [id, px] : truth) {
        if (count[id] != 4) continue;
        double min_edge = 1e9;
        bool inside = true;
        for (int k = 0; k < 4; ++k) {
          min_edge = std::min(min_edge, (px[k] - px[(k + 1) % 4]).norm());
          inside = inside && px[k].x() >= 2 && px[k].y() >= 2 && px[k].x() <= 637 && px[k].y() <= 477;
        }
        const bool counted = inside && min_edge >= 20;
        if (counted) ++expected;
        auto it = det.find(id);
        if (it == det.end()) continue;
        if (counted) ++found;
        for (int k = 0; k < 4; ++k) {
          sum_sq += (it->second->corners[k] - px[k]).squaredNorm();
          ++corners;
        }
      }
      for (const auto& [id, t] : det) EXPECT_TRUE(truth.count(id)) << "tag " << id << " detected but not in view";
    }
  }
  const double rms = std::sqrt(sum_sq / corners), rate = static_cast<double>(found) / expected;
  std::cout << "triclops-sim: corner RMS " << rms << " px over " << corners << " corners; " << found << " of "
            << expected << " tags fully in view and >= 20 px detected (" << 100 * rate << " %)\n";
  RecordProperty("corner_rms_px", std::to_string(rms));
  EXPECT_LE(rms, 0.15);
  EXPECT_GE(rate, 0.99);
}

// A copy of a manifest with one edit, for the error tests.
class ManifestErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = avs::testing::UniqueTempDir("manifest");
    for (const char* f : {"head.yaml", "target.yaml"}) fs::copy_file(fs::path(kShipped) / f, dir_ / f, fs::copy_options::overwrite_existing);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& text) {
    const std::string p = (dir_ / "manifest.yaml").string();
    std::ofstream(p) << text;
    return p;
  }
  void Expect(const std::string& text, int line, const std::string& field, const std::string& what) {
    const std::string p = Write(text);
    try {
      LoadDataset(dir_.string());
      FAIL() << "no error";
    } catch (const io::InputError& e) {
      EXPECT_EQ(e.file(), p) << e.what();
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_EQ(e.field(), field) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  }
  fs::path dir_;
};

const std::string kHeader =
    "format: avs-dataset-1\nhead: head.yaml\ntarget: target.yaml\nunits: {length: mm, angle: deg}\n"
    "cameras:\n  - {name: left, image_size: [640, 480]}\n  - {name: right, image_size: [640, 480]}\n";

// The whole shipped manifest with one bad number in the last true-corner block (after 179 blocks
// the YAML layer took out of yaml-cpp's way, model/io/yaml_node.cc): the error names its own
// file line, row and column, counted here in the text itself; and a bad number in the frames
// above the blocks keeps its line too.
TEST_F(ManifestErrors, ABadNumberInTheWholeShippedManifestNamesItsLine) {
  std::ifstream in(fs::path(kShipped) / "manifest.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const auto line_of = [&](size_t pos) { return 1 + static_cast<int>(std::count(text.begin(), text.begin() + pos, '\n')); };
  const size_t block = text.rfind("\"right\": |\n");
  ASSERT_NE(block, std::string::npos);
  const size_t row0 = text.find('\n', block) + 1, row1 = text.find('\n', row0) + 1, row2 = text.find('\n', row1) + 1;
  // Row 2 of that block: "tag corner u v"; its u becomes "12x".
  size_t u = row2;
  while (text[u] == ' ') ++u;
  for (int k = 0; k < 2; ++k) u = text.find(' ', u) + 1;
  const size_t u_end = text.find(' ', u);
  std::string bad = text;
  bad.replace(u, u_end - u, "12x");
  const Dataset d = LoadDataset(kShipped);
  const std::string field = "ground_truth.frames[" + std::to_string(d.frames.size() - 1) + "].corners.right[2]";
  Expect(bad, line_of(row2), field, "column 3: expected a number, got '12x'");
  // A joint reading of the first frame, above every block.
  const size_t pan = text.find("pan: ");
  ASSERT_NE(pan, std::string::npos);
  std::string bad_joint = text;
  bad_joint.replace(pan + 5, 1, "x");
  Expect(bad_joint, line_of(pan), "frames[0].joints.pan", "expected a number");
}

TEST_F(ManifestErrors, NamesFileLineFrameAndField) {
  const std::string good_frame =
      "  - id: a\n    joints: {pan: 0, tilt: 0, verge_left: 0, verge_right: 0}\n"
      "    images: {left: l.png, right: r.png}\n";
  // Valid.
  Write(kHeader + "frames:\n" + good_frame);
  EXPECT_NO_THROW(LoadDataset(dir_.string()));
  // A joint the head does not have.
  Expect(kHeader + "frames:\n" + good_frame +
             "  - id: b\n    joints: {pan: 0, tilt: 0, verge_left: 0, verge_right: 0, roll: 3}\n"
             "    images: {left: l.png, right: r.png}\n",
         13, "frames[1].joints.roll", "frame 'b': unknown joint 'roll'");
  // A joint missing.
  Expect(kHeader + "frames:\n  - id: c\n    joints: {pan: 0, tilt: 0, verge_left: 0}\n    images: {left: l.png, right: r.png}\n",
         10, "frames[0].joints", "frame 'c': joint 'verge_right' is missing");
  // A field of the wrong type.
  Expect(kHeader + "frames:\n  - id: d\n    joints: {pan: zero, tilt: 0, verge_left: 0, verge_right: 0}\n"
                   "    images: {left: l.png, right: r.png}\n",
         10, "frames[0].joints.pan", "expected a number");
  // A missing field.
  Expect(kHeader + "frames:\n  - id: e\n    joints: {pan: 0, tilt: 0, verge_left: 0, verge_right: 0}\n",
         9, "frames[0].images", "missing required field");
  // An image of a camera missing.
  Expect(kHeader + "frames:\n  - id: f\n    joints: {pan: 0, tilt: 0, verge_left: 0, verge_right: 0}\n    images: {left: l.png}\n",
         11, "frames[0].images", "frame 'f': no image of camera 'right'");
  // Image size of the wrong type.
  Expect("format: avs-dataset-1\nhead: head.yaml\ntarget: target.yaml\nunits: {length: mm, angle: deg}\n"
         "cameras:\n  - {name: left, image_size: 640}\n",
         6, "cameras[0].image_size", "expected a list");
  // A head file that is not there.
  Expect("format: avs-dataset-1\nhead: nohead.yaml\nunits: {length: mm, angle: deg}\n", 2, "head", "does not exist");
}

}  // namespace
}  // namespace avs::calib
