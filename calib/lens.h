#pragma once
// What rendering and file loading need beyond calib/camera_model.h (the projection itself):
// the inverse of the lens distortion, the distortion's 2×2 Jacobian, parameter names for files,
// and reading and validation of intrinsics a person wrote.
#include <Eigen/Core>
#include <string>

#include "calib/camera_model.h"

namespace avs::io {
class YamlNode;
}

namespace avs::calib {

// "fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3": the keys of an intrinsics map in
// manifests and simulation files, in the order of calib/camera_model.h.
const char* IntrinsicsParameterName(int i);

// ∂pixel/∂(x, y) at the normalised image point (x, y) = (X/Z, Y/Z).
Eigen::Matrix2d DistortJacobian(const CameraIntrinsics& k, double x, double y);

// The inverse of the distortion: the normalised point (x, y) whose pixel is `pixel`, by Newton's
// method to 1e-12 px. False when it does not converge (far outside the image, where the
// polynomial folds over).
bool Undistort(const CameraIntrinsics& k, const Eigen::Vector2d& pixel, Eigen::Vector2d* normalized);

// Checks image size and focal lengths; "" when valid, else the reason.
std::string ValidateIntrinsics(const CameraIntrinsics& k);

// The one reader of an intrinsics map {fx, fy, cx, cy, k1, k2, p1, p2, k3} (px; k, p unitless),
// for an image of width × height px: every key required, no other key, the result validated;
// errors are InputErrors at the map's file and line.
CameraIntrinsics ReadIntrinsics(const io::YamlNode& map, int width, int height);
// The same map with the image size inside it: {width, height, fx, ..., k3}.
CameraIntrinsics ReadIntrinsicsWithSize(const io::YamlNode& map);

}  // namespace avs::calib
