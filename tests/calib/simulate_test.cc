// avs simulate: same bytes on every run and thread count, and the shipped dataset regenerates
// (same pixels) from its documented command.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <fstream>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <opencv2/calib3d.hpp>

#include "calib/pose_measurements.h"
#include "calib/simulate.h"
#include "model/kinematics.h"
#include "model/io/input_error.h"
#include "sim_fixture.h"

namespace avs::calib {
namespace {
namespace fs = std::filesystem;
using testing_support::MakeTempDir;
using testing_support::WriteSmallConfig;

std::string Bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Decoded pixels of two images: same size and type, and no pixel more than `max_diff` grey
// levels apart. What an image shows, not how an encoder (libpng, zlib version, options)
// happened to compress it.
void ExpectSamePixels(const fs::path& a, const fs::path& b, int max_diff) {
  const cv::Mat ia = cv::imread(a.string(), cv::IMREAD_UNCHANGED), ib = cv::imread(b.string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(ia.empty()) << a;
  ASSERT_FALSE(ib.empty()) << b;
  ASSERT_EQ(ia.size(), ib.size()) << a;
  ASSERT_EQ(ia.type(), ib.type()) << a;
  cv::Mat diff;
  cv::absdiff(ia, ib, diff);
  double worst = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
  EXPECT_LE(worst, max_diff) << a << ": " << cv::countNonZero(diff.reshape(1)) << " pixels differ";
}

// Every regular file under a, compared with the same path under b: images by their decoded
// pixels (to within max_pixel_diff grey levels), other files byte for byte.
void ExpectSameFiles(const fs::path& a, const fs::path& b, const std::set<std::string>& skip = {},
                     int max_pixel_diff = 0) {
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    if (skip.count(rel.string())) continue;
    ASSERT_TRUE(fs::exists(b / rel)) << rel;
    if (rel.extension() == ".png" || rel.extension() == ".jpg")
      ExpectSamePixels(e.path(), b / rel, max_pixel_diff);
    else
      EXPECT_TRUE(Bytes(e.path()) == Bytes(b / rel)) << rel << " differs";
    ++n;
  }
  EXPECT_GT(n, 3);
}

TEST(Simulate, SameBytesOnEveryRunAndThreadCount) {
  const std::string dir = MakeTempDir("avs_sim_det");
  const SimulationConfig c = LoadSimulationConfig(WriteSmallConfig(dir));
  const SimulationResult one = Simulate(c, 7, dir + "/t1", 1);
  Simulate(c, 7, dir + "/t2", 2);
  Simulate(c, 7, dir + "/t2b", 2);
  EXPECT_EQ(one.dataset.frames.size(), 4u);
  ExpectSameFiles(dir + "/t1", dir + "/t2");
  ExpectSameFiles(dir + "/t1", dir + "/t2b");
  // Another seed gives another head and other images.
  Simulate(c, 8, dir + "/s8", 2);
  EXPECT_NE(Bytes(dir + "/t1/manifest.yaml"), Bytes(dir + "/s8/manifest.yaml"));
  // The written dataset loads back and carries the ground truth.
  const Dataset d = LoadDataset(dir + "/t1");
  ASSERT_TRUE(d.truth);
  EXPECT_LT((d.truth->link_errors - one.dataset.truth->link_errors).norm(), 1e-15);  // written in deg
  fs::remove_all(dir);
}

// The documented regeneration command of datasets/triclops-sim, run into a temporary folder:
//   avs simulate --sim_config=datasets/triclops-sim/simulation.yaml --seed=1 --out=<dir>
// Every shipped file must come back: the manifest, head and target copies byte for byte, the 90
// images pixel for pixel (within one grey level, for another machine's libm rounding a sample
// the other way; not their PNG bytes, which depend on the encoder). detections.yaml (a cache),
// README.md, .gitignore and simulation.yaml are not written by simulate. ~15 s: slow.
// datasets/<name> regenerated into a temporary folder by its documented command: every shipped
// file comes back (ExpectSameFiles), and nothing shipped is missing from the regenerated set.
void ExpectShippedDatasetRegenerates(const std::string& name) {
  const std::string src = std::string(AVS_SOURCE_DIR) + "/datasets/" + name;
  const std::string dir = MakeTempDir("avs_sim_shipped");
  const std::string cmd = std::string(AVS_BINARY) + " simulate --sim_config=" + src +
                          "/simulation.yaml --seed=1 --threads=2 --progress=never --out=" + dir + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  ExpectSameFiles(dir, src, {}, /*max_pixel_diff=*/1);
  for (const auto& e : fs::recursive_directory_iterator(src)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), src).string();
    if (rel == "detections.yaml" || rel == "README.md" || rel == "simulation.yaml" || rel == ".gitignore") continue;
    EXPECT_TRUE(fs::exists(fs::path(dir) / rel)) << name << ": " << rel;
  }
  fs::remove_all(dir);
}

