#include "calib/camera_model.h"

namespace avs {

Eigen::Vector2d ProjectWithJacobians(const double* in, const Eigen::Vector3d& p,
                                     Eigen::Matrix<double, 2, 3>* d_point,
                                     Eigen::Matrix<double, 2, kIntrinsicsSize>* d_intrinsics) {
  const double fx = in[0], fy = in[1], cx = in[2], cy = in[3];
  const double k1 = in[4], k2 = in[5], p1 = in[6], p2 = in[7], k3 = in[8];
  const double iz = 1.0 / p.z();
  const double x = p.x() * iz, y = p.y() * iz;
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  if (d_point) {
    // d(radial)/d(r2), then d(xd, yd)/d(x, y), then d(x, y)/d(p).
    const double dradial = k1 + r2 * (2 * k2 + 3 * r2 * k3);
    const double dxd_dx = radial + 2 * x * x * dradial + 2 * p1 * y + 6 * p2 * x;
    const double dxd_dy = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
    const double dyd_dx = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
    const double dyd_dy = radial + 2 * y * y * dradial + 6 * p1 * y + 2 * p2 * x;
    Eigen::Matrix<double, 2, 2> dd;
    dd << fx * dxd_dx, fx * dxd_dy, fy * dyd_dx, fy * dyd_dy;
    Eigen::Matrix<double, 2, 3> dn;
    dn << iz, 0, -x * iz, 0, iz, -y * iz;
    *d_point = dd * dn;
  }
  if (d_intrinsics) {
    d_intrinsics->setZero();
    (*d_intrinsics)(0, 0) = xd;
    (*d_intrinsics)(1, 1) = yd;
    (*d_intrinsics)(0, 2) = 1;
    (*d_intrinsics)(1, 3) = 1;
    (*d_intrinsics)(0, 4) = fx * x * r2;
    (*d_intrinsics)(1, 4) = fy * y * r2;
    (*d_intrinsics)(0, 5) = fx * x * r2 * r2;
    (*d_intrinsics)(1, 5) = fy * y * r2 * r2;
    (*d_intrinsics)(0, 6) = fx * 2 * x * y;
    (*d_intrinsics)(1, 6) = fy * (r2 + 2 * y * y);
    (*d_intrinsics)(0, 7) = fx * (r2 + 2 * x * x);
    (*d_intrinsics)(1, 7) = fy * 2 * x * y;
    (*d_intrinsics)(0, 8) = fx * x * r2 * r2 * r2;
    (*d_intrinsics)(1, 8) = fy * y * r2 * r2 * r2;
  }
  return Eigen::Vector2d(fx * xd + cx, fy * yd + cy);
}

}  // namespace avs
