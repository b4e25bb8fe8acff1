#pragma once
// Synthetic capture (`avs simulate`): an as-built head (nominal + link errors + mount offsets)
// looks at a target from joint configurations spread over the joint ranges, and each camera's
// image is rendered (calib/render.h). The result is a dataset folder (docs/dataset-format.md)
// with a ground-truth block. Deterministic for a given seed: same bytes on every run and
// thread count.
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "calib/camera_model.h"
#include "calib/dataset.h"
#include "calib/render.h"
#include "calib/target.h"
#include "model/budget.h"
#include "model/io/head_file.h"
#include "model/progress.h"

namespace avs::calib {

// When a camera counts a tag as seen (the one rule of `avs simulate`'s frame selection and of
// the capture planner, calib/capture_plan.h): all four corners at least 1 mm in front of the
// camera and 1 px inside the image, the tag's centre within [near_mm, far_mm] along the optical
// axis (the lens' focus range), its normal within max_tilt of the line of sight, and its
// shortest edge at least min_tag_px long.
struct VisibilityRule {
  double min_tag_px = 20;   // px
  double max_tilt = 1.047;  // rad
  double near_mm = 0, far_mm = 1e300;  // mm
};
// The ids of the tags `camera_from_target` (target frame → camera frame, mm) shows by the rule.
// For a chessboard or ChArUco board the "tags" are its inner corners, each judged by the square
// of one square_size centred on it (calib/target.h FeatureQuad).
std::vector<int> VisibleTags(const Target& target, const CameraIntrinsics& intrinsics,
                             const Eigen::Isometry3d& camera_from_target, const VisibilityRule& rule);

// A simulation configuration file (YAML; docs/capture.md, datasets/triclops-sim/simulation.yaml).
struct SimulationConfig {
  std::string path;
  std::string description;
  std::string head_path, target_path;  // as resolved (relative to the config's folder)
  std::optional<io::HeadFile> head;    // always set by LoadSimulationConfig
  Target target;
  // As-built errors: drawn uniformly within a tolerance plan's tolerances...
  std::string plan_path, plan_name;
  Eigen::VectorXd tolerances;          // per link error (rad, mm); empty when given explicitly
  // ... or given explicitly (a head file with an as_built block).
  std::optional<Eigen::VectorXd> link_errors;
  std::vector<Eigen::Isometry3d> mounts;  // explicit as-built mounts (empty: nominal + drawn offsets)
  double mount_rotation = 0;           // rad: half-width of the uniform mount rotation offset per axis
  double mount_translation = 0;        // mm: half-width of the uniform mount offset per axis
  Eigen::Isometry3d base_from_target = Eigen::Isometry3d::Identity();  // a static `target`
  // Where each dataset target hangs ([target, more_targets...] order): the head file's targets:
  // list (model/head.h TargetMount), else every target static. A static target's pose is
  // base_from_target (more_targets: its own); a target on a link gets the head's nominal mount
  // offset by up to target_mount_rotation / target_mount_translation per axis (uniform, drawn per
  // seed: as_built.target_mount_*); a target moved by hand a new pose per frame (moving_target).
  std::vector<TargetMount> placements;
  double target_mount_rotation = 0;     // rad
  double target_mount_translation = 0;  // mm
  // The poses a target moved by hand is drawn from (`moving_target:`), per frame candidate: its
  // centre on the ray through a pixel uniform within the central `centre_within` fraction of
  // camera `camera`'s image (width and height), at a depth uniform in [near_mm, far_mm] along
  // that camera's optical axis, facing the camera and then tilted by an angle uniform in
  // [0, max_tilt] about a uniformly drawn axis in the board plane and turned by a uniform
  // [-max_roll, max_roll] about its normal. The VisibilityRule then keeps the poses in view.
  struct MovingPoses {
    int camera = 0;
    double near_mm = 300, far_mm = 800;
    double max_tilt = 0.6, max_roll = 0.3;  // rad
    double centre_within = 0.5;
  };
  std::optional<MovingPoses> moving;
  std::vector<CameraIntrinsics> cameras;  // per head camera
  int frames = 45;
  // Explicit joint positions, one per frame (rad, mm; `joints:` in the file, in its units): when
  // given, no selection is made and the frames are these, in order (avs plan-capture writes them).
  std::vector<Eigen::VectorXd> joints;
  int candidates = 100000;             // joint configurations tried
  int min_tags = 24;                   // tags fully in view (and big enough) per camera
  double min_tag_px = 20;              // shortest edge of a counted tag, px
  double max_tilt = 1.047;             // rad: largest angle between a counted tag's normal and its line of sight
  double encoder_noise_sigma = 0;      // rad (revolute) — prismatic joints: mm
  RenderOptions render;
  // Further targets (`more_targets:` in the file, a list of {target: file, base_from_target:
  // pose}, the pose for a static one only); the dataset's targets are [target, more_targets...].
  // They are rendered and get true corners; frames are selected on `target` alone.
  struct MoreTarget {
    std::string path;
    Target target;
    Eigen::Isometry3d base_from_target = Eigen::Isometry3d::Identity();
  };
  std::vector<MoreTarget> more_targets;
  // Pose measurements beside the images (`pose_measurements:`; docs/pose-measurements.md): a
  // device standing in the world (a laser tracker on the base, at its true base_from_device)
  // measures a tool on a link (at its true link_from_tool) in every frame, at the frame's true
  // joints and with the true link errors, disturbed by Gaussian noise of the stated σ
  // (calib/pose_measurements.h DisturbPose). Written as poses.yaml beside the manifest with the
  // frames' ids and joint readings, so that `avs identify --dataset=DIR --poses=DIR/poses.yaml`
  // pairs each measurement with its frame's images. The file gives the tool's pose (the truth:
  // its start value, or held with known: true) and the device's only when it is known.
  struct PoseMeasurements {
    std::string device = "tracker", tool = "probe";
    Eigen::Isometry3d base_from_device = Eigen::Isometry3d::Identity();
    int tool_link = 0;
    Eigen::Isometry3d link_from_tool = Eigen::Isometry3d::Identity();
    bool device_known = false, tool_known = false;
    double sigma_position = 0, sigma_angle = 0;  // mm, rad; > 0
  };
  std::optional<PoseMeasurements> poses;
  std::string image_format = "png";    // png or jpg
  int jpeg_quality = 95;
};

// Throws io::InputError (file, line, field) for every mistake, io::IoError when unreadable.
SimulationConfig LoadSimulationConfig(const std::string& path);

// The work and memory of rendering a configuration (model/budget.h), for a check before it runs.
WorkEstimate EstimateSimulation(const SimulationConfig& c);

struct SimulationResult {
  Dataset dataset;
  int candidates_tried = 0, candidates_accepted = 0;
  std::vector<std::string> written;  // files written
};

// Every arrangement a head file can declare (docs/arrangements.md): cameras on links or on the base,
// targets static, carried by a link or moved by hand, a head with no joints (a camera or a rig:
// its target must move). Candidates are joint configurations uniform over the joint ranges and,
// for each target moved by hand, a pose drawn as MovingPoses says; a candidate is kept when every
// camera sees min_tags of `target` by the VisibilityRule; the kept ones are thinned to `frames` by
// farthest-point sampling over the joints (scaled by their ranges) and the moving poses' draws.
// The ground truth (calib/dataset.h GroundTruth) holds every unknown: link errors, camera mounts
// (a static camera's pose), static targets' poses, targets' mounts on links, and the pose of
// every moving target in every frame.
//
// Simulates and writes the dataset into out_dir (created if needed): manifest.yaml, copies of
// the head and target files (head.yaml, target.yaml, and target-2.yaml ... for more_targets,
// byte for byte, so the folder is self-contained), images/<frame>-<camera>.png, and poses.yaml
// when the configuration asks for pose measurements. Throws io::IoError when it cannot write, and
// std::runtime_error when too few configurations see the target.
SimulationResult Simulate(const SimulationConfig& config, uint64_t seed, const std::string& out_dir, int threads,
                          const ProgressFn& progress = {});

}  // namespace avs::calib
