#pragma once
// Simulated pose measurements for the tests of issue 13: a device (tracker) standing in the world
// measures a tool on a link of a head whose links carry known errors. The measured pose is the
// exact perturbed kinematics at the true joints (readings + Gaussian encoder noise), with the true
// device and tool poses, disturbed by Gaussian noise of the stated σ: position per axis, rotation
// as R·Exp(η), η per axis. Ground truth is kept.
#include <random>

#include "calib/pose_measurements.h"
#include "model/head.h"

namespace avs::testing {

// datasets/positioner-poses/head.yaml: a two-axis positioner (azimuth, elevation) with skewed,
// non-intersecting axes (α = 88°, an axis offset of 6 mm), a tool arm of 180 mm on the elevation
// link, and a static camera on the base 1.2 m ahead (unused by the pose tests).
Head TwoAxisPositioner();

struct PoseSimulationOptions {
  int frames = 30;
  double sigma_position = 0.02;         // mm, stated and simulated
  double sigma_angle = 1e-4;            // rad, stated and simulated
  double encoder_noise_angle = 3.5e-4;  // rad, σ of a revolute joint reading
  double encoder_noise_length = 0.02;   // mm
  double link_angle_error = 0.002;      // rad, σ of the true dθ, dα
  double link_length_error = 0.3;       // mm, σ of the true dd, dr
  uint64_t seed = 1;
};

struct PoseSimulation {
  Eigen::VectorXd link_errors;                       // truth (rad, mm)
  Eigen::Isometry3d base_from_device = Eigen::Isometry3d::Identity();  // truth
  Eigen::Isometry3d link_from_tool = Eigen::Isometry3d::Identity();    // truth
  std::vector<Eigen::VectorXd> true_joints;
  PoseMeasurementSet set;  // readings, noisy poses; start poses: the nominal tool, no device pose
};

// The device on the base at `base_from_device`, the tool on `tool_link` at `link_from_tool`
// (nominal; the truth is it moved by 1 mm and 0.5° at random), joints uniform over the ranges.
PoseSimulation SimulatePoses(const Head& head, int tool_link, const Eigen::Isometry3d& base_from_device,
                             const Eigen::Isometry3d& link_from_tool, const PoseSimulationOptions& options);

// The measurements alone, at given frames (e.g. those of a corner capture, to mix both): per
// frame its id, true joints and readings; the device "tracker" on the base at base_from_device
// (true, no start pose given), the tool "nest" on tool_link at true_link_from_tool (truth) with
// nominal_link_from_tool as its start pose. Noise: options' σ_position, σ_angle.
PoseMeasurementSet MeasurePoses(const Head& head, const Eigen::VectorXd& link_errors,
                                const std::vector<std::string>& ids, const std::vector<Eigen::VectorXd>& true_joints,
                                const std::vector<Eigen::VectorXd>& readings, int tool_link,
                                const Eigen::Isometry3d& base_from_device, const Eigen::Isometry3d& true_link_from_tool,
                                const Eigen::Isometry3d& nominal_link_from_tool, const PoseSimulationOptions& options,
                                std::mt19937_64* rng);

}  // namespace avs::testing
