// The whole path of docs/formats.md on a URDF of the tests (datasets/urdf/stereo-head.urdf):
// import urdf -> target -> simulate -> detect -> identify -> check -> export urdf / cameras, and
// the exported files load in their own parsers (urdfdom, cv::FileStorage, avs's importers) with
// the as-built head's kinematics.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <regex>
#include <sstream>

#include "apps/cli.h"
#include "calib/camera_files.h"
#include "model/io/head_file.h"
#include "model/kinematics.h"
#include "model/units.h"
#include "temp_dir.h"
#include "urdf_test_support.h"

namespace avs {
namespace {

std::string RunAvs(const std::string& args, int* status) {
  const testing::CliResult r = testing::RunAvs(args);
  *status = r.status;
  return r.output;
}

TEST(UrdfWorkflow, ImportSimulateIdentifyCheckExport) {
  const std::string src = AVS_SOURCE_DIR;
  const std::string urdf = src + "/datasets/urdf/stereo-head.urdf";
  const std::string d = testing::UniqueTempDir("urdf-workflow");
  const std::string frames = "--base base_link --cameras left_camera_optical_frame,right_camera_optical_frame "
                             "--camera_names left,right";
  int st = -1;
  std::string out = RunAvs("import urdf " + urdf + " " + frames + " --focal_length_mm 8 --out " + d + "/head.yaml", &st);
  ASSERT_EQ(st, 0) << out;
  std::ofstream(d + "/plan.yaml") << R"(units: {length: mm, angle: deg}
cost: {angle_reference_length_mm: 1, angular_cost_factor: 1.5}
features:
  dtheta: {cost_model: average, manufacturing: false}
  dd:     {cost_model: average, manufacturing: false}
  dr:     {cost_model: average, manufacturing: true}
  dalpha: {cost_model: average, manufacturing: true}
parts:
  - {name: head, links: [pan_link, tilt_link-verge_left, tilt_link-verge_right, left_eye, right_eye]}
plans:
  - name: p
    description: 0.2 deg, 0.2 mm
    tolerances:
      head: {dtheta: 0.2, dalpha: 0.2, dd: 0.2, dr: 0.2}
)";
  const std::string target = src + "/datasets/targets/triclops-6x8.yaml";
  out = RunAvs("target --target " + target + " --out " + d + "/board.svg", &st);
  ASSERT_EQ(st, 0) << out;
  // The shipped TRICLOPS simulation, on the imported head (the URDF has TRICLOPS's layout).
  std::string sim = testing::ReadFile(src + "/datasets/triclops-sim/simulation.yaml");
  sim = std::regex_replace(sim, std::regex("head: \\.\\./heads/triclops\\.yaml"), "head: head.yaml");
  sim = std::regex_replace(sim, std::regex("target: \\.\\./targets/triclops-6x8\\.yaml"), "target: " + target);
  sim = std::regex_replace(sim, std::regex("plan_file: \\.\\./plans/triclops-table1\\.yaml"), "plan_file: plan.yaml");
  sim = std::regex_replace(sim, std::regex("plan: \"1\""), "plan: p");
  sim = std::regex_replace(sim, std::regex("\nframes: 45"), "\nframes: 16");
  sim = std::regex_replace(sim, std::regex("candidates: 200000"), "candidates: 10000");
  std::ofstream(d + "/sim.yaml") << sim;
  out = RunAvs("simulate --sim_config " + d + "/sim.yaml --seed 3 --out " + d + "/sim --progress never", &st);
  ASSERT_EQ(st, 0) << out;
  out = RunAvs("detect --dataset " + d + "/sim --progress never", &st);
  ASSERT_EQ(st, 0) << out;
  out = RunAvs("identify --dataset " + d + "/sim --plans " + d + "/plan.yaml --plan p --out " + d + "/as-built.yaml --progress never", &st);
  ASSERT_EQ(st, 0) << out;
  out = RunAvs("check --as_built " + d + "/as-built.yaml --plans " + d + "/plan.yaml --plan p", &st);
  EXPECT_TRUE(st == 0 || st == 1) << out;  // a verdict, whatever it is
  out = RunAvs("export urdf " + urdf + " --head " + d + "/as-built.yaml " + frames + " --out " + d + "/calibrated.urdf", &st);
  ASSERT_EQ(st, 0) << out;