TEST(SimulateSlow, ShippedDatasetRegenerates) { ExpectShippedDatasetRegenerates("triclops-sim"); }

// The shipped datasets of the other arrangements, likewise (docs/capture.md). ~20 s: slow.
TEST(SimulateSlow, ArrangementDatasetsRegenerate) {
  for (const char* name : {"camera-sim", "stereo-rig-sim", "eye-to-hand-sim", "eye-to-hand-poses-sim"})
    ExpectShippedDatasetRegenerates(name);
}

// The simulation file of a shipped dataset, its relative paths made absolute (so that a variant
// written elsewhere reads the same head, target and plan files).
std::string ShippedConfigText(const std::string& name) {
  std::ifstream in(std::string(AVS_SOURCE_DIR) + "/datasets/" + name + "/simulation.yaml");
  std::stringstream s;
  s << in.rdbuf();
  std::string text = s.str();
  const std::string base = std::string(AVS_SOURCE_DIR) + "/datasets/" + name + "/";
  for (const char* key : {"head: ", "target: ", "  plan_file: "}) {
    const size_t at = text.find("\n" + std::string(key));
    if (at == std::string::npos) continue;
    text.insert(at + 1 + std::string(key).size(), base);
  }
  return text;
}

// A small simulation of one of the shipped arrangement configs (fewer frames, a smaller
// render), written and read back.
Dataset SimulateSmall(const std::string& name, const std::string& dir, int frames) {
  std::string text = ShippedConfigText(name);
  const auto replace = [&](const std::string& key, const std::string& line) {
    const size_t at = text.find("\n" + key);
    EXPECT_NE(at, std::string::npos) << key;
    text.replace(at + 1, text.find('\n', at + 1) - at - 1, line);
  };
  replace("frames:", "frames: " + std::to_string(frames));
  replace("render:", "render: {supersample: 1, noise_sigma: 0.3}");
  std::ofstream(dir + "/sim.yaml") << text;
  const SimulationConfig c = LoadSimulationConfig(dir + "/sim.yaml");
  Simulate(c, 3, dir + "/out", 2);
  return LoadDataset(dir + "/out");
}

