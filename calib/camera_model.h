#pragma once
// Pinhole camera with OpenCV's radial-tangential distortion (the 5-coefficient model of
// cv::projectPoints: k1, k2, p1, p2, k3), in pixels, OpenCV's pixel convention (pixel centres at
// integer coordinates, calib/apriltag_adapter.h). Camera frame: z along the optical axis, x
// right, y down (the head's camera frame, model/head.h, and OpenCV's).
//
//   x = X/Z, y = Y/Z, r² = x² + y²
//   radial = 1 + k1 r² + k2 r⁴ + k3 r⁶
//   x' = x·radial + 2 p1 x y + p2 (r² + 2x²)
//   y' = y·radial + p1 (r² + 2y²) + 2 p2 x y
//   u = fx x' + cx,  v = fy y' + cy
//
// Parameter-vector order (for Ceres parameter blocks and reports), kIntrinsicsSize entries:
//   [fx, fy, cx, cy, k1, k2, p1, p2, k3]      (px, px, px, px, -, -, -, -, -)
#include <Eigen/Core>
#include <array>
#include <string>

namespace avs::calib {

inline constexpr int kIntrinsicsSize = 9;

struct CameraIntrinsics {
  int width = 0, height = 0;        // image size, px
  double fx = 0, fy = 0;            // focal lengths, px
  double cx = 0, cy = 0;            // principal point, px (OpenCV convention)
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;

  std::array<double, kIntrinsicsSize> Parameters() const { return {fx, fy, cx, cy, k1, k2, p1, p2, k3}; }
  static CameraIntrinsics FromParameters(int width, int height, const double* p);
  // "fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3".
  static const char* ParameterName(int i);
};

// Normalised image point (x, y) -> pixel, through the distortion. `params` in the order above.
template <typename T>
Eigen::Matrix<T, 2, 1> DistortNormalized(const T* params, const T& x, const T& y) {
  const T r2 = x * x + y * y;
  const T radial = T(1) + params[4] * r2 + params[5] * r2 * r2 + params[8] * r2 * r2 * r2;
  const T xd = x * radial + T(2) * params[6] * x * y + params[7] * (r2 + T(2) * x * x);
  const T yd = y * radial + params[6] * (r2 + T(2) * y * y) + T(2) * params[7] * x * y;
  return Eigen::Matrix<T, 2, 1>(params[0] * xd + params[2], params[1] * yd + params[3]);
}

// A camera-frame point (mm, Z > 0) -> pixel, with intrinsics as a parameter block: usable from
// Ceres autodiff with the intrinsics free. Identical maths to cv::projectPoints.
template <typename T>
Eigen::Matrix<T, 2, 1> ProjectWithParameters(const T* params, const Eigen::Matrix<T, 3, 1>& p) {
  const T x = p.x() / p.z(), y = p.y() / p.z();
  return DistortNormalized(params, x, y);
}

// The same with fixed intrinsics (the point may be any scalar type, e.g. a ceres::Jet).
template <typename T>
Eigen::Matrix<T, 2, 1> Project(const CameraIntrinsics& k, const Eigen::Matrix<T, 3, 1>& p) {
  const std::array<double, kIntrinsicsSize> d = k.Parameters();
  T params[kIntrinsicsSize];
  for (int i = 0; i < kIntrinsicsSize; ++i) params[i] = T(d[i]);
  return ProjectWithParameters(params, p);
}

// ∂pixel/∂point (2×3), analytic, at a camera-frame point with Z > 0.
Eigen::Matrix<double, 2, 3> ProjectJacobian(const CameraIntrinsics& k, const Eigen::Vector3d& p);

// ∂pixel/∂(x, y) of DistortNormalized (2×2).
Eigen::Matrix2d DistortJacobian(const CameraIntrinsics& k, double x, double y);

// The inverse of the distortion: the normalised point (x, y) whose pixel is `pixel`, by Newton's
// method to 1e-12 px. False when it does not converge (far outside the image, where the
// polynomial folds over).
bool Undistort(const CameraIntrinsics& k, const Eigen::Vector2d& pixel, Eigen::Vector2d* normalized);

// Checks sizes and focal lengths; "" when valid, else the reason.
std::string ValidateIntrinsics(const CameraIntrinsics& k);

}  // namespace avs::calib
