#pragma once
// Capture datasets: a folder holding manifest.yaml, the head and target files it names, and the
// images (docs/dataset-format.md). Internal units after loading: mm, rad, px.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "calib/camera_model.h"
#include "calib/target.h"
#include "model/io/head_file.h"
#include "model/io/parse_number.h"

namespace avs::calib {

inline constexpr const char* kManifestName = "manifest.yaml";
inline constexpr const char* kManifestFormat = "avs-dataset-1";

struct Frame {
  std::string id;                   // unique within the dataset
  Eigen::VectorXd joints;           // joint readings, internal units, head joint order
  std::vector<std::string> images;  // per head camera, relative to Dataset::dir
};

// The true pixel of one feature corner (synthetic datasets).
struct TrueCorner {
  int target = 0;        // index into Dataset::targets
  int tag_id = 0;        // feature id (calib/target.h)
  int corner = 0;        // 0..3 for an AprilTag (calib/target.h order), 0 otherwise
  Eigen::Vector2d pixel; // px, OpenCV convention
};

struct GroundTruth {
  Eigen::VectorXd link_errors;                    // as-built link errors (model/head.h order)
  std::vector<Eigen::Isometry3d> link_from_camera;  // as-built mount of every head camera
  std::vector<Eigen::Isometry3d> base_from_targets;  // per target (Dataset::targets order)
  std::vector<Eigen::VectorXd> true_joints;       // per frame: joints before encoder noise
  double pixel_noise_sigma = 0;                   // grey levels (of 255), σ of the sensor noise
  double encoder_noise_sigma = 0;                 // rad, σ of the joint readings' noise
  // [frame][camera]: every corner whose true pixel lies inside the image (0 <= u <= w-1,
  // 0 <= v <= h-1) and in front of the camera.
  std::vector<std::vector<std::vector<TrueCorner>>> corners;
};

struct Dataset {
  explicit Dataset(io::HeadFile head_file) : head(std::move(head_file)) {}
  std::string manifest_path;  // the manifest file
  std::string dir;            // its folder; image paths are relative to it
  std::string description;
  io::HeadFile head;
  // The targets the images show (manifest `target: file` or `targets: [a, b]`), no two of which
  // a detector could confuse (calib/target.h TargetConflict). Observations name them by index.
  std::vector<Target> targets;
  std::vector<std::array<int, 2>> image_size;           // per head camera: width, height (px)
  std::vector<std::optional<CameraIntrinsics>> intrinsics;  // per head camera, where known
  std::vector<Frame> frames;
  std::optional<GroundTruth> truth;

  const Head& model() const { return head.head; }
  std::string ImagePath(int frame, int camera) const;  // dir + "/" + images[camera]
};

// path: a dataset folder (holding manifest.yaml) or a manifest file. Throws io::InputError
// (file, line, field; the frame id where a frame is at fault) for every mistake in the manifest
// or the files it names, io::IoError when a file cannot be read. Images are not read here.
Dataset LoadDataset(const std::string& path);

// The manifest text of a dataset (head and targets are referred to by the relative paths given,
// one per target; one target is written `target: path` as before). Numbers round-trip exactly.
std::string FormatManifest(const Dataset& d, const std::string& head_path, const std::vector<std::string>& target_paths,
                           const std::string& header_comment);
inline std::string FormatManifest(const Dataset& d, const std::string& head_path, const std::string& target_path,
                                  const std::string& header_comment) {
  return FormatManifest(d, head_path, std::vector<std::string>{target_path}, header_comment);
}

// Shortest text that reads back as exactly v (the one number format: model/io/parse_number.h).
using io::ExactNumber;

}  // namespace avs::calib
