#include "calib/camera_model.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>

namespace avs {
namespace {

CameraIntrinsics Sample() {
  CameraIntrinsics c;
  c.width = 800;
  c.height = 600;
  c.fx = 910.5, c.fy = 905.25, c.cx = 401.3, c.cy = 297.8;
  c.k1 = -0.17, c.k2 = 0.031, c.p1 = 0.0011, c.p2 = -0.0007, c.k3 = -0.004;
  return c;
}

// Our projection is OpenCV's: the same pixels as cv::projectPoints for the same point.
TEST(CameraModel, MatchesOpenCvProjectPoints) {
  const CameraIntrinsics c = Sample();
  const cv::Matx33d k(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  const std::vector<double> dist = {c.k1, c.k2, c.p1, c.p2, c.k3};
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < 200; ++i) pts.emplace_back(300 * u(rng), 250 * u(rng), 600 + 300 * u(rng));
  std::vector<cv::Point2d> cvpix;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, dist, cvpix);
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector2d p = Project(c, {pts[i].x, pts[i].y, pts[i].z});
    EXPECT_NEAR(p.x(), cvpix[i].x, 1e-9);
    EXPECT_NEAR(p.y(), cvpix[i].y, 1e-9);
  }
}

TEST(CameraModel, AnalyticJacobiansMatchFiniteDifferences) {
  const CameraIntrinsics c = Sample();
  auto in = c.ToArray();
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d p(300 * u(rng), 250 * u(rng), 700 + 200 * u(rng));
    Eigen::Matrix<double, 2, 3> dp;
    Eigen::Matrix<double, 2, kIntrinsicsSize> di;
    ProjectWithJacobians(in.data(), p, &dp, &di);
    for (int k = 0; k < 3; ++k) {
      const double h = 1e-4;
      Eigen::Vector3d a = p, b = p;
      a[k] += h;
      b[k] -= h;
      const Eigen::Vector2d fd = (ProjectPoint<double>(in.data(), a) - ProjectPoint<double>(in.data(), b)) / (2 * h);
      EXPECT_LT((dp.col(k) - fd).norm(), 1e-7 * std::max(1.0, fd.norm()));
    }
    for (int k = 0; k < kIntrinsicsSize; ++k) {
      const double h = 1e-6 * std::max(1.0, std::abs(in[k]));
      auto a = in, b = in;
      a[k] += h;
      b[k] -= h;
      const Eigen::Vector2d fd = (ProjectPoint<double>(a.data(), p) - ProjectPoint<double>(b.data(), p)) / (2 * h);
      EXPECT_LT((di.col(k) - fd).norm(), 1e-6 * std::max(1.0, fd.norm())) << "intrinsic " << k;
    }
  }
}

}  // namespace
}  // namespace avs
