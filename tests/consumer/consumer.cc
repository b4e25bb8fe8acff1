// Uses one function from each installed layer, with values that need no avs code to check.
#include <cmath>
#include <cstdio>

#include "calib/camera_model.h"
#include "model/dh.h"
#include "model/io/parse_number.h"
#ifdef AVS_CONSUMER_URDF
#include "urdf/urdf_head.h"
#endif

int main() {
  // A pure 90° rotation about z (θ = π/2, d = r = α = 0) maps x to y.
  const Eigen::Matrix4d a = avs::DhMatrix<double>(M_PI / 2, 0.0, 0.0, 0.0);
  const Eigen::Vector4d y = a * Eigen::Vector4d(1, 0, 0, 1);
  // A point on the optical axis projects to the principal point.
  avs::CameraIntrinsics c;
  c.fx = c.fy = 500, c.cx = 320, c.cy = 240;
  const Eigen::Vector2d uv = avs::Project(c, Eigen::Vector3d(0, 0, 1000));
  const auto parsed = avs::io::ParseDouble("2.5");
  const bool ok = std::abs(y.x()) < 1e-12 && std::abs(y.y() - 1) < 1e-12 &&
                  std::abs(uv.x() - 320) < 1e-12 && std::abs(uv.y() - 240) < 1e-12 &&
                  parsed && *parsed == 2.5;
  bool urdf_ok = true;
#ifdef AVS_CONSUMER_URDF
  // urdfdom through avs::urdf: a valid one-link robot parses, a malformed one is refused.
  try {
    avs::urdfio::CheckUrdfText("<robot name='r'><link name='base'/></robot>", "consumer");
  } catch (const std::exception&) {
    urdf_ok = false;
  }
  try {
    avs::urdfio::CheckUrdfText("<robot name='r'><joint name='j'/></robot>", "consumer");
    urdf_ok = false;
  } catch (const std::exception&) {
  }
  std::printf("avs consumer: urdf layer %s\n", urdf_ok ? "ok" : "WRONG");
#endif
  std::printf("avs consumer: %s\n", ok ? "ok" : "WRONG");
  return ok && urdf_ok ? 0 : 1;
}
