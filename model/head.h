#pragma once
// The immutable description of a head: joints, DH links in a kinematic tree, and cameras.
//
// Nothing in model/ modifies a Head (Pinocchio's model/data split): algorithms read it and write
// into workspaces of their own. Internal units: mm and rad (model/units.h).
//
// Parameter vectors. A link-error vector (the paper's dθ, dd, dr, dα of every link) has
// 4·num_links() entries, link-major, in file order of the links:
//   [ dθ_0, dd_0, dr_0, dα_0,  dθ_1, dd_1, dr_1, dα_1, ... ]     (rad, mm, mm, rad)
// ErrorLabel(k) names entry k ("dtheta[2L]"). A joint vector has num_joints() entries in
// file order of the joints (rad for revolute, mm for prismatic joints).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/dh.h"

namespace avs {

enum class JointType { kRevolute, kPrismatic };

struct Joint {
  std::string name;
  JointType type = JointType::kRevolute;
  double lower = 0;  // limit, rad (revolute) or mm (prismatic)
  double upper = 0;  // limit, rad (revolute) or mm (prismatic); lower <= upper
};

struct Link {
  std::string name;
  int parent = -1;        // index of the parent link; -1: the base (world) frame
  int joint = -1;         // index of the joint that drives this link; -1: a fixed link
  DhParameters nominal;   // θ offset (rad), d (mm), r (mm), α (rad): eq. 1
};

struct Camera {
  std::string name;
  int link = -1;                       // the link the camera hangs from; -1: the base (a static
                                       // camera, empty chain: head file `link: base`)
  Eigen::Isometry3d link_from_camera;  // the fixed mount A_c of eq. 34-35 (base_from_camera when
                                       // static)
  double focal_length = 0;             // mm; image plane at z = f in front of the centre
};

// Where a calibration target is (issue 13). Identification reads it from the head file's
// `targets:` list (or from calib's CaptureData::targets).
enum class TargetPlacement {
  kStatic,  // fixed in the base (world) frame: one unknown pose for the whole capture
  kOnLink,  // carried by a link (eye-to-hand): an unknown mount on that link, like a camera's
  kFree,    // moved by hand between frames: one unknown pose per frame
};
const char* TargetPlacementName(TargetPlacement placement);

struct TargetMount {
  std::string name = "target";
  TargetPlacement placement = TargetPlacement::kStatic;
  int link = -1;                        // kOnLink: the carrying link (else -1)
  // kOnLink: the nominal mount (target frame in the link frame, mm); kStatic: an optional
  // nominal base_from_target (identification starts from solvePnP either way).
  Eigen::Isometry3d link_from_target = Eigen::Isometry3d::Identity();
};

// Thrown for a head that is inconsistent (programmer error or unchecked input). File loaders
// check everything first and report file, line and field instead.
class HeadError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class Head {
 public:
  // Links must be in topological order (every parent before its children); model/io sorts the
  // links of a file that way. Throws HeadError naming the offending entry.
  Head(std::string name, std::vector<Joint> joints, std::vector<Link> links,
       std::vector<Camera> cameras, std::vector<TargetMount> targets = {});

  const std::string& name() const { return name_; }
  const std::vector<Joint>& joints() const { return joints_; }
  const std::vector<Link>& links() const { return links_; }
  const std::vector<Camera>& cameras() const { return cameras_; }
  int num_joints() const { return static_cast<int>(joints_.size()); }
  int num_links() const { return static_cast<int>(links_.size()); }
  int num_cameras() const { return static_cast<int>(cameras_.size()); }
  int num_errors() const { return 4 * num_links(); }
  // Targets the head file declares (may be empty: identification then assumes one static target).
  const std::vector<TargetMount>& targets() const { return targets_; }

  // Links from the base to the camera's link, in order (the camera's serial chain; empty for a
  // camera on the base).
  const std::vector<int>& chain(int camera) const { return chains_[camera]; }
  // Links from the base to `link`, in order (empty for -1, the base).
  std::vector<int> ChainTo(int link) const;

  // Index by name; -1 when absent.
  int FindJoint(const std::string& name) const;
  int FindLink(const std::string& name) const;
  int FindCamera(const std::string& name) const;

  // "dtheta[2L]" for entry k of a link-error vector.
  std::string ErrorLabel(int k) const;

  // The DH parameters of link i at joint values q, with an optional link-error vector added
  // (the exact perturbed kinematics: DH with p + dp).
  DhParameters LinkParameters(int link, const Eigen::VectorXd& q,
                              const Eigen::VectorXd* errors = nullptr) const;

  // A joint vector with every joint at the middle of its range.
  Eigen::VectorXd MidJoints() const;

  // A new head whose nominal parameters are these plus the given link errors (an as-built
  // head made from nominal + identified errors). Mounts may be replaced too (empty: keep).
  Head WithErrors(const Eigen::VectorXd& errors,
                  const std::vector<Eigen::Isometry3d>& link_from_camera = {}) const;

  // cos and sin of link i's nominal α and θ offset, computed once (issue 15: sin/cos were 17 % of
  // the design sweep, and α never changes with the joints, nor θ on a fixed link). Forward
  // kinematics uses them wherever its angle is bit for bit the nominal one, so every result is
  // unchanged.
  const std::array<double, 2>& NominalAlphaCosSin(int link) const { return alpha_cos_sin_[link]; }
  const std::array<double, 2>& NominalThetaCosSin(int link) const { return theta_cos_sin_[link]; }

 private:
  std::string name_;
  std::vector<Joint> joints_;
  std::vector<Link> links_;
  std::vector<Camera> cameras_;
  std::vector<TargetMount> targets_;
  std::vector<std::vector<int>> chains_;
  std::vector<std::array<double, 2>> alpha_cos_sin_, theta_cos_sin_;  // per link
};

}  // namespace avs
