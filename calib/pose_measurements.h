#pragma once
// Pose measurements (issue 13): 6-DOF poses of a tool or target frame measured by a laser
// tracker, a motion-capture system or an external PnP, each at a frame with joint readings and a
// stated σ. The file format is documented in docs/pose-measurements.md; in short:
//
//   units: {length: mm, angle: deg}          # mm | cm | m | um | in;  deg | rad | mrad | ...
//   head: head.yaml                          # optional: the head, for `avs identify --poses` alone
//   devices:                                 # what measures: where it hangs, start pose (optional)
//     tracker: {link: base, pose: {rotation: {rpy: [0, 0, 180]}, translation: [2500, 0, 900]}}
//   tools:                                   # what is measured: link it hangs from, start pose (optional)
//     nest: {link: tilt, pose: {rotation: {rpy: [0, 0, 0]}, translation: [0, 0, 120]}, known: true}
//   sigma: {position: 0.02, angle: 0.005}    # optional file-wide σ (length, angle units)
//   frames:                                  # or  frames_csv: poses.csv  (columns below)
//     - id: f000
//       joints: {pan: 10, tilt: -5}          # every head joint (angle unit / length unit)
//       device: tracker                      # optional when the file declares one device
//       tool: nest                           # optional when the file declares one tool
//       position: [2412.3, -20.5, 103.2]     # tool origin in the device frame (length unit)
//       quaternion: {w: 0.9998, x: 0.01, y: 0, z: 0.015}   # or rotation_vector: [rx, ry, rz] (angle unit)
//       sigma: {position: 0.03, angle: 0.01} # optional per frame, overrides the file's
//
// `link: base` hangs a device or tool from the base (world) frame. `known: true` (with a pose)
// says the pose is calibrated: the identification holds it instead of estimating it (a tracker
// registered to the base's reference nests; a probe whose offset on the flange was measured), which
// is what lets poses reach the errors an estimated pose would absorb. The measurement is
// device_from_tool: x_device = R·x_tool + p. A quaternion must be unit within kQuaternionNormTolerance
// (it is then normalised; beyond, refused: a norm further off is a typo, a column mix-up or a
// scaled export, not rounding); q and −q are the same rotation. σ is isotropic: one position σ
// (each axis) and one angle σ (each axis of the rotation vector), both > 0.
//
// The CSV rows (frames_csv, relative to the YAML file) take their units from the header:
//   id,device,tool,pan[deg],tilt[deg],px[mm],py[mm],pz[mm],qw,qx,qy,qz,sigma_position[mm],sigma_angle[deg]
// `id` first; device, tool, sigma_position and sigma_angle optional columns (with the same rules
// as the YAML keys); qw..qz or rx[u],ry[u],rz[u]; every other column a head joint name[unit].
// '#' lines and blank lines are skipped; quoted fields are refused.
//
// Every mistake is an io::InputError naming the file, the line and the field.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "calib/pose_cost.h"
#include "model/head.h"

namespace avs {

inline constexpr double kQuaternionNormTolerance = 1e-4;  // | |q| − 1 | accepted (then normalised)

// A device or a tool: the link it hangs from (−1: the base) and, when the file gives it, the
// start estimate of its pose in that link's (or the base) frame, mm.
struct PoseFrameMount {
  std::string name;
  int link = -1;
  std::optional<Eigen::Isometry3d> parent_from_frame;
  bool known = false;  // the pose is calibrated: held, not estimated (requires parent_from_frame)
  int line = 0;        // where it is declared
};

struct PoseMeasurement {
  std::string id;
  std::string file;  // where the row is (the YAML or the CSV file)
  int line = 0;
  Eigen::VectorXd joints;  // readings, head joint order, rad / mm
  int device = 0, tool = 0;  // indices into the set's devices / tools
  Eigen::Isometry3d device_from_tool = Eigen::Isometry3d::Identity();  // measured, mm
  double sigma_position = 0;  // mm, > 0
  double sigma_angle = 0;     // rad, > 0
};

struct PoseMeasurementSet {
  std::string path;                 // the YAML file
  std::string head_path;            // `head:` resolved against the file's folder; empty when absent
  std::vector<std::string> inputs;  // every file read (the YAML, the CSV)
  std::vector<PoseFrameMount> devices, tools;
  std::vector<PoseMeasurement> measurements;

  int num_measurements() const { return static_cast<int>(measurements.size()); }
};

// Reads a pose-measurement file against a head (joint and link names). Throws io::InputError
// (file, line, field) for every mistake, io::IoError when a file cannot be read.
PoseMeasurementSet LoadPoseMeasurements(const std::string& path, const Head& head);
// The `head:` of a pose file, resolved, without reading the rest (empty when absent).
std::string PoseFileHeadPath(const std::string& path);

// The set as a pose file (mm and rad, so numbers read back exactly; quaternions; σ per frame;
// start poses as axis-angle), e.g. for a simulated dataset. `head_path` is written when not empty.
std::string FormatPoseMeasurements(const PoseMeasurementSet& set, const Head& head, const std::string& head_path = "");

// A simulated measurement (avs simulate, the tests): the exact device_from_tool disturbed as the
// stated σ describe the noise, rotation R·Exp(σ_angle·eta) (eta in the tool frame), position
// p + σ_position·nu; eta and nu are standard normal draws, one per axis.
Eigen::Isometry3d DisturbPose(const Eigen::Isometry3d& exact, double sigma_position, double sigma_angle,
                              const Eigen::Vector3d& eta, const Eigen::Vector3d& nu);

// Start poses of every device and tool: those the file gives, and the others from the
// measurements through the nominal kinematics, P = chordal mean over the frames that tie it to a
// known pose (device from a known tool: base_from_device = base_from_tool(q)·T_m⁻¹; tool from a
// known device: base_from_tool = base_from_device(q)·T_m). Throws io::InputError naming a device
// or tool that no measurement ties to a known pose (the file must give at least one pose per
// connected group of devices and tools).
struct PoseStartPoses {
  std::vector<Eigen::Isometry3d> parent_from_device, parent_from_tool;
};
PoseStartPoses StartPoses(const Head& head, const PoseMeasurementSet& set);

// The residual data of measurement i around the given start poses (calib/pose_cost.h). A block of
// a device or tool on the base is left-multiplied, in the base frame (like identify's static
// target: a tracker standing in the world); on a link it is right-multiplied, in its own frame
// (like a camera mount or a target on a link).
PoseResidualData PoseResidualFor(const Head& head, const PoseMeasurementSet& set, const PoseStartPoses& start,
                                 int i);

}  // namespace avs
