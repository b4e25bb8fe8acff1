#pragma once
// Parsing of joint-reading noise flags, shared by the commands that model encoder noise.
#include <Eigen/Core>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "model/head.h"
#include "model/units.h"

namespace avs::app {

// A joint-reading sigma flag (--joint_noise of identify, --encoder_noise of plan-capture): "0.01"
// or "pan=0.01,tilt=0.02" (deg revolute, mm prismatic) to rad/mm per joint.
inline Eigen::VectorXd ParseJointNoise(const std::string& text, const Head& head, const std::string& flag) {
  Eigen::VectorXd s = Eigen::VectorXd::Constant(head.num_joints(), NAN);
  auto number = [&](const std::string& v) {
    size_t used = 0;
    double x = NAN;
    try { x = std::stod(v, &used); } catch (const std::exception&) { used = 0; }
    if (used != v.size() || !(x > 0) || !std::isfinite(x))
      throw std::runtime_error(flag + ": expected a positive number, got '" + v + "'");
    return x;
  };
  auto internal = [&](int j, double v) { return head.joints()[j].type == JointType::kRevolute ? DegToRad(v) : v; };
  if (text.find('=') == std::string::npos) {
    const double v = number(text);
    for (int j = 0; j < head.num_joints(); ++j) s[j] = internal(j, v);
    return s;
  }
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos) throw std::runtime_error(flag + ": expected joint=value, got '" + item + "'");
    const std::string name = item.substr(0, eq);
    const int j = head.FindJoint(name);
    if (j < 0) throw std::runtime_error(flag + ": the head has no joint '" + name + "'");
    s[j] = internal(j, number(item.substr(eq + 1)));
  }
  for (int j = 0; j < head.num_joints(); ++j)
    if (!std::isfinite(s[j])) throw std::runtime_error(flag + ": no value for joint '" + head.joints()[j].name + "'");
  return s;
}

}  // namespace avs::app
