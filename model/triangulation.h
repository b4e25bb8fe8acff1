#pragma once
// Least-squares triangulation of one image point seen by two or more cameras (paper
// Section 3.1-3.2, eq. 27-38, after Hutchinson, Hager and Corke).
//
// Camera c maps base coordinates to its own frame by camera_from_base = [R | t] (the inverse
// of eq. 34-35's base_from_camera). With the pinhole of eq. 21 (u, v) = f·(x, y)/z, each
// camera contributes two rows (eq. 28-29, 31-32; the stacking of eq. 37-38 as corrected in
// ERRATA):
//     (f·R1 − u·R3)·P = u·tz − f·tx
//     (f·R2 − v·R3)·P = v·tz − f·ty
// and P = (AᵀA)⁻¹Aᵀb (eq. 36). Row-wise the residual is f·x_c − u·z_c, f·y_c − v·z_c with
// p_c = R·P + t, which is what the derivative below uses.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace avs {

using Matrix34d = Eigen::Matrix<double, 3, 4>;
using Matrix36d = Eigen::Matrix<double, 3, 6>;

// One camera's view of the point. camera_from_base may be any 3×4 [R | t] (eq. 20's first-order
// pose gives a slightly non-orthonormal R; the least squares do not mind).
struct CameraView {
  Matrix34d camera_from_base;
  double focal_length = 0;  // mm
  Eigen::Vector2d image_point = Eigen::Vector2d::Zero();  // (u, v) on the image plane, mm
};

enum class TriangulationStatus {
  kOk,
  kDegenerate,     // AᵀA (numerically) singular: the rays are parallel
  kBehindCamera,   // the least-squares point lies behind (or on the centre plane of) a camera
};
const char* TriangulationStatusName(TriangulationStatus s);

struct Triangulation {
  TriangulationStatus status = TriangulationStatus::kDegenerate;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // base frame, mm
  Eigen::Matrix3d normal_inverse = Eigen::Matrix3d::Zero();  // (AᵀA)⁻¹, for derivatives
};

// Eq. 36 over `count` views.
Triangulation Triangulate(const CameraView* views, int count);

inline Matrix34d CameraFromBase(const Eigen::Isometry3d& base_from_camera) {
  return base_from_camera.inverse().matrix().topRows<3>();
}
// General inverse, for eq. 20's not-quite-rigid poses.
inline Matrix34d CameraFromBase(const Eigen::Matrix4d& base_from_camera) {
  return base_from_camera.inverse().topRows<3>();
}

// ∂P/∂ξ_c (3×6) of the least-squares point with respect to a small change of camera c's pose,
// base_from_camera → base_from_camera·(I + Δ(ξ_c)), ξ_c = (translation; rotation) in the
// camera frame. Exact (implicit-function) derivative, valid also when the rays do not meet.
// `views` must hold rigid poses; `tri` the result of Triangulate on the same views.
void TriangulationJacobian(const CameraView* views, int count, const Triangulation& tri,
                           Matrix36d* jacobians);

}  // namespace avs
