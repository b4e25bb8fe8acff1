#pragma once
// The joint domain a design study sweeps (paper Section 4, step 11; Fig. 4), and the points it
// triangulates at every configuration.
//
// An axis moves one or more joints together: joint_j = coefficient_j · value (TRICLOPS's
// vergence axis turns the left joint by −v and the right by +v, so v > 0 is inward). A grid
// visits every combination of axis values lower, lower + step, ..., upper (the upper end always
// included); a path moves every axis simultaneously from lower to upper in `path_steps` steps
// (one reading of Fig. 4). Joints no axis moves stay at `base_joints`.
//
// Study points (one kind per study):
//   image      the paper's mode: the same image point (u, v) in every camera, triangulated with
//              the nominal poses (eq. 36). It never triangulates on a rig with parallel optical
//              axes (the rays are parallel), and (0, 0) is the point both cameras fixate.
//   workspace  fixed 3-D points in the base frame (a workspace volume or a list).
//   gaze       points at the given distances along the cyclopean ray: from the mean of the camera
//              centres along the mean of their optical axes, at each configuration.
// Task-space points (workspace, gaze) are projected into every camera at every configuration
// (pinhole of eq. 21); a camera must see the point in front of it and, when the study states a
// field of view, within its half-angles; the projections are then triangulated by the same
// eq. 36 as the paper's points, so P^N is the point itself and E = P − P^N is what the head's
// errors do to it.
#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

namespace avs {

struct SweepAxis {
  std::string name;
  std::vector<std::pair<int, double>> joints;  // (joint index, coefficient)
  double lower = 0, upper = 0;                 // axis value range (rad or mm)
  double step = 0;                             // grid step (> 0)
  bool angular = true;                         // revolute joints (values in rad)
};

enum class StudyPointKind { kImage, kWorkspace, kGaze };
// How a study states an error |E| (mm): relative to the range |P^N| (the paper's |E|/|P^N|),
// absolute (mm, shown in the head's length unit), or relative to a stated working distance
// (|E|/D: one scale for every point, meaningful when |P^N| spans orders of magnitude).
enum class ErrorMetric { kRelative, kAbsolute, kWorkingDistance };
const char* ErrorMetricName(ErrorMetric m);  // "relative", "absolute", "working-distance"
const char* StudyPointKindName(StudyPointKind k);  // "image", "workspace", "gaze"

struct SweepDomain {
  enum class Kind { kGrid, kPath };
  Kind kind = Kind::kGrid;
  std::vector<SweepAxis> axes;
  Eigen::VectorXd base_joints;                // every joint's value before the axes act
  int path_steps = 100;                       // for kPath: number of configurations
  StudyPointKind point_kind = StudyPointKind::kImage;
  std::vector<Eigen::Vector2d> image_points;      // kImage: (u, v) on the image plane, mm
  std::vector<Eigen::Vector3d> workspace_points;  // kWorkspace: base frame, mm
  std::vector<double> gaze_distances;             // kGaze: mm from the cyclopean centre
  // Field of view of every camera, half-angles about its optical axis in x and y (rad);
  // 0: not stated (only points behind a camera are left out). Task-space points only.
  double half_angle_x = 0, half_angle_y = 0;
  // Depth range: only points with min_range <= |P^N| <= max_range (mm, from the base-frame
  // origin) are evaluated; the others are counted as out of the depth range.
  double min_range = 0, max_range = 0;  // max_range 0: no upper limit
  ErrorMetric metric = ErrorMetric::kRelative;
  double working_distance = 0;  // mm, for kWorkingDistance

  // Number of study points per configuration.
  size_t NumPoints() const;

  // Values of one axis on the grid.
  static std::vector<double> AxisValues(const SweepAxis& axis);
  // Number of joint configurations (image points not counted).
  size_t NumConfigurations() const;
  // Every axis's grid values, computed once for repeated Configuration calls.
  std::vector<std::vector<double>> Grid() const;
  // Axis values and joint vector of configuration i (writes into the given vectors, which keep
  // their storage: no allocation in a sweep's inner loop). `grid` from Grid().
  void Configuration(size_t i, const std::vector<std::vector<double>>& grid,
                     Eigen::VectorXd* axis_values, Eigen::VectorXd* joints) const;
  void Configuration(size_t i, Eigen::VectorXd* axis_values, Eigen::VectorXd* joints) const {
    Configuration(i, Grid(), axis_values, joints);
  }
};

}  // namespace avs
