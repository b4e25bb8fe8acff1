// The issue-13 arrangements through the whole identification (IdentifyHead): eye-to-hand (a
// two-axis positioner carrying a board before a static camera), a target moved by hand, several
// targets, and the bad inputs of each. Synthetic corners (tests/calib/arrangement_synthetic.h):
// the truth is computed independently of the identification.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include <fstream>

#include "arrangement_synthetic.h"
#include "calib/identify.h"
#include "model/io/head_file.h"
#include "model/io/head_writer.h"
#include "model/io/input_error.h"
#include "model/units.h"
#include "temp_dir.h"

namespace avs {
namespace {

using testing::BoardGrid;
using testing::LookRotation;
using testing::SmallPose;
using testing::SyntheticTruth;

// A two-axis positioner (pan about the base z, tilt about a horizontal axis, slightly skew),
// carrying a board, and a static camera 1.2 m away looking at it.
struct Positioner {
  Head head;
  std::vector<TargetMount> targets;  // nominal: the board on 'tilt'
};

Positioner MakePositioner() {
  std::vector<Joint> joints = {{"pan", JointType::kRevolute, DegToRad(-35), DegToRad(35)},
                               {"tilt", JointType::kRevolute, DegToRad(-25), DegToRad(25)}};
  std::vector<Link> links(2);
  links[0] = {"pan", -1, 0, {0, 300, 3, DegToRad(89)}};
  links[1] = {"tilt", 0, 1, {0, 2, 40, DegToRad(1)}};
  Camera cam;
  cam.name = "cam";
  cam.link = -1;
  cam.focal_length = 8;
  cam.link_from_camera = Eigen::Isometry3d::Identity();
  cam.link_from_camera.linear() = LookRotation(Eigen::Vector3d(-1, 0, -0.04), Eigen::Vector3d(0, 0, -1));
  cam.link_from_camera.translation() = Eigen::Vector3d(1200, 0, 350);
  Head h("positioner", joints, links, {cam});
  // The board (7 × 9 points at 20 mm) centred 150 mm in front of the tilt axis at mid joints,
  // facing the camera (its z along the camera's line of sight).
  KinematicsData kin(h);
  ForwardKinematics(h, h.MidJoints(), nullptr, &kin);
  Eigen::Isometry3d base_from_board = Eigen::Isometry3d::Identity();
  base_from_board.linear() = LookRotation(Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(0, 0, -1));
  base_from_board.translation() = Eigen::Vector3d(150, 0, 300) - base_from_board.linear() * Eigen::Vector3d(80, 60, 0);
  TargetMount t;
  t.name = "board";
  t.placement = TargetPlacement::kOnLink;
  t.link = 1;
  t.link_from_target = kin.base_from_link[1].inverse() * base_from_board;
  Head with_target("positioner", joints, links, {cam}, {t});
  return {with_target, {t}};
}

CameraIntrinsics Lens() {
  CameraIntrinsics k;
  k.width = 640, k.height = 480;
  k.fx = 900, k.fy = 900, k.cx = 322, k.cy = 238;
  return k;
}

struct EyeToHandRun {
  IdentificationResult result;
  Eigen::VectorXd truth_errors;
};

EyeToHandRun RunEyeToHand(uint64_t seed) {
  const Positioner pos = MakePositioner();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, 1);
  SyntheticTruth t;
  t.link_errors = Eigen::VectorXd(pos.head.num_errors());
  for (int k = 0; k < t.link_errors.size(); ++k) t.link_errors[k] = (DhIsAngular(k % 4) ? DegToRad(0.3) : 0.5) * n(rng);
  t.link_from_camera = {pos.head.cameras()[0].link_from_camera * SmallPose(&rng, 5, DegToRad(1))};
  t.target_pose = {pos.targets[0].link_from_target * SmallPose(&rng, 3, DegToRad(1))};
  t.free_pose.resize(1);
  t.intrinsics = {Lens()};
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 5; ++j)
      t.true_joints.push_back(Eigen::Vector2d(DegToRad(-30 + 12 * i), DegToRad(-20 + 10 * j)));
  const Head truth_head("positioner", pos.head.joints(), pos.head.links(), pos.head.cameras(), pos.head.targets());
  const Eigen::VectorXd joint_sigma = Eigen::Vector2d::Constant(DegToRad(0.01));
  static CaptureData data;  // IdentifyHead's result refers to nothing in it; kept for the run
  data = CaptureData{};
  data.head = &pos.head;
  data.intrinsics = {Lens()};
  testing::ProjectCapture(truth_head, t, pos.targets, BoardGrid(7, 9, 20), 0.3, joint_sigma, &rng, &data);
  IdentifyOptions o;
  o.joint_noise = joint_sigma;
  o.loss = LossKind::kNone;
  EyeToHandRun run{IdentifyHead(data, o), t.link_errors};
  return run;
}

