#pragma once
// The joint domain a design study sweeps (paper Section 4, step 11; Fig. 4), and the image
// points it triangulates.
//
// An axis moves one or more joints together: joint_j = coefficient_j · value (TRICLOPS's
// vergence axis turns the left joint by −v and the right by +v, so v > 0 is inward). A grid
// visits every combination of axis values lower, lower + step, ..., upper (the upper end always
// included); a path moves every axis simultaneously from lower to upper in `path_steps` steps
// (one reading of Fig. 4). Joints no axis moves stay at `base_joints`.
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

struct SweepDomain {
  enum class Kind { kGrid, kPath };
  Kind kind = Kind::kGrid;
  std::vector<SweepAxis> axes;
  Eigen::VectorXd base_joints;                // every joint's value before the axes act
  int path_steps = 100;                       // for kPath: number of configurations
  std::vector<Eigen::Vector2d> image_points;  // (u, v) on the image plane, mm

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
