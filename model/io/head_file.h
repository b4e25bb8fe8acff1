#pragma once
// Head files (YAML, written by a person): see docs/head-files.md for every field, and
// datasets/heads/triclops.yaml for a worked example. Units are declared in the file
// (units: {length: in, angle: deg}) and converted to mm and rad here, once.
#include <optional>
#include <string>

#include "model/head.h"
#include "model/io/yaml_node.h"
#include "model/sweep_domain.h"

namespace avs::io {

// An as-built head (written by `avs identify`): the nominal head plus identified link errors and
// mounts, with their standard deviations and covariance. See docs/identification.md.
// A combination Σ coefficient·x of link errors that the data measure although its terms are not
// measured one by one (calib/identifiability.h EstimableCombination).
struct LinkCombination {
  std::vector<std::pair<int, double>> terms;  // link-error index, coefficient (internal units)
  double value = 0, sigma = 0;                // internal units of the first term
};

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
  std::string source;                 // what produced it (dataset, date)
};

struct HeadFile {
  std::string path;
  Head head;                           // the nominal head
  FileUnits units;
  std::optional<SweepDomain> study;    // the file's default design study, if it has one
  std::optional<AsBuiltBlock> as_built;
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

// A string as a double-quoted YAML scalar (quotes and backslashes escaped).
std::string YamlQuote(const std::string& s);

}  // namespace avs::io
