// Camera files in and out (calib/camera_files.h): files as OpenCV, ROS and Kalibr write them
// are read with the right numbers, every writer's output reads back bit for bit, OpenCV's own
// FileStorage reads ours, a manifest can point at them, and unsupported models are named.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <random>
#include <regex>

#include "calib/camera_files.h"
#include "calib/dataset.h"
#include "model/io/input_error.h"
#include "temp_dir.h"

namespace avs::calib {
namespace {
namespace fs = std::filesystem;

std::string Write(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string p = dir + "/" + name;
  std::ofstream(p) << text;
  return p;
}

// As cv::FileStorage writes a calibration (OpenCV's calibration sample), 5×1 distortion.
const char* kOpenCvSample = R"(%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 9.0520000000000005e+02, 0., 3.2140000000000001e+02, 0.,
       9.0359999999999997e+02, 2.3820000000000002e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -1.6e-01, 9.0000000000000000e-02, 5.9999999999999995e-04,
       -4.0000000000000002e-04, 0. ]
)";

const char* kRosSample = R"(image_width: 640
image_height: 480
camera_name: narrow_stereo/left
camera_matrix:
  rows: 3
  cols: 3
  data: [905.2, 0, 321.4, 0, 903.6, 238.2, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.16, 0.09, 0.0006, -0.0004, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [905.2, 0, 321.4, 0, 0, 903.6, 238.2, 0, 0, 0, 1, 0]
)";

const char* kKalibrSample = R"(cam0:
  cam_overlaps: [1]
  camera_model: pinhole
  distortion_coeffs: [-0.16, 0.09, 0.0006, -0.0004]
  distortion_model: radtan
  intrinsics: [905.2, 903.6, 321.4, 238.2]
  resolution: [640, 480]
  rostopic: /cam0/image_raw
cam1:
  T_cn_cnm1:
  - [0.99995000041666526, -0.0099998333341666645, 0.0, -0.2794]
  - [0.0099998333341666645, 0.99995000041666526, 0.0, 0.0011]
  - [0.0, 0.0, 1.0, 0.0003]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0]
  camera_model: pinhole
  distortion_coeffs: [-0.14, 0.07, -0.0003, 0.0005]
  distortion_model: radtan
  intrinsics: [898.6, 897.9, 317.1, 243.6]
  resolution: [640, 480]
  rostopic: /cam1/image_raw
)";

void ExpectTriclopsLeft(const CameraIntrinsics& k) {
  EXPECT_EQ(k.width, 640);
  EXPECT_EQ(k.height, 480);
  EXPECT_DOUBLE_EQ(k.fx, 905.2);
  EXPECT_DOUBLE_EQ(k.fy, 903.6);
  EXPECT_DOUBLE_EQ(k.cx, 321.4);
  EXPECT_DOUBLE_EQ(k.cy, 238.2);
  EXPECT_DOUBLE_EQ(k.k1, -0.16);
  EXPECT_DOUBLE_EQ(k.k2, 0.09);
  EXPECT_DOUBLE_EQ(k.p1, 0.0006);
  EXPECT_DOUBLE_EQ(k.p2, -0.0004);
  EXPECT_EQ(k.k3, 0.0);
}

TEST(CameraFiles, ReadsWhatOpenCvRosAndKalibrWrite) {
  const std::string dir = avs::testing::UniqueTempDir("camfiles");
  ExpectTriclopsLeft(LoadCameraFile(Write(dir, "cv.yaml", kOpenCvSample)).at(0).intrinsics);
  const auto ros = LoadCameraFile(Write(dir, "ros.yaml", kRosSample));
  ExpectTriclopsLeft(ros.at(0).intrinsics);
  EXPECT_EQ(ros[0].name, "narrow_stereo/left");
  const auto kalibr = LoadCameraFile(Write(dir, "camchain.yaml", kKalibrSample));
  ASSERT_EQ(kalibr.size(), 2u);
  ExpectTriclopsLeft(kalibr[0].intrinsics);
  EXPECT_FALSE(kalibr[0].this_from_previous);
  ASSERT_TRUE(kalibr[1].this_from_previous);
  EXPECT_NEAR(kalibr[1].this_from_previous->translation().x(), -279.4, 1e-12);  // m -> mm
  EXPECT_DOUBLE_EQ(kalibr[1].intrinsics.fx, 898.6);
  // An OpenCV XML file, as FileStorage writes one.
  {
    cv::FileStorage fs(dir + "/cv.xml", cv::FileStorage::WRITE);
    fs << "camera_matrix" << (cv::Mat_<double>(3, 3) << 905.2, 0, 321.4, 0, 903.6, 238.2, 0, 0, 1);
    fs << "distortion_coefficients" << (cv::Mat_<double>(1, 5) << -0.16, 0.09, 0.0006, -0.0004, 0);
    fs << "image_width" << 640 << "image_height" << 480;
  }
  ExpectTriclopsLeft(LoadCameraFile(dir + "/cv.xml").at(0).intrinsics);
  fs::remove_all(dir);
}

