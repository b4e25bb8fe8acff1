#pragma once
// Camera calibration files people already have, in and out (docs/formats.md, "Camera files"):
//   OpenCV FileStorage YAML or XML  camera_matrix, distortion_coefficients (+ image_width/height)
//   ROS camera_info YAML            camera_calibration_parsers' format, distortion_model plumb_bob
//   Kalibr camchain YAML            camN: camera_model pinhole, distortion_model radtan, T_cn_cnm1
// All carry avs's model (calib/camera_model.h: pinhole + k1 k2 p1 p2 k3, px, OpenCV's pixel
// convention, which ROS and Kalibr share). Any other model (equidistant, fisheye, double sphere,
// omni, rational polynomial with non-zero k4..k6) is an error naming the model. Writers print 17
// significant digits, so a file read back gives the same numbers bit for bit.
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "calib/camera_model.h"

namespace avs::io {
class YamlNode;
}

namespace avs::calib {

enum class CameraFileFormat { kOpenCv, kOpenCvXml, kRosCameraInfo, kKalibr };
// "opencv", "opencv-xml", "ros", "kalibr" (nullopt for anything else).
std::optional<CameraFileFormat> ParseCameraFileFormat(const std::string& name);
const char* CameraFileFormatName(CameraFileFormat f);

struct CameraFileEntry {
  std::string name;              // camera_name (ROS), cam0.. (Kalibr), camera_name or file stem (OpenCV)
  CameraIntrinsics intrinsics;   // width/height 0 when the file does not say (OpenCV without image_width)
  // Kalibr's T_cn_cnm1 (this camera from the previous one) and the same in OpenCV files avs wrote
  // (R, T): x_this = R·x_previous + T, mm. Absent for the first camera.
  std::optional<Eigen::Isometry3d> this_from_previous;
};

// Reads every camera of a file, recognising the format from its contents (OpenCV's %YAML:1.0
// header or XML root, ROS's camera_matrix.data, Kalibr's camN maps). Throws io::InputError
// naming the file, the line (YAML) and the field, IoError when unreadable.
std::vector<CameraFileEntry> LoadCameraFile(const std::string& path);
// One camera: `camera` names it in a Kalibr chain ("cam1"), or is empty for a single-camera file.
CameraFileEntry LoadCameraFileEntry(const std::string& path, const std::string& camera);

// A manifest's `intrinsics: {file: PATH, camera: cam1}` (camera only for a Kalibr chain; PATH
// already resolved against the manifest's folder): the file's intrinsics, whose image size (when
// the file gives one) must be the manifest's width × height.
CameraIntrinsics ReadIntrinsicsFile(const io::YamlNode& map, const std::string& path, int width, int height);

// Writers. OpenCV and ROS files hold one camera (an OpenCV file may also carry R, T of
// this_from_previous); a Kalibr camchain holds them all, in order. Kalibr's radtan has no k3: a
// camera with k3 ≠ 0 is an error for it (std::invalid_argument), never silently dropped.
std::string FormatCameraFile(CameraFileFormat format, const std::vector<CameraFileEntry>& cameras);

}  // namespace avs::calib
