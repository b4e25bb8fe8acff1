#include "apps/support_joints.h"

#include <set>
#include <sstream>
#include <stdexcept>

#include "model/io/parse_number.h"

DEFINE_string(joints, "",
              "kinematics, export cameras: joint values name=value,... in the head file's units (unlisted joints: mid-range); "
              "dataset import: the joint log (CSV, YAML or JSON)");

namespace avs::app {

Eigen::VectorXd ParseJointsFlag(const io::HeadFile& hf) {
  Eigen::VectorXd q = hf.head.MidJoints();
  std::stringstream ss(FLAGS_joints);
  std::set<int> given;  // a joint named twice is an error, not "the last one wins"
  for (std::string item; std::getline(ss, item, ',');) {
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    if (eq == std::string::npos) throw std::runtime_error("--joints: expected name=value, got '" + item + "'");
    const std::string name = item.substr(0, eq), value = item.substr(eq + 1);
    const int j = hf.head.FindJoint(name);
    if (j >= 0 && given.count(j)) throw std::runtime_error("--joints: joint '" + name + "' is given twice");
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
    given.insert(j);
  }
  return q;
}

}  // namespace avs::app