CameraFileEntry RandomEntry(std::mt19937& rng, const std::string& name, bool with_k3) {
  std::uniform_real_distribution<double> u(-1, 1);
  CameraFileEntry e;
  e.name = name;
  CameraIntrinsics& k = e.intrinsics;
  k.width = 1280, k.height = 1024;
  k.fx = 1000 + 100 * u(rng), k.fy = 1000 + 100 * u(rng), k.cx = 640 + 10 * u(rng), k.cy = 512 + 10 * u(rng);
  k.k1 = 0.2 * u(rng), k.k2 = 0.05 * u(rng), k.p1 = 1e-3 * u(rng), k.p2 = 1e-3 * u(rng), k.k3 = with_k3 ? 0.01 * u(rng) : 0;
  return e;
}

Eigen::Isometry3d RandomPose(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  x.linear() = Eigen::AngleAxisd(0.3 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
  x.translation() = Eigen::Vector3d(-280 + u(rng), u(rng), u(rng));
  return x;
}

void ExpectSame(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  const auto x = a.ToArray(), y = b.ToArray();
  for (int i = 0; i < kIntrinsicsSize; ++i) EXPECT_EQ(x[i], y[i]) << i;  // bit for bit
}

TEST(CameraFiles, EveryWriterReadsBackExactly) {
  std::mt19937 rng(5);
  const std::string dir = avs::testing::UniqueTempDir("camfiles-rt");
  for (int trial = 0; trial < 20; ++trial) {
    for (CameraFileFormat f : {CameraFileFormat::kOpenCv, CameraFileFormat::kOpenCvXml, CameraFileFormat::kRosCameraInfo}) {
      CameraFileEntry e = RandomEntry(rng, "left", true);
      if (f != CameraFileFormat::kRosCameraInfo) e.this_from_previous = RandomPose(rng);
      const std::string p = Write(dir, std::string("cam.") + (f == CameraFileFormat::kOpenCvXml ? "xml" : "yaml"),
                                  FormatCameraFile(f, {e}));
      const CameraFileEntry back = LoadCameraFileEntry(p, "");
      ExpectSame(back.intrinsics, e.intrinsics);
      EXPECT_EQ(back.name, e.name);
      if (e.this_from_previous) {
        ASSERT_TRUE(back.this_from_previous);
        EXPECT_TRUE(back.this_from_previous->matrix() == e.this_from_previous->matrix()) << CameraFileFormatName(f);
      }
    }
    const CameraFileEntry a = RandomEntry(rng, "left", false);
    CameraFileEntry b = RandomEntry(rng, "right", false);
    b.this_from_previous = RandomPose(rng);
    const auto back = LoadCameraFile(Write(dir, "camchain.yaml", FormatCameraFile(CameraFileFormat::kKalibr, {a, b})));
    ASSERT_EQ(back.size(), 2u);
    ExpectSame(back[0].intrinsics, a.intrinsics);
    ExpectSame(back[1].intrinsics, b.intrinsics);
    EXPECT_TRUE(back[1].this_from_previous->linear() == b.this_from_previous->linear());
    // T_cn_cnm1 is in metres: mm / 1000 * 1000, exact to the last bit or one below it.
    EXPECT_LT((back[1].this_from_previous->translation() - b.this_from_previous->translation()).norm(), 1e-12);
  }
  fs::remove_all(dir);
}

TEST(CameraFiles, OpenCvFileStorageReadsOurOpenCvYaml) {
  std::mt19937 rng(6);
  const std::string dir = avs::testing::UniqueTempDir("camfiles-cv");
  CameraFileEntry e = RandomEntry(rng, "left", true);
  e.this_from_previous = RandomPose(rng);
  const std::string p = Write(dir, "left.yaml", FormatCameraFile(CameraFileFormat::kOpenCv, {e}));
  cv::FileStorage fs(p, cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat k, d, r, t;
  fs["camera_matrix"] >> k;
  fs["distortion_coefficients"] >> d;
  fs["R"] >> r;
  fs["T"] >> t;
  EXPECT_EQ(k.at<double>(0, 0), e.intrinsics.fx);
  EXPECT_EQ(k.at<double>(1, 1), e.intrinsics.fy);
  EXPECT_EQ(k.at<double>(0, 2), e.intrinsics.cx);
  EXPECT_EQ(k.at<double>(1, 2), e.intrinsics.cy);
  EXPECT_EQ(d.at<double>(4), e.intrinsics.k3);
  EXPECT_EQ(static_cast<int>(fs["image_width"]), 1280);
  EXPECT_EQ(r.at<double>(1, 2), e.this_from_previous->linear()(1, 2));
  EXPECT_EQ(t.at<double>(0), e.this_from_previous->translation().x());
  fs::remove_all(dir);
}

void ExpectError(const std::string& text, const std::string& name, const std::string& expected, int line = -1) {
  const std::string dir = avs::testing::UniqueTempDir("camfiles-bad");
  const std::string p = Write(dir, name, text);
  try {
    LoadCameraFile(p);
    ADD_FAILURE() << "no error, expected " << expected;
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    if (line >= 0) {
      EXPECT_EQ(e.line(), line) << e.what();
    }
  }
  fs::remove_all(dir);
}

TEST(CameraFiles, UnsupportedModelsAreNamed) {
  ExpectError(std::regex_replace(kRosSample, std::regex("plumb_bob"), "equidistant"), "ros.yaml",
              "distortion model 'equidistant' is not supported", 8);
  ExpectError(std::regex_replace(kKalibrSample, std::regex("camera_model: pinhole\n  distortion_coeffs: \\[-0.16"),
                                 "camera_model: ds\n  distortion_coeffs: [-0.16"),
              "camchain.yaml", "camera model 'ds' (double sphere) is not supported", 3);
  ExpectError(std::regex_replace(kKalibrSample, std::regex("radtan"), "equidistant"), "camchain.yaml",
              "distortion model 'equidistant' (fisheye) is not supported");
  ExpectError(std::regex_replace(kKalibrSample, std::regex("pinhole"), "omni"), "camchain.yaml", "camera model 'omni'");
  // OpenCV's rational model with k4 ≠ 0.
  ExpectError(std::regex_replace(std::string(kOpenCvSample), std::regex("rows: 5\n   cols: 1\n   dt: d\n   data: \\[ -1.6e-01"),
                                 "rows: 8\n   cols: 1\n   dt: d\n   data: [ 0.5, 0, 0, -1.6e-01"),
              "cv.yaml", "rational / thin-prism / tilted model");
  ExpectError("foo: 1\n", "other.yaml", "not a camera file avs reads", 1);
  ExpectError(std::regex_replace(kRosSample, std::regex("905.2, 0, 321.4"), "905.2, 0.5, 321.4"), "ros.yaml", "skew");
}

TEST(CameraFiles, KalibrK3CannotBeWritten) {
  std::mt19937 rng(7);
  EXPECT_THROW(FormatCameraFile(CameraFileFormat::kKalibr, {RandomEntry(rng, "left", true)}), std::invalid_argument);
}

// A manifest takes `intrinsics: {file: ...}` (and `camera:` for a Kalibr chain), checks the
// image size, and gives the same intrinsics as the inline map.
TEST(CameraFiles, ManifestReadsIntrinsicsFromCameraFiles) {
  const std::string src = std::string(AVS_SOURCE_DIR) + "/datasets/triclops-sim";
  const std::string dir = avs::testing::UniqueTempDir("camfiles-manifest");
  fs::copy_file(src + "/head.yaml", dir + "/head.yaml");
  fs::copy_file(src + "/target.yaml", dir + "/target.yaml");
  std::ifstream in(src + "/manifest.yaml");
  std::string manifest((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const Dataset inline_dataset = LoadDataset(src);
  Write(dir, "left.yaml", kOpenCvSample);
  Write(dir, "camchain.yaml", kKalibrSample);
  manifest = std::regex_replace(manifest, std::regex("intrinsics: \\{fx: 905.2[^}]*\\}"), "intrinsics: {file: left.yaml}");
  manifest = std::regex_replace(manifest, std::regex("intrinsics: \\{fx: 898.6[^}]*\\}"),
                                "intrinsics: {file: camchain.yaml, camera: cam1}");
  Write(dir, "manifest.yaml", manifest);
  const Dataset d = LoadDataset(dir);
  for (int c = 0; c < 2; ++c) {
    ASSERT_TRUE(d.intrinsics[c]);
    const auto a = d.intrinsics[c]->ToArray(), b = inline_dataset.intrinsics[c]->ToArray();
    for (int i = 0; i < kIntrinsicsSize; ++i) EXPECT_DOUBLE_EQ(a[i], b[i]) << c << " " << i;
  }
  // A camera file for another image size is an error at the manifest's line.
  Write(dir, "left.yaml", std::regex_replace(kOpenCvSample, std::regex("image_width: 640"), "image_width: 1280"));
  try {
    LoadDataset(dir);
    ADD_FAILURE() << "no error";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("1280×480 px images, the manifest's image_size is 640×480"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("manifest.yaml"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace avs::calib