TEST(Arrangement, EyeToHandEstimableLinkErrorsWithin3SigmaAndTheStaticCameraAbsorbsThePan) {
  double sum_sq = 0;
  int count = 0;
  for (uint64_t seed : {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12}) {
    const EyeToHandRun run = RunEyeToHand(seed);
    const IdentificationResult& r = run.result;
    ASSERT_TRUE(r.converged) << r.message;
    int measured = 0;
    for (int k = 0; k < r.layout.num_links * 4; ++k) {
      if (!r.measured[k]) continue;
      ++measured;
      const double z = (r.estimate[k] - run.truth_errors[k]) / r.sigma[k];
      sum_sq += z * z, ++count;
      EXPECT_LT(std::abs(z), 3) << "seed " << seed << " " << r.layout.labels[k] << " " << r.estimate[k] << " truth "
                                << run.truth_errors[k] << " sigma " << r.sigma[k];
    }
    for (const EstimableCombination& c : r.combinations) {
      const double z = (c.value - c.Vector(r.layout.size()).head(run.truth_errors.size()).dot(run.truth_errors)) / c.sigma;
      sum_sq += z * z, ++count;
      EXPECT_LT(std::abs(z), 3) << "seed " << seed << " " << c.Describe(r.layout.labels);
    }
    EXPECT_GE(measured, 2) << "seed " << seed;
    // The estimability analysis names what the static camera's pose and the board's mount absorb.
    bool camera = false, board = false;
    for (const std::string& a : r.absorbed) {
      if (a.find("static camera 'cam'") != std::string::npos && a.find("dtheta[pan]") != std::string::npos &&
          a.find("dd[pan]") != std::string::npos)
        camera = true;
      if (a.find("target 'board' on link 'tilt'") != std::string::npos) board = true;
    }
    EXPECT_TRUE(camera && board) << ::testing::PrintToString(r.absorbed);
    if (seed == 1)
      for (const std::string& a : r.absorbed) std::printf("absorbed: %s\n", a.c_str());
    EXPECT_NEAR(r.rms_after, 0.3, 0.05);
  }
  const double rms = std::sqrt(sum_sq / count);
  std::printf("eye-to-hand: %d estimable values over 12 seeds, normalised-error RMS %.2f\n", count, rms);
  EXPECT_GT(rms, 0.5);
  EXPECT_LT(rms, 1.6);
}

TEST(Arrangement, ATargetOnALinkThatDoesNotExistIsAClearError) {
  Positioner pos = MakePositioner();
  CaptureData data;
  data.head = &pos.head;
  data.intrinsics = {Lens()};
  data.frame_joints = {Eigen::Vector2d::Zero()};
  TargetMount t = pos.targets[0];
  t.link = 7;
  data.targets = {t};
  try {
    IdentifyHead(data, IdentifyOptions{});
    FAIL() << "no error";
  } catch (const IdentifyError& e) {
    EXPECT_NE(std::string(e.what()).find("target 'board': carried by link 7, the head has 2 links"), std::string::npos)
        << e.what();
  }
}

TEST(Arrangement, AFrameWithoutJointReadingsIsAClearError) {
  Positioner pos = MakePositioner();
  CaptureData data;
  data.head = &pos.head;
  data.intrinsics = {Lens()};
  data.frame_joints = {Eigen::Vector2d::Zero(), Eigen::VectorXd()};
  data.frame_ids = {"a", "b"};
  try {
    IdentifyHead(data, IdentifyOptions{});
    FAIL() << "no error";
  } catch (const IdentifyError& e) {
    EXPECT_NE(std::string(e.what()).find("frame b: 0 joint values, the head has 2 (a frame without joint readings)"),
              std::string::npos)
        << e.what();
  }
}

