#pragma once
// The pixel camera model of avs: OpenCV's pinhole with radial-tangential distortion
// (k1, k2, p1, p2, k3), pixel units, pixel centres at integer coordinates (OpenCV's convention).
// The camera frame is the head's: z along the optical axis, x right, y down — OpenCV's too, so a
// head camera pose converts to cv::projectPoints' rvec/tvec without any axis flip.
//
// Parameter order of an intrinsics vector (one Ceres block when intrinsics are estimated):
//   [fx, fy, cx, cy, k1, k2, p1, p2, k3]   (fx, fy, cx, cy in px; k, p unitless)
#include <Eigen/Core>
#include <array>

namespace avs {

inline constexpr int kIntrinsicsSize = 9;

struct CameraIntrinsics {
  int width = 0, height = 0;  // px
  double fx = 0, fy = 0;      // px
  double cx = 0, cy = 0;      // px
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;

  std::array<double, kIntrinsicsSize> ToArray() const { return {fx, fy, cx, cy, k1, k2, p1, p2, k3}; }
  static CameraIntrinsics FromArray(const double* p, int width, int height) {
    CameraIntrinsics c;
    c.width = width;
    c.height = height;
    c.fx = p[0], c.fy = p[1], c.cx = p[2], c.cy = p[3];
    c.k1 = p[4], c.k2 = p[5], c.p1 = p[6], c.p2 = p[7], c.k3 = p[8];
    return c;
  }
};

// Projects a camera-frame point (x, y, z), z > 0, with intrinsics in the order above: the one
// copy of the distortion polynomial (the same formula as cv::projectPoints; tests check it
// against OpenCV). When non-null, also its analytic derivatives (GTSAM's optional-Jacobian
// style, so evaluation and differentiation cannot drift apart): d_point (2×3, w.r.t. the
// camera-frame point) and d_intrinsics (2×9, w.r.t. the intrinsics vector). Templated so that
// Ceres' autodiff (the oracle of the analytic Jacobians) runs the same formula.
template <typename T>
Eigen::Matrix<T, 2, 1> ProjectPoint(const T* intrinsics, const Eigen::Matrix<T, 3, 1>& p,
                                    Eigen::Matrix<T, 2, 3>* d_point = nullptr,
                                    Eigen::Matrix<T, 2, kIntrinsicsSize>* d_intrinsics = nullptr) {
  const T& fx = intrinsics[0];
  const T& fy = intrinsics[1];
  const T& cx = intrinsics[2];
  const T& cy = intrinsics[3];
  const T& k1 = intrinsics[4];
  const T& k2 = intrinsics[5];
  const T& p1 = intrinsics[6];
  const T& p2 = intrinsics[7];
  const T& k3 = intrinsics[8];
  const T x = p.x() / p.z(), y = p.y() / p.z();
  const T r2 = x * x + y * y;
  const T radial = T(1) + r2 * (k1 + r2 * (k2 + r2 * k3));
  const T xd = x * radial + T(2) * p1 * x * y + p2 * (r2 + T(2) * x * x);
  const T yd = y * radial + p1 * (r2 + T(2) * y * y) + T(2) * p2 * x * y;
  if (d_point) {
    // d(radial)/d(r2), then d(xd, yd)/d(x, y), then d(x, y)/d(p).
    const T dradial = k1 + r2 * (T(2) * k2 + T(3) * r2 * k3);
    const T dxd_dx = radial + T(2) * x * x * dradial + T(2) * p1 * y + T(6) * p2 * x;
    const T dxd_dy = T(2) * x * y * dradial + T(2) * p1 * x + T(2) * p2 * y;
    const T dyd_dx = dxd_dy;
    const T dyd_dy = radial + T(2) * y * y * dradial + T(6) * p1 * y + T(2) * p2 * x;
    Eigen::Matrix<T, 2, 2> dd;
    dd << fx * dxd_dx, fx * dxd_dy, fy * dyd_dx, fy * dyd_dy;
    Eigen::Matrix<T, 2, 3> dn;
    const T iz = T(1) / p.z();
    dn << iz, T(0), -x * iz, T(0), iz, -y * iz;
    *d_point = dd * dn;
  }
  if (d_intrinsics) {
    d_intrinsics->setZero();
    (*d_intrinsics)(0, 0) = xd;
    (*d_intrinsics)(1, 1) = yd;
    (*d_intrinsics)(0, 2) = T(1);
    (*d_intrinsics)(1, 3) = T(1);
    (*d_intrinsics)(0, 4) = fx * x * r2;
    (*d_intrinsics)(1, 4) = fy * y * r2;
    (*d_intrinsics)(0, 5) = fx * x * r2 * r2;
    (*d_intrinsics)(1, 5) = fy * y * r2 * r2;
    (*d_intrinsics)(0, 6) = fx * T(2) * x * y;
    (*d_intrinsics)(1, 6) = fy * (r2 + T(2) * y * y);
    (*d_intrinsics)(0, 7) = fx * (r2 + T(2) * x * x);
    (*d_intrinsics)(1, 7) = fy * T(2) * x * y;
    (*d_intrinsics)(0, 8) = fx * x * r2 * r2 * r2;
    (*d_intrinsics)(1, 8) = fy * y * r2 * r2 * r2;
  }
  return Eigen::Matrix<T, 2, 1>(fx * xd + cx, fy * yd + cy);
}

inline Eigen::Vector2d Project(const CameraIntrinsics& c, const Eigen::Vector3d& p) {
  const auto a = c.ToArray();
  return ProjectPoint<double>(a.data(), p);
}

// ProjectPoint<double> with its Jacobians (the name the identification residual calls).
inline Eigen::Vector2d ProjectWithJacobians(const double* intrinsics, const Eigen::Vector3d& p,
                                            Eigen::Matrix<double, 2, 3>* d_point,
                                            Eigen::Matrix<double, 2, kIntrinsicsSize>* d_intrinsics) {
  return ProjectPoint<double>(intrinsics, p, d_point, d_intrinsics);
}

}  // namespace avs