  // The calibrated URDF: urdfdom parses it, and its FK is the as-built head's.
  const io::HeadFile hf = io::LoadHeadFile(d + "/as-built.yaml");
  ASSERT_TRUE(hf.as_built);
  const Head ab = hf.ModelForUse();
  const ::urdf::ModelInterfaceSharedPtr model = ::urdf::parseURDF(testing::ReadFile(d + "/calibrated.urdf"));
  ASSERT_TRUE(model);
  KinematicsData data(ab);
  Eigen::VectorXd q = ab.MidJoints();
  q << 0.3, -0.2, 0.25, -0.1;
  ForwardKinematics(ab, q, nullptr, &data);
  std::map<std::string, double> qu;
  for (int j = 0; j < ab.num_joints(); ++j) qu[ab.joints()[j].name] = q[j];
  const char* frame_names[2] = {"left_camera_optical_frame", "right_camera_optical_frame"};
  for (int c = 0; c < 2; ++c) {
    const Eigen::Isometry3d got = testing::UrdfdomFk(*model, "base_link", frame_names[c], qu);
    const Eigen::Isometry3d want = BaseFromCamera(ab, data, c);
    EXPECT_LT((got.translation() - want.translation()).norm(), 1e-9);
    EXPECT_LT((got.linear() - want.linear()).norm(), 1e-9);
  }

  // Camera files at a named configuration, read by our importers and OpenCV's FileStorage.
  const std::string at = "--joints pan=0,tilt=0,verge_left=5,verge_right=-5";
  for (const char* f : {"opencv", "ros", "kalibr"}) {
    out = RunAvs("export cameras --head " + d + "/as-built.yaml " + at + " --format " + f + " --out " + d + "/" + f, &st);
    ASSERT_EQ(st, 0) << out;
  }
  const std::vector<calib::CameraFileEntry> chain = calib::LoadCameraFile(d + "/kalibr/camchain.yaml");
  ASSERT_EQ(chain.size(), 2u);
  const calib::CameraFileEntry right = calib::LoadCameraFileEntry(d + "/opencv/right.yaml", "");
  const calib::CameraFileEntry ros_left = calib::LoadCameraFileEntry(d + "/ros/left.yaml", "");
  const auto& k = hf.as_built->intrinsics;
  for (int i = 0; i < kIntrinsicsSize; ++i) {
    EXPECT_EQ(ros_left.intrinsics.ToArray()[i], k[0].values[i]);
    EXPECT_EQ(right.intrinsics.ToArray()[i], k[1].values[i]);
    EXPECT_EQ(chain[1].intrinsics.ToArray()[i], k[1].values[i]);
  }
  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(4);
  q0 << 0, 0, DegToRad(5), DegToRad(-5);
  ForwardKinematics(ab, q0, nullptr, &data);
  const Eigen::Isometry3d right_from_left = BaseFromCamera(ab, data, 1).inverse() * BaseFromCamera(ab, data, 0);
  ASSERT_TRUE(right.this_from_previous && chain[1].this_from_previous);
  EXPECT_LT((right.this_from_previous->matrix() - right_from_left.matrix()).norm(), 1e-9);
  EXPECT_LT((chain[1].this_from_previous->matrix() - right_from_left.matrix()).norm(), 1e-9);
  cv::FileStorage fs(d + "/opencv/left.yaml", cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat km;
  fs["camera_matrix"] >> km;
  EXPECT_EQ(km.at<double>(0, 0), k[0].values[0]);
  std::filesystem::remove_all(d);
}

}  // namespace
}  // namespace avs
