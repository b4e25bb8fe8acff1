#include "calib/lens.h"

#include <Eigen/LU>
#include <cmath>

#include "model/io/yaml_node.h"

namespace avs::calib {

const char* IntrinsicsParameterName(int i) {
  static const char* names[kIntrinsicsSize] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  return names[i];
}

Eigen::Matrix2d DistortJacobian(const CameraIntrinsics& k, double x, double y) {
  // At Z = 1 the point Jacobian's first two columns are ∂pixel/∂(x, y).
  const auto a = k.ToArray();
  Eigen::Matrix<double, 2, 3> d_point;
  ProjectPoint<double>(a.data(), Eigen::Vector3d(x, y, 1.0), &d_point);
  return d_point.leftCols<2>();
}

bool Undistort(const CameraIntrinsics& k, const Eigen::Vector2d& pixel, Eigen::Vector2d* normalized) {
  const auto a = k.ToArray();
  Eigen::Vector2d n((pixel.x() - k.cx) / k.fx, (pixel.y() - k.cy) / k.fy);
  for (int it = 0; it < 50; ++it) {
    Eigen::Matrix<double, 2, 3> d_point;
    const Eigen::Vector2d r = ProjectPoint<double>(a.data(), Eigen::Vector3d(n.x(), n.y(), 1.0), &d_point) - pixel;
    if (r.norm() < 1e-12) {
      *normalized = n;
      return true;
    }
    const Eigen::Matrix2d j = d_point.leftCols<2>();
    if (!(std::abs(j.determinant()) > 1e-12)) return false;
    n -= j.inverse() * r;
    if (!std::isfinite(n.x()) || !std::isfinite(n.y())) return false;
  }
  const Eigen::Vector2d r = ProjectPoint<double>(a.data(), Eigen::Vector3d(n.x(), n.y(), 1.0)) - pixel;
  *normalized = n;
  return r.norm() < 1e-9;
}

std::string ValidateIntrinsics(const CameraIntrinsics& k) {
  if (k.width < 1 || k.height < 1 || k.width > 100000 || k.height > 100000) return "image size must be 1 to 100000 px";
  if (!(k.fx > 0) || !(k.fy > 0)) return "fx and fy must be positive";
  for (double v : k.ToArray())
    if (!std::isfinite(v)) return "every intrinsic parameter must be a finite number";
  return "";
}

namespace {
CameraIntrinsics ReadParameters(const io::YamlNode& map, int width, int height) {
  double p[kIntrinsicsSize];
  for (int i = 0; i < kIntrinsicsSize; ++i) p[i] = map[IntrinsicsParameterName(i)].Double();
  const CameraIntrinsics k = CameraIntrinsics::FromArray(p, width, height);
  const std::string why = ValidateIntrinsics(k);
  if (!why.empty()) map.Fail(why);
  return k;
}
}  // namespace

CameraIntrinsics ReadIntrinsics(const io::YamlNode& map, int width, int height) {
  map.CheckKeys({"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"});
  return ReadParameters(map, width, height);
}

CameraIntrinsics ReadIntrinsicsWithSize(const io::YamlNode& map) {
  map.CheckKeys({"width", "height", "fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"});
  const long width = map["width"].Int(), height = map["height"].Int();
  if (width < 1 || width > 100000) map["width"].Fail("expected 1 to 100000 px");
  if (height < 1 || height > 100000) map["height"].Fail("expected 1 to 100000 px");
  return ReadParameters(map, static_cast<int>(width), static_cast<int>(height));
}

}  // namespace avs::calib
