#include "apps/support_joints.h"

#include <stdexcept>

#include "apps/flags.h"
#include "model/io/parse_number.h"

DEFINE_string(joints, "",
              "kinematics, export cameras: joint values name=value,... in the head file's units (unlisted joints: mid-range); "
              "dataset import: the joint log (CSV, YAML or JSON)");

namespace avs::app {

Eigen::VectorXd ParseJointsFlag(const io::HeadFile& hf) {
  Eigen::VectorXd q = hf.head.MidJoints();
  for (const FlagItem& item : ParseKeyValueFlag("joints", FLAGS_joints, "name=value")) {
    const std::string &name = item.key, &value = item.value;
    const int j = hf.head.FindJoint(name);
    if (j < 0) {
      std::string known;
      for (const Joint& jt : hf.head.joints()) known += (known.empty() ? "" : ", ") + jt.name;
      throw std::runtime_error("--joints: the head has no joint '" + name + "' (joints: " + known + ")");
    }
    const auto parsed = io::ParseDouble(value);
    if (!parsed) throw std::runtime_error("--joints: " + name + ": expected a number, got '" + value + "'");
    double v = *parsed;
    const Joint& jt = hf.head.joints()[j];
    const bool ang = jt.type == JointType::kRevolute;
    v *= ang ? hf.units.angle.radians : hf.units.length.millimetres;
    if (v < jt.lower - 1e-12 || v > jt.upper + 1e-12)
      throw std::runtime_error("--joints: " + name + " = " + value + " is outside the joint's limits");
    q[j] = v;
  }
  return q;
}

}  // namespace avs::app
