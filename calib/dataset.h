#pragma once
// Capture datasets: a folder holding manifest.yaml, the head and target files it names, and the
// images (docs/dataset-format.md). Internal units after loading: mm, rad, px.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <map>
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
  // As-built mount of every head camera: link_from_camera; for a camera on the base (static),
  // base_from_camera.
  std::vector<Eigen::Isometry3d> link_from_camera;
  // Per target (Dataset::targets order), by the placement the dataset's head file gives it (its
  // targets: list; without one every target is static, model/head.h TargetMount):
  //   static       base_from_targets[t] is its pose;
  //   on a link    link_from_targets[t] is its true mount (the target frame in the link frame);
  //   moving       moving_poses[frame] holds its base_from_target in every frame.
  // The entries a placement does not use are the identity.
  std::vector<Eigen::Isometry3d> base_from_targets;
  std::vector<Eigen::Isometry3d> link_from_targets;
  std::vector<std::map<int, Eigen::Isometry3d>> moving_poses;  // per frame: target index → base_from_target
  std::vector<Eigen::VectorXd> true_joints;       // per frame: joints before encoder noise
  double pixel_noise_sigma = 0;                   // grey levels (of 255), σ of the sensor noise
  double encoder_noise_sigma = 0;                 // rad, σ of the joint readings' noise
  // [frame][camera]: every corner whose true pixel lies inside the image (0 <= u <= w-1,
  // 0 <= v <= h-1) and in front of the camera. Empty, and corners_read false, when the dataset
  // was loaded with TrueCornerLoad::kSkip.
  std::vector<std::vector<std::vector<TrueCorner>>> corners;
  bool corners_read = true;
};

// Where each target of a capture hangs: THE rule of LoadDataset, FormatManifest, avs simulate and
// avs identify. The head file's targets: list, one entry per target in the capture's target order;
// without one, every target static, each named after its file's stem (target_paths, the capture's
// order; "target<i>" where a stem is empty or repeats), one target alone "target" (the labels
// target.tx of the arrangement before issue 13). The number must match:
// TargetCountMismatch says why not, for the caller to name its file and line.
std::vector<TargetMount> DatasetTargetPlacements(const Head& head, const std::vector<std::string>& target_paths);
// Empty when the head file's targets: list (if any) has one entry per target of a capture of
// num_targets; otherwise the reason: "<capture> shows N target(s), the head file <head_path>
// declares M (...)", capture naming what lists the targets ("the dataset", "this file").
std::string TargetCountMismatch(const Head& head, const std::string& head_path, int num_targets,
                                const std::string& capture);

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

// The true base_from_target of target t in frame f (static: its pose; on a link: through the true
// joints and link errors, model/kinematics.h; moving: that frame's pose). What the true corners of
// the ground truth are projections of (docs/dataset-format.md).
Eigen::Isometry3d TrueBaseFromTarget(const Dataset& d, int frame, int target);

// What LoadDataset reads of a synthetic dataset's ground truth: all of it, or all but the true
// corners, which are most of a synthetic manifest and which identification and evaluation do not
// use (they compare link errors and mounts); skipped, they are neither parsed nor checked.
enum class TrueCornerLoad { kRead, kSkip };

// path: a dataset folder (holding manifest.yaml) or a manifest file. Throws io::InputError
// (file, line, field; the frame id where a frame is at fault) for every mistake in the manifest
// or the files it names, io::IoError when a file cannot be read. Images are not read here.
Dataset LoadDataset(const std::string& path, TrueCornerLoad true_corners = TrueCornerLoad::kRead);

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
