// Project<T> against OpenCV's cv::projectPoints, its analytic Jacobian against finite
// differences, and Undistort as the inverse of the distortion.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>

#include "calib/camera_model.h"

namespace avs::calib {
namespace {

CameraIntrinsics TestCamera() {
  CameraIntrinsics k;
  k.width = 640, k.height = 480;
  k.fx = 905.5, k.fy = 903.25, k.cx = 318.7, k.cy = 241.3;
  k.k1 = -0.17, k.k2 = 0.11, k.p1 = 0.0012, k.p2 = -0.0008, k.k3 = -0.02;
  return k;
}

TEST(CameraModel, ProjectMatchesOpenCv) {
  const CameraIntrinsics k = TestCamera();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-300, 300), z(400, 1500);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < 200; ++i) pts.emplace_back(xy(rng), xy(rng), z(rng));
  const cv::Mat camera = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const cv::Mat dist = (cv::Mat_<double>(1, 5) << k.k1, k.k2, k.p1, k.p2, k.k3);
  std::vector<cv::Point2d> cv_px;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), camera, dist, cv_px);
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector2d px = Project(k, Eigen::Vector3d(pts[i].x, pts[i].y, pts[i].z));
    EXPECT_NEAR(px.x(), cv_px[i].x, 1e-9);
    EXPECT_NEAR(px.y(), cv_px[i].y, 1e-9);
  }
}

TEST(CameraModel, JacobianMatchesFiniteDifferences) {
  const CameraIntrinsics k = TestCamera();
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(120, -80, 700), Eigen::Vector3d(-250, 190, 650), Eigen::Vector3d(0, 0, 900)}) {
    const Eigen::Matrix<double, 2, 3> j = ProjectJacobian(k, p);
    for (int c = 0; c < 3; ++c) {
      const double h = 1e-4;
      Eigen::Vector3d a = p, b = p;
      a[c] += h, b[c] -= h;
      const Eigen::Vector2d fd = (Project(k, a) - Project(k, b)) / (2 * h);
      EXPECT_NEAR((j.col(c) - fd).norm(), 0, 1e-6 * std::max(1.0, fd.norm())) << "column " << c;
    }
  }
}

TEST(CameraModel, UndistortInvertsDistortion) {
  const CameraIntrinsics k = TestCamera();
  const auto params = k.Parameters();
  for (int v = 0; v < k.height; v += 37) {
    for (int u = 0; u < k.width; u += 41) {
      Eigen::Vector2d n;
      ASSERT_TRUE(Undistort(k, Eigen::Vector2d(u, v), &n));
      const Eigen::Vector2d back = DistortNormalized(params.data(), n.x(), n.y());
      EXPECT_NEAR((back - Eigen::Vector2d(u, v)).norm(), 0, 1e-9);
    }
  }
}

TEST(CameraModel, Validation) {
  CameraIntrinsics k = TestCamera();
  EXPECT_EQ(ValidateIntrinsics(k), "");
  k.fx = 0;
  EXPECT_NE(ValidateIntrinsics(k), "");
  k = TestCamera();
  k.width = 0;
  EXPECT_NE(ValidateIntrinsics(k), "");
}

}  // namespace
}  // namespace avs::calib
