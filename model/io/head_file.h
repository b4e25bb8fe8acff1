#pragma once
// Head files (YAML, written by a person): see docs/head-files.md for every field, and
// datasets/heads/triclops.yaml for a worked example. Units are declared in the file
// (units: {length: in, angle: deg}) and converted to mm and rad here, once.
#include <array>
#include <cmath>
#include <optional>
#include <string>

#include "model/head.h"
#include "model/io/yaml_node.h"
#include "model/sweep_domain.h"

namespace avs::io {

// The identified target pose of an as-built block: base_from_target = D(δ)·T₀ (calib/identify_cost.h),
// σ of the 6 correction parameters δ = (tx, ty, tz mm; rx, ry, rz rad, angle-axis, base frame) at
// the solution; NaN where the data could not determine one.
struct AsBuiltTarget {
  Eigen::Isometry3d base_from_target = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, 6, 1> sigma = Eigen::Matrix<double, 6, 1>::Constant(std::nan(""));
};

// The identified pose of every target with a pose of its own in the identification
// (calib/identify.h; a target moved by hand has one per frame and is not recorded): a static
// target's base_from_target, σ of its correction D(δ) left-multiplied (base frame), or a carried
// target's link_from_target, σ of D(δ) right-multiplied (target frame). δ = (tx, ty, tz mm;
// rx, ry, rz rad); NaN where the data could not determine one.
struct AsBuiltTargetPose {
  std::string name;
  int link = -1;  // -1: static (pose = base_from_target); else the carrying link (pose = link_from_target)
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, 6, 1> sigma = Eigen::Matrix<double, 6, 1>::Constant(std::nan(""));
};

// One camera's intrinsics as an identification used them. Plain arrays: model/io does not know
// calib's CameraIntrinsics; the order is its ToArray order, OpenCV's
// [fx, fy, cx, cy, k1, k2, p1, p2, k3] (px, px, px, px, unitless...).
inline constexpr int kAsBuiltIntrinsicsSize = 9;
const char* AsBuiltIntrinsicsName(int i);  // "fx", ..., "k3"
struct AsBuiltIntrinsics {
  bool estimated = false;   // false: held at the dataset's values (no σ)
  int width = 0, height = 0;  // px
  std::array<double, kAsBuiltIntrinsicsSize> values{};
  std::array<double, kAsBuiltIntrinsicsSize> sigma{};  // NaN where not estimated or not determined
  AsBuiltIntrinsics() { sigma.fill(std::nan("")); }
};

// A combination Σ coefficient·x of link errors that the data measure although its terms are not
// measured one by one (calib/identifiability.h EstimableCombination).
struct LinkCombination {
  std::vector<std::pair<int, double>> terms;  // link-error index, coefficient (internal units)
  double value = 0, sigma = 0;                // internal units of the first term
};

// An as-built head (written by `avs identify`): the nominal head plus identified link errors and
// mounts, with their standard deviations and covariance, and the target pose and intrinsics the
// identification found. See docs/identification.md and docs/validation.md.
struct AsBuiltBlock {
  Eigen::VectorXd link_errors;        // link-error vector (rad, mm), model/head.h order
  Eigen::VectorXd link_error_sigma;   // σ of each; NaN where the data could not measure it
  std::vector<bool> determined;       // per link error: measured on its own (estimable)
  std::vector<std::string> weak;      // per link error not measured: what it trades with and
                                      // what measurement would close it ("" otherwise)
  Eigen::MatrixXd covariance;         // of the link errors, optionally then the mounts (6 per camera); empty: none
                                      // (zero rows and columns for link errors not measured)
  std::vector<LinkCombination> combinations;
  // Joint covariance of the measured link errors (ascending index) then the combinations, rad/mm.
  Eigen::MatrixXd estimable_covariance;
  bool noise_trusted = true;          // false: the σ cannot be trusted, `avs check` gives no PASS/FAIL
  std::string noise;                  // where the σ come from (one line)
  std::vector<Eigen::Isometry3d> mounts;  // identified link_from_camera per camera (empty: nominal)
  std::optional<AsBuiltTarget> target;    // the first target's pose when it is static (absent in older files)
  // Every static or carried target (as_built.targets; empty in older files, and where one static
  // board is all there is: `target` holds it then, calib/as_built_io.h).
  std::vector<AsBuiltTargetPose> targets;
  std::vector<AsBuiltIntrinsics> intrinsics;  // per head camera (empty: not recorded)
  std::string source;                 // what produced it (dataset, date)
};

struct HeadFile {
  std::string path;
  Head head;                           // the nominal head
  FileUnits units;
  std::optional<SweepDomain> study;    // the file's default design study, if it has one
  std::optional<AsBuiltBlock> as_built;

  // The head every command uses (docs/validation.md, "the head-file rule"): a file with an
  // as_built block means the as-built head, nominal + identified link errors + identified mounts;
  // a file without one, the nominal head. Undetermined errors sit at the value they were held at.
  Head ModelForUse() const;
  // One line for the terminal: which of the two ModelForUse returned, and from where.
  std::string ModelDescription() const;
};

// Throws InputError (file, line, field) for every mistake, IoError when unreadable.
HeadFile LoadHeadFile(const std::string& path);
HeadFile ParseHeadFile(const YamlNode& root);

// Reads a study block (also used for --study overrides) against a head.
SweepDomain ReadStudy(const YamlNode& study, const Head& head, const FileUnits& units);

// A rotation written as {matrix: [[...],[...],[...]]}, {rpy: [roll, pitch, yaw]} (about the
// fixed x, y, z axes, angle unit) or {axis_angle: [x, y, z, angle]}.
Eigen::Matrix3d ReadRotation(const YamlNode& node, const FileUnits& units);
Eigen::Vector3d ReadVector3(const YamlNode& node, double scale);
// A pose written as {rotation: {...as ReadRotation...}, translation: [x, y, z]} (length unit).
Eigen::Isometry3d ReadPose(const YamlNode& node, const FileUnits& units);

// The one YAML quoting helper: a string as a double-quoted YAML scalar that reads back as itself
// (quotes, backslashes and control characters escaped).
std::string YamlQuote(const std::string& s);

}  // namespace avs::io