// Every true corner of a written dataset is the OpenCV projection of its feature point through
// the ground truth's poses (TrueBaseFromTarget: static, carried through the true kinematics, or
// the frame's moving pose) and the true camera pose; the kept frames show the target by the
// VisibilityRule in every camera.
void ExpectTruthConsistent(const Dataset& d, int min_tags) {
  const Head& h = d.model();
  ASSERT_TRUE(d.truth);
  KinematicsData kin(h);
  int checked = 0;
  for (size_t f = 0; f < d.frames.size(); ++f) {
    ForwardKinematics(h, d.truth->true_joints[f], &d.truth->link_errors, &kin);
    for (int c = 0; c < h.num_cameras(); ++c) {
      const Eigen::Isometry3d base_from_camera = BaseFromLink(kin, h.cameras()[c].link) * d.truth->link_from_camera[c];
      const CameraIntrinsics& k = *d.intrinsics[c];
      const Eigen::Isometry3d camera_from_target =
          base_from_camera.inverse() * TrueBaseFromTarget(d, static_cast<int>(f), 0);
      EXPECT_GE(static_cast<int>(VisibleTags(d.targets[0], k, camera_from_target, VisibilityRule{15, 70 * kPi / 180}).size()),
                min_tags)
          << "frame " << f << " camera " << c;
      const cv::Matx33d kk(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
      const std::vector<double> dist = {k.k1, k.k2, k.p1, k.p2, k.k3};
      const Eigen::Matrix3d& rm = camera_from_target.linear();
      const cv::Matx33d r(rm(0, 0), rm(0, 1), rm(0, 2), rm(1, 0), rm(1, 1), rm(1, 2), rm(2, 0), rm(2, 1), rm(2, 2));
      cv::Vec3d rvec;
      cv::Rodrigues(r, rvec);
      const Eigen::Vector3d tt = camera_from_target.translation();
      const cv::Vec3d tvec(tt.x(), tt.y(), tt.z());
      for (const TrueCorner& tc : d.truth->corners[f][c]) {
        const Eigen::Vector3d p = *FeaturePoint(d.targets[tc.target], tc.tag_id, tc.corner);
        std::vector<cv::Point3d> obj = {{p.x(), p.y(), p.z()}};
        std::vector<cv::Point2d> img;
        cv::projectPoints(obj, rvec, tvec, kk, dist, img);
        EXPECT_NEAR(img[0].x, tc.pixel.x(), 1e-9);
        EXPECT_NEAR(img[0].y, tc.pixel.y(), 1e-9);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 50);
}

TEST(SimulateArrangements, MovingBoardBeforeAStaticCameraHasItsPosesInTheTruth) {
  const std::string dir = MakeTempDir("avs_sim_moving");
  const Dataset d = SimulateSmall("camera-sim", dir, 4);
  EXPECT_EQ(d.model().num_joints(), 0);
  ASSERT_EQ(d.truth->moving_poses.size(), 4u);
  for (const auto& m : d.truth->moving_poses) EXPECT_EQ(m.count(0), 1u);
  // Each frame its own pose.
  EXPECT_GT((d.truth->moving_poses[0].at(0).translation() - d.truth->moving_poses[1].at(0).translation()).norm(), 1);
  ExpectTruthConsistent(d, 54);
  fs::remove_all(dir);
}

TEST(SimulateArrangements, StereoRigBothCamerasSeeTheWholeBoard) {
  const std::string dir = MakeTempDir("avs_sim_rig");
  const Dataset d = SimulateSmall("stereo-rig-sim", dir, 3);
  // The as-built rig: mounts offset from the head file's (up to 1 deg, 3 mm per axis).
  const Eigen::Isometry3d off = d.model().cameras()[1].link_from_camera.inverse() * d.truth->link_from_camera[1];
  EXPECT_GT(off.translation().norm(), 0.01);
  EXPECT_LT(off.translation().norm(), 3 * std::sqrt(3.0) + 1e-9);
  ExpectTruthConsistent(d, 54);
  fs::remove_all(dir);
}

// pose_measurements: one measurement per frame (its id and readings), each the exact
// device_from_tool of the true head at the frame's true joints (composed here from the ground
// truth: model/kinematics.h, not the simulator) disturbed by noise of the stated σ.
TEST(SimulateArrangements, PoseMeasurementsAreTheTrueKinematicsWithTheStatedNoise) {
  const std::string dir = MakeTempDir("avs_sim_poses");
  const Dataset d = SimulateSmall("eye-to-hand-poses-sim", dir, 6);
  const SimulationConfig c = LoadSimulationConfig(dir + "/sim.yaml");
  ASSERT_TRUE(c.poses);
  const Head& h = d.model();
  const PoseMeasurementSet set = LoadPoseMeasurements(dir + "/out/poses.yaml", h);
  EXPECT_EQ(set.head_path, dir + "/out/head.yaml");
  ASSERT_EQ(set.devices.size(), 1u);
  ASSERT_EQ(set.tools.size(), 1u);
  EXPECT_EQ(set.devices[0].name, "tracker");
  EXPECT_FALSE(set.devices[0].known);
  EXPECT_FALSE(set.devices[0].parent_from_frame.has_value());  // started from the measurements
  EXPECT_EQ(set.tools[0].name, "probe");
  EXPECT_EQ(set.tools[0].link, h.FindLink("tilt"));
  EXPECT_TRUE(set.tools[0].known);
  // The probe's pose as simulation.yaml gives it: rpy (0, 90, 0) deg, (60, -40, 25) mm.
  const Eigen::Isometry3d tool = *set.tools[0].parent_from_frame;
  EXPECT_LT((tool.translation() - Eigen::Vector3d(60, -40, 25)).norm(), 1e-12);
  EXPECT_LT((tool.linear() - Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix()).norm(), 1e-12);
  ASSERT_EQ(set.num_measurements(), static_cast<int>(d.frames.size()));
  const double sp = 0.02, sa = 0.005 * kPi / 180;  // simulation.yaml's sigma
  KinematicsData kin(h);
  double sum = 0;
  int n = 0;
  for (size_t f = 0; f < d.frames.size(); ++f) {
    const PoseMeasurement& m = set.measurements[f];
    EXPECT_EQ(m.id, d.frames[f].id);
    EXPECT_LT((m.joints - d.frames[f].joints).norm(), 1e-12);  // the readings, not the true joints
    EXPECT_DOUBLE_EQ(m.sigma_position, sp);
    EXPECT_DOUBLE_EQ(m.sigma_angle, sa);
    ForwardKinematics(h, d.truth->true_joints[f], &d.truth->link_errors, &kin);
    const Eigen::Isometry3d exact = c.poses->base_from_device.inverse() * kin.base_from_link[h.FindLink("tilt")] * tool;
    const Eigen::Vector3d dp = (m.device_from_tool.translation() - exact.translation()) / sp;
    const Eigen::AngleAxisd da(exact.linear().transpose() * m.device_from_tool.linear());
    const Eigen::Vector3d dw = da.angle() * da.axis() / sa;
    for (int k = 0; k < 3; ++k) {
      EXPECT_LT(std::abs(dp[k]), 5) << "frame " << f;
      EXPECT_LT(std::abs(dw[k]), 5) << "frame " << f;
      sum += dp[k] * dp[k] + dw[k] * dw[k];
      n += 2;
    }
  }
  const double rms = std::sqrt(sum / n);  // 36 standard normal values: RMS 1 ± 0.12
  EXPECT_GT(rms, 0.6);
  EXPECT_LT(rms, 1.5);
  fs::remove_all(dir);
}

TEST(SimulateArrangements, BoardCarriedByAPositionerHasItsTrueMountInTheTruth) {
  const std::string dir = MakeTempDir("avs_sim_e2h");
  const Dataset d = SimulateSmall("eye-to-hand-sim", dir, 4);
  const TargetMount& m = d.model().targets()[0];
  ASSERT_EQ(m.placement, TargetPlacement::kOnLink);
  const Eigen::Isometry3d off = m.link_from_target.inverse() * d.truth->link_from_targets[0];
  EXPECT_GT(off.translation().norm(), 0.01);
  EXPECT_LT(off.translation().norm(), 2 * std::sqrt(3.0) + 1e-9);
  EXPECT_LT(Eigen::AngleAxisd(off.linear()).angle(), 1.8 * kPi / 180);
  EXPECT_TRUE(d.truth->moving_poses[0].empty());
  ExpectTruthConsistent(d, 54);
  fs::remove_all(dir);
}

// Cameras on a chain (TRICLOPS) and a board moved by hand (eye-in-hand with a hand-held board):
// each frame's pose drawn in the left camera's view at that frame's joints.
TEST(SimulateArrangements, MovingBoardBeforeCamerasOnAChain) {
  const std::string dir = MakeTempDir("avs_sim_chain_moving");
  {
    std::ifstream in(std::string(AVS_SOURCE_DIR) + "/datasets/heads/triclops.yaml");
    std::stringstream s;
    s << in.rdbuf();
    std::ofstream(dir + "/head.yaml") << s.str() << "\ntargets:\n  - {name: hand, link: moving}\n";
  }
  std::ifstream in(WriteSmallConfig(dir));
  std::stringstream s;
  s << in.rdbuf();
  std::string text = s.str();
  text.replace(text.find("head: "), text.find('\n', text.find("head: ")) - text.find("head: "), "head: head.yaml");
  const size_t pose = text.find("base_from_target: ");
  text.replace(pose, text.find('\n', pose) - pose, "moving_target: {camera: left, distance: [500, 800], centre_within: 0.3}");
  std::ofstream(dir + "/moving.yaml") << text;
  const SimulationConfig c = LoadSimulationConfig(dir + "/moving.yaml");
  Simulate(c, 5, dir + "/out", 2);
  const Dataset d = LoadDataset(dir + "/out");
  ASSERT_EQ(d.truth->moving_poses.size(), 4u);
  EXPECT_GT(d.model().num_joints(), 0);
  ExpectTruthConsistent(d, 5);
  fs::remove_all(dir);
}

TEST(SimulateArrangements, ConfigMistakesOfTheArrangementsNameTheField) {
  const std::string dir = MakeTempDir("avs_sim_arr_bad");
  const auto expect = [&](const std::string& name, const std::string& from, const std::string& to, const std::string& field,
                          const std::string& what) {
    std::string t = ShippedConfigText(name);
    const size_t at = t.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    t.replace(at, from.size(), to);
    const std::string path = dir + "/bad.yaml";
    std::ofstream(path) << t;
    try {
      LoadSimulationConfig(path);
      ADD_FAILURE() << "no error for " << to;
    } catch (const io::InputError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.yaml:"), std::string::npos) << e.what();
    }
  };
  expect("eye-to-hand-sim", "cameras:", "base_from_target: {rotation: {rpy: [0, 0, 0]}, translation: [0, 0, 0]}\ncameras:",
         "base_from_target", "carried by link 'tilt'");
  expect("camera-sim", "distance: [380, 650]", "distance: [650, 380]", "moving_target.distance[1]", "at least nearest");
  expect("camera-sim", "camera: cam,", "camera: left,", "moving_target.camera", "unknown camera 'left'");
  expect("eye-to-hand-sim", "frames: 20", "frames: 20\nmoving_target: {distance: [1, 2]}", "moving_target", "no target of the head file is moved by hand");
  expect("stereo-rig-sim", "frames: 15", "frames: 1\njoints: [[]]", "joints", "remove joints");
  fs::remove_all(dir);
}

TEST(Simulate, ConfigMistakesNameFileLineAndField) {
  const std::string dir = MakeTempDir("avs_sim_bad");
  std::string text;
  {
    std::ifstream in(WriteSmallConfig(dir));
    std::stringstream s;
    s << in.rdbuf();
    text = s.str();
  }
  const auto expect = [&](const std::string& from, const std::string& to, const std::string& field, const std::string& what) {
    std::string t = text;
    const size_t at = t.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    t.replace(at, from.size(), to);
    std::ofstream(dir + "/bad.yaml") << t;
    try {
      LoadSimulationConfig(dir + "/bad.yaml");
      FAIL() << "no error for " << to;
    } catch (const io::InputError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.yaml:"), std::string::npos) << e.what();
    }
  };
  expect("plan: \"1\"", "plan: \"9\"", "as_built.plan", "no plan '9'");
  expect("frames: 4", "frames: many", "frames", "expected");
  expect("fx: 450,", "fx: -450,", "cameras[0].intrinsics", "fx and fy must be positive");
  expect("name: right", "name: middle", "cameras[1].name", "unknown camera 'middle'");
  expect("supersample: 2", "supersample: 40", "render.supersample", "1 to 16");  // the field itself (issue 16)
  fs::remove_all(dir);
}

}  // namespace
}  // namespace avs::calib
