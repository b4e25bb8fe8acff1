#pragma once
// Simulated captures of any head for the identification tests of issue 9: a planar board of
// tags placed where the cameras look, frames at joint values drawn uniformly over the joint
// ranges and kept when every camera sees enough whole tags, corners projected exactly through
// the perturbed kinematics (ForwardKinematics with link errors, the true mounts, the true target
// pose, calib/camera_model.h's Project) and disturbed by Gaussian pixel noise. The joint readings
// written to CaptureData are the true joints plus Gaussian encoder noise: one frame's corners then
// share an error, which is what makes them dependent. No images. Ground truth is kept.
//
// Unlike identify_synthetic.h (TRICLOPS-like heads whose base x looks ahead), nothing here
// assumes a head shape: the board faces the cameras' mean viewing direction at the middle joints.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "calib/observation.h"
#include "model/head.h"

namespace avs::testing {

struct RandomCaptureOptions {
  int frames = 24;
  int held_out_frames = 0;              // extra frames, returned apart
  int tag_rows = 3, tag_cols = 4;
  double parallel_distance = 1000;      // mm: board distance when the optical axes are parallel
  double tag_size_fraction = 0.045;     // tag side per mm of target distance (45 mm at 1 m)
  double pixel_noise = 0.3;             // px, σ per axis
  double encoder_noise_angle = 3.5e-4;  // rad, σ of a revolute joint reading (0.02°)
  double encoder_noise_length = 0.02;   // mm, σ of a prismatic joint reading
  double mount_translation_error = 1.0; // mm, true mount = nominal · D(δ), uniform in ±these
  double mount_rotation_error = 0.0087; // rad (0.5°)
  double intrinsics_start_error = 0;    // relative error of the start fx, fy (cx, cy: ×100 px)
  double outlier_fraction = 0;          // corners moved by 5-20 px
  int min_tags_per_view = 4;            // whole tags every camera must see in a frame
  uint64_t seed = 1;
};

struct BoardTag {
  int id = 0;
  std::array<Eigen::Vector3d, 4> corners;  // mm, target frame
};

struct RandomCapture {
  // Truth.
  Eigen::VectorXd link_errors;                      // rad, mm (model/head.h order)
  std::vector<Eigen::Isometry3d> link_from_camera;  // true mounts
  Eigen::Isometry3d base_from_target = Eigen::Isometry3d::Identity();
  std::vector<CameraIntrinsics> intrinsics;         // true intrinsics per camera
  std::vector<Eigen::VectorXd> true_joints;         // per frame of `data`
  std::vector<Eigen::VectorXd> held_out_true_joints;
  std::vector<BoardTag> board;
  // What an identification reads: encoder readings, noisy pixels, start intrinsics.
  CaptureData data;
  CaptureData held_out;
  std::vector<bool> outlier;                        // per observation of data
  int attempts = 0;                                 // joint draws tried
};

// The σ of each joint reading the capture used (rad or mm by joint type).
Eigen::VectorXd EncoderSigma(const Head& head, const RandomCaptureOptions& options);

// Intrinsics of a 640×480 camera with a moderate lens (fx = fy = 800 px).
CameraIntrinsics RandomCaptureIntrinsics();

// The exact pixel of a target point: camera pose in the base from the perturbed link frames and
// the camera's mount, then Project. False when the point is less than 1 mm in front of the camera.
bool ExactPixel(const Eigen::Isometry3d& base_from_link, const Eigen::Isometry3d& link_from_camera,
                const Eigen::Isometry3d& base_from_target, const CameraIntrinsics& intrinsics,
                const Eigen::Vector3d& target_point, Eigen::Vector2d* pixel);

// `head` is the nominal head (must outlive the result: CaptureData points to it); the truth is
// head + link_errors with mounts drawn around the nominal ones. Throws std::runtime_error when
// the cameras cannot be made to see the board.
RandomCapture MakeRandomCapture(const Head& head, const Eigen::VectorXd& link_errors,
                                const RandomCaptureOptions& options);

// An estimability oracle independent of calib/identifiability.cc: the central finite-difference
// Jacobian of the exact corners of a capture (ExactPixel at the true joints, truth as the
// linearisation point) with respect to
//   [ link errors (4 per link) | mounts (t; ω) right-multiplied, 6 per camera |
//     target (t; ω) left-multiplied, 6 | intrinsics, 9 per camera, only if `intrinsics` ],
// columns scaled to unit norm, and its SVD. A direction with s ≤ rank_tolerance·s_max moves no
// corner: the data cannot determine it, whatever the noise. A linear combination cᵀx of the
// parameters is estimable iff c is orthogonal to every such direction. Per-frame joint-reading
// unknowns are not columns: with the encoder prior they add no null direction.
struct EstimabilityOracle {
  int num_link_errors = 0, num_parameters = 0;
  Eigen::VectorXd column_norm;       // of the unscaled Jacobian: scaled y = column_norm ∘ x
  Eigen::VectorXd singular_values;   // scaled, descending
  Eigen::MatrixXd null_space;        // scaled, orthonormal columns
  double gap = 0;                    // smallest kept / largest null singular value
  std::vector<bool> error_estimable; // per link error, on its own

  // |component of c in the null space| / |c|, both in scaled units. c is over all parameters,
  // or over the link errors only (the rest taken as 0). 0: estimable; 1: wholly undetermined.
  double NullFraction(const Eigen::VectorXd& c) const;
  // cᵀ·P·dx with P the projection on the null space (scaled metric): how much of a parameter
  // difference dx (e.g. estimate − truth, oracle layout) that the data cannot see reaches cᵀx.
  // c and dx over all parameters, or c over the link errors only.
  double NullEffect(const Eigen::VectorXd& c, const Eigen::VectorXd& dx) const;
  // An orthonormal basis (columns, in unscaled link-error units) of every estimable
  // combination of link errors alone.
  Eigen::MatrixXd EstimableLinkCombinations() const;
};

EstimabilityOracle ComputeEstimabilityOracle(const Head& head, const RandomCapture& capture,
                                             bool intrinsics, double rank_tolerance = 1e-7);

}  // namespace avs::testing
