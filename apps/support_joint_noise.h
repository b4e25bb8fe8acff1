#pragma once
// Parsing of joint-reading noise flags, shared by the commands that model encoder noise
// (identify's --joint_noise, plan-capture's --encoder_noise): one parser, one set of messages.
#include <Eigen/Core>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

#include "apps/flags.h"
#include "model/head.h"
#include "model/io/parse_number.h"
#include "model/units.h"

namespace avs::app {

// `flag` is the flag's name with its dashes ("--joint_noise"). Text "0.01" (every joint) or
// "pan=0.01,tilt=0.02" (deg revolute, mm prismatic; a joint named twice is refused by
// ParseKeyValueFlag) to rad/mm per joint. Every joint needs a value.
inline Eigen::VectorXd ParseJointNoise(const std::string& text, const Head& head, const std::string& flag) {
  Eigen::VectorXd s = Eigen::VectorXd::Constant(head.num_joints(), NAN);
  auto number = [&](const std::string& v) {
    const std::optional<double> parsed = io::ParseDouble(v);  // the strict number parser
    const double x = parsed ? *parsed : NAN;
    if (!(x > 0) || !std::isfinite(x))
      throw std::runtime_error(flag + ": expected a positive number, got '" + v + "'");
    return x;
  };
  auto internal = [&](int j, double v) { return head.joints()[j].type == JointType::kRevolute ? DegToRad(v) : v; };
  if (text.find('=') == std::string::npos) {
    const double v = number(text);
    for (int j = 0; j < head.num_joints(); ++j) s[j] = internal(j, v);
    return s;
  }
  const std::string bare = flag.rfind("--", 0) == 0 ? flag.substr(2) : flag;
  for (const FlagItem& item : ParseKeyValueFlag(bare, text, "joint=value")) {
    const int j = head.FindJoint(item.key);
    if (j < 0) throw std::runtime_error(flag + ": the head has no joint '" + item.key + "'");
    s[j] = internal(j, number(item.value));
  }
  for (int j = 0; j < head.num_joints(); ++j)
    if (!std::isfinite(s[j])) throw std::runtime_error(flag + ": no value for joint '" + head.joints()[j].name + "'");
  return s;
}

}  // namespace avs::app
