#include "model/triangulation.h"

#include <Eigen/LU>

#include "model/dh.h"

namespace avs {

const char* TriangulationStatusName(TriangulationStatus s) {
  switch (s) {
    case TriangulationStatus::kOk:
      return "ok";
    case TriangulationStatus::kDegenerate:
      return "degenerate (parallel rays)";
    case TriangulationStatus::kBehindCamera:
      return "behind a camera";
  }
  return "?";
}

namespace {
// L = [[f, 0, −u], [0, f, −v]]: rows of A are L·R, b = −L·t.
Eigen::Matrix<double, 2, 3> ProjectionRows(const CameraView& v) {
  Eigen::Matrix<double, 2, 3> l;
  l << v.focal_length, 0, -v.image_point.x(), 0, v.focal_length, -v.image_point.y();
  return l;
}
}  // namespace

Triangulation Triangulate(const CameraView* views, int count) {
  Triangulation out;
  Eigen::Matrix3d n = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  for (int c = 0; c < count; ++c) {
    const Eigen::Matrix<double, 2, 3> l = ProjectionRows(views[c]);
    const Eigen::Matrix<double, 2, 3> a = l * views[c].camera_from_base.leftCols<3>();
    const Eigen::Vector2d b = -l * views[c].camera_from_base.col(3);
    n.noalias() += a.transpose() * a;
    atb.noalias() += a.transpose() * b;
  }
  bool invertible = false;
  double det = 0;
  n.computeInverseAndDetWithCheck(out.normal_inverse, det, invertible);
  // Relative conditioning: reject when AᵀA is singular to working precision.
  const double cond = n.norm() * out.normal_inverse.norm();
  if (!invertible || !(cond < 1e12)) {
    out.status = TriangulationStatus::kDegenerate;
    return out;
  }
  out.point = out.normal_inverse * atb;
  out.status = TriangulationStatus::kOk;
  for (int c = 0; c < count; ++c) {
    const double z = views[c].camera_from_base.row(2).head<3>().dot(out.point) +
                     views[c].camera_from_base(2, 3);
    if (!(z > 0)) out.status = TriangulationStatus::kBehindCamera;
  }
  return out;
}

void TriangulationJacobian(const CameraView* views, int count, const Triangulation& tri,
                           Matrix36d* jacobians) {
  for (int c = 0; c < count; ++c) {
    const Eigen::Matrix3d r = views[c].camera_from_base.leftCols<3>();
    const Eigen::Vector3d pc = r * tri.point + views[c].camera_from_base.col(3);
    const Eigen::Matrix<double, 2, 3> l = ProjectionRows(views[c]);
    const Eigen::Matrix3d ltl = l.transpose() * l;
    const Eigen::Vector3d w = ltl * pc;  // Lᵀρ, ρ the camera's two residuals
    Matrix36d df;                        // ∂F/∂ξ_c with F = Σ (LR')ᵀ ρ
    df.leftCols<3>() = -r.transpose() * ltl;
    df.rightCols<3>() = r.transpose() * ltl * Skew(pc) - r.transpose() * Skew(w);
    jacobians[c].noalias() = -tri.normal_inverse * df;
  }
}

}  // namespace avs