// The head-file syntax of docs/arrangements.md: a static camera, a target on a link, one fixed in
// the world and one moved by hand; it writes back and reads back the same; mistakes name the line.
constexpr const char* kPositionerFile = R"(name: positioner
units: {length: mm, angle: deg}
joints:
  - {name: pan, type: revolute, min: -35, max: 35}
  - {name: tilt, type: revolute, min: -25, max: 25}
links:
  - {name: pan, parent: base, joint: pan, theta: 0, d: 300, r: 3, alpha: 89}
  - {name: tilt, parent: pan, joint: tilt, theta: 0, d: 2, r: 40, alpha: 1}
cameras:
  - name: cam
    link: base
    focal_length: 8
    mount: {rotation: {rpy: [-90, 0, -90]}, translation: [1200, 0, 350]}
targets:
  - name: board
    link: tilt
    mount: {rotation: {rpy: [0, 90, 0]}, translation: [150, 0, 0]}
  - name: wall
    link: base
  - name: handheld
    link: moving
)";

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = avs::testing::UniqueTempDir("arrangement-head") + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(Arrangement, HeadFileDeclaresStaticCamerasAndTargets) {
  const io::HeadFile f = io::LoadHeadFile(WriteTemp("h.yaml", kPositionerFile));
  const Head& h = f.head;
  EXPECT_EQ(h.cameras()[0].link, -1);
  EXPECT_TRUE(h.chain(0).empty());
  ASSERT_EQ(h.targets().size(), 3u);
  EXPECT_EQ(h.targets()[0].placement, TargetPlacement::kOnLink);
  EXPECT_EQ(h.targets()[0].link, h.FindLink("tilt"));
  EXPECT_NEAR(h.targets()[0].link_from_target.translation().x(), 150, 1e-12);
  EXPECT_EQ(h.targets()[1].placement, TargetPlacement::kStatic);
  EXPECT_EQ(h.targets()[2].placement, TargetPlacement::kFree);
  // Written and read back: the same head.
  const io::HeadFile back = io::LoadHeadFile(WriteTemp("back.yaml", io::FormatHeadFile(h, f.units, "", "")));
  ASSERT_EQ(back.head.targets().size(), 3u);
  EXPECT_EQ(back.head.cameras()[0].link, -1);
  EXPECT_LT((back.head.targets()[0].link_from_target.matrix() - h.targets()[0].link_from_target.matrix()).norm(), 1e-9);
  EXPECT_EQ(back.head.targets()[2].placement, TargetPlacement::kFree);
  // A camera or a rig with no joints and no links.
  const std::string rig = "name: rig\nunits: {length: mm, angle: deg}\njoints: []\nlinks: []\ncameras:\n"
                          "  - {name: left, link: base, focal_length: 6, mount: {rotation: {rpy: [0, 0, 0]}, translation: [0, 0, 0]}}\n";
  EXPECT_EQ(io::LoadHeadFile(WriteTemp("rig.yaml", rig)).head.num_links(), 0);
}

TEST(Arrangement, HeadFileTargetMistakesNameTheLine) {
  auto error = [](const std::string& text) {
    try {
      io::LoadHeadFile(WriteTemp("bad.yaml", text));
    } catch (const io::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string base = kPositionerFile;
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = base;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  EXPECT_NE(error(with("    link: tilt\n", "    link: wrist\n")).find(":16: targets[0].link: unknown link 'wrist'"), std::string::npos)
      << error(with("    link: tilt\n", "    link: wrist\n"));
  EXPECT_NE(error(with("    link: tilt\n    mount: {rotation: {rpy: [0, 90, 0]}, translation: [150, 0, 0]}\n", "    link: tilt\n"))
                .find("needs its mount"),
            std::string::npos);
  EXPECT_NE(error(with("    link: moving\n", "    link: moving\n    mount: {rotation: {rpy: [0, 0, 0]}, translation: [0, 0, 0]}\n"))
                .find("a moving target has no mount"),
            std::string::npos);
  EXPECT_NE(error(with("  - name: wall\n", "  - name: board\n")).find("duplicate target name 'board'"), std::string::npos);
}

}  // namespace
}  // namespace avs
