// Undistort as the inverse of the distortion; DistortJacobian against finite differences.
#include <gtest/gtest.h>

#include "calib/lens.h"

namespace avs::calib {
namespace {

CameraIntrinsics TestCamera() {
  CameraIntrinsics k;
  k.width = 640, k.height = 480;
  k.fx = 905.5, k.fy = 903.25, k.cx = 318.7, k.cy = 241.3;
  k.k1 = -0.17, k.k2 = 0.11, k.p1 = 0.0012, k.p2 = -0.0008, k.k3 = -0.02;
  return k;
}

TEST(Lens, UndistortInvertsDistortion) {
  const CameraIntrinsics k = TestCamera();
  for (int v = 0; v < k.height; v += 37) {
    for (int u = 0; u < k.width; u += 41) {
      Eigen::Vector2d n;
      ASSERT_TRUE(Undistort(k, Eigen::Vector2d(u, v), &n));
      EXPECT_NEAR((Project(k, Eigen::Vector3d(n.x(), n.y(), 1)) - Eigen::Vector2d(u, v)).norm(), 0, 1e-9);
    }
  }
}

TEST(Lens, DistortJacobianMatchesFiniteDifferences) {
  const CameraIntrinsics k = TestCamera();
  for (const Eigen::Vector2d& n : {Eigen::Vector2d(0.1, -0.2), Eigen::Vector2d(-0.3, 0.25), Eigen::Vector2d(0, 0)}) {
    const Eigen::Matrix2d j = DistortJacobian(k, n.x(), n.y());
    for (int c = 0; c < 2; ++c) {
      const double h = 1e-6;
      Eigen::Vector2d a = n, b = n;
      a[c] += h, b[c] -= h;
      const Eigen::Vector2d fd =
          (Project(k, Eigen::Vector3d(a.x(), a.y(), 1)) - Project(k, Eigen::Vector3d(b.x(), b.y(), 1))) / (2 * h);
      EXPECT_NEAR((j.col(c) - fd).norm(), 0, 1e-4);
    }
  }
}

TEST(Lens, Validation) {
  CameraIntrinsics k = TestCamera();
  EXPECT_EQ(ValidateIntrinsics(k), "");
  k.fx = 0;
  EXPECT_NE(ValidateIntrinsics(k), "");
  k = TestCamera();
  k.width = 0;
  EXPECT_NE(ValidateIntrinsics(k), "");
  EXPECT_STREQ(IntrinsicsParameterName(4), "k1");
}

}  // namespace
}  // namespace avs::calib
