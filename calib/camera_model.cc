#include "calib/camera_model.h"

#include <Eigen/LU>
#include <cmath>

namespace avs::calib {

CameraIntrinsics CameraIntrinsics::FromParameters(int width, int height, const double* p) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = p[0], k.fy = p[1], k.cx = p[2], k.cy = p[3];
  k.k1 = p[4], k.k2 = p[5], k.p1 = p[6], k.p2 = p[7], k.k3 = p[8];
  return k;
}

const char* CameraIntrinsics::ParameterName(int i) {
  static const char* names[kIntrinsicsSize] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  return names[i];
}

Eigen::Matrix2d DistortJacobian(const CameraIntrinsics& k, double x, double y) {
  const double r2 = x * x + y * y;
  const double radial = 1 + k.k1 * r2 + k.k2 * r2 * r2 + k.k3 * r2 * r2 * r2;
  const double dradial_dr2 = k.k1 + 2 * k.k2 * r2 + 3 * k.k3 * r2 * r2;
  // d(xd)/dx, d(xd)/dy, d(yd)/dx, d(yd)/dy
  const double dxx = radial + x * dradial_dr2 * 2 * x + 2 * k.p1 * y + k.p2 * (2 * x + 4 * x);
  const double dxy = x * dradial_dr2 * 2 * y + 2 * k.p1 * x + k.p2 * 2 * y;
  const double dyx = y * dradial_dr2 * 2 * x + k.p1 * 2 * x + 2 * k.p2 * y;
  const double dyy = radial + y * dradial_dr2 * 2 * y + k.p1 * (2 * y + 4 * y) + 2 * k.p2 * x;
  Eigen::Matrix2d j;
  j << k.fx * dxx, k.fx * dxy, k.fy * dyx, k.fy * dyy;
  return j;
}

Eigen::Matrix<double, 2, 3> ProjectJacobian(const CameraIntrinsics& k, const Eigen::Vector3d& p) {
  const double iz = 1.0 / p.z(), x = p.x() * iz, y = p.y() * iz;
  Eigen::Matrix<double, 2, 3> dn;  // ∂(x, y)/∂(X, Y, Z)
  dn << iz, 0, -x * iz, 0, iz, -y * iz;
  return DistortJacobian(k, x, y) * dn;
}

bool Undistort(const CameraIntrinsics& k, const Eigen::Vector2d& pixel, Eigen::Vector2d* normalized) {
  const std::array<double, kIntrinsicsSize> params = k.Parameters();
  Eigen::Vector2d n((pixel.x() - k.cx) / k.fx, (pixel.y() - k.cy) / k.fy);
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector2d r = DistortNormalized(params.data(), n.x(), n.y()) - pixel;
    if (r.norm() < 1e-12) {
      *normalized = n;
      return true;
    }
    const Eigen::Matrix2d j = DistortJacobian(k, n.x(), n.y());
    if (!(std::abs(j.determinant()) > 1e-12)) return false;
    n -= j.inverse() * r;
    if (!std::isfinite(n.x()) || !std::isfinite(n.y())) return false;
  }
  const Eigen::Vector2d r = DistortNormalized(params.data(), n.x(), n.y()) - pixel;
  *normalized = n;
  return r.norm() < 1e-9;
}

std::string ValidateIntrinsics(const CameraIntrinsics& k) {
  if (k.width < 1 || k.height < 1 || k.width > 100000 || k.height > 100000) return "image size must be 1 to 100000 px";
  if (!(k.fx > 0) || !(k.fy > 0)) return "fx and fy must be positive";
  for (double v : k.Parameters())
    if (!std::isfinite(v)) return "every intrinsic parameter must be a finite number";
  return "";
}

}  // namespace avs::calib
