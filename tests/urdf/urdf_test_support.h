#pragma once
// URDFs written for the tests, and their forward kinematics computed without avs's DH code:
// SpecFk composes the joints' origins and axes straight from the test's own description, and
// UrdfdomFk from urdfdom's parsed model (for files avs wrote). Lengths in mm at the output.
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace avs::testing {

struct SpecJoint {
  std::string name, type, parent, child;  // type: revolute, continuous, prismatic, fixed, floating, ...
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();  // m
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();  // rad
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double lower = -1, upper = 1;  // rad or m
  bool limits = true;
  std::string extra;  // more XML inside <joint>
};

inline std::string Num17(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
inline std::string V3(const Eigen::Vector3d& v) { return Num17(v.x()) + " " + Num17(v.y()) + " " + Num17(v.z()); }

inline std::string UrdfText(const std::string& robot, const std::vector<SpecJoint>& joints) {
  std::ostringstream s;
  s << "<?xml version=\"1.0\"?>\n<robot name=\"" << robot << "\">\n";
  std::vector<std::string> links;
  auto add = [&](const std::string& l) {
    for (const auto& x : links)
      if (x == l) return;
    links.push_back(l);
  };
  for (const SpecJoint& j : joints) add(j.parent), add(j.child);
  for (const auto& l : links) s << "  <link name=\"" << l << "\"/>\n";
  for (const SpecJoint& j : joints) {
    s << "  <joint name=\"" << j.name << "\" type=\"" << j.type << "\">\n"
      << "    <parent link=\"" << j.parent << "\"/>\n    <child link=\"" << j.child << "\"/>\n"
      << "    <origin xyz=\"" << V3(j.xyz) << "\" rpy=\"" << V3(j.rpy) << "\"/>\n";
    if (j.type != "fixed") s << "    <axis xyz=\"" << V3(j.axis) << "\"/>\n";
    if (j.type != "fixed" && j.limits)
      s << "    <limit lower=\"" << Num17(j.lower) << "\" upper=\"" << Num17(j.upper) << "\" effort=\"1\" velocity=\"1\"/>\n";
    s << j.extra << "  </joint>\n";
  }
  s << "</robot>\n";
  return s.str();
}

inline Eigen::Matrix3d Rpy(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

inline Eigen::Isometry3d Motion(const std::string& type, const Eigen::Vector3d& axis, double q) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  if (type == "prismatic") {
    m.translation() = 1000.0 * q * axis.normalized();
  } else if (type != "fixed") {
    m.linear() = Eigen::AngleAxisd(q, axis.normalized()).toRotationMatrix();
  }
  return m;
}

// base_from_frame (mm) at joint values q (rad, m), from the spec alone.
inline Eigen::Isometry3d SpecFk(const std::vector<SpecJoint>& joints, const std::string& base, const std::string& frame,
                                const std::map<std::string, double>& q) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  std::string at = frame;
  while (at != base) {
    const SpecJoint* j = nullptr;
    for (const auto& x : joints)
      if (x.child == at) j = &x;
    if (!j) throw std::runtime_error("SpecFk: no path");
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
    origin.linear() = Rpy(j->rpy);
    origin.translation() = 1000.0 * j->xyz;
    const auto it = q.find(j->name);
    t = origin * Motion(j->type, j->axis, it == q.end() ? 0.0 : it->second) * t;
    at = j->parent;
  }
  return t;
}

// The same from urdfdom's model of a file (e.g. one avs exported).
inline Eigen::Isometry3d UrdfdomFk(const ::urdf::ModelInterface& model, const std::string& base, const std::string& frame,
                                   const std::map<std::string, double>& q) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  std::string at = frame;
  while (at != base) {
    ::urdf::LinkConstSharedPtr link = model.getLink(at);
    if (!link || !link->parent_joint) throw std::runtime_error("UrdfdomFk: no path");
    const ::urdf::Joint& j = *link->parent_joint;
    const ::urdf::Pose& p = j.parent_to_joint_origin_transform;
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
    origin.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).toRotationMatrix();
    origin.translation() = 1000.0 * Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
    const std::string type = j.type == ::urdf::Joint::PRISMATIC ? "prismatic" : j.type == ::urdf::Joint::FIXED ? "fixed" : "revolute";
    const auto it = q.find(j.name);
    t = origin * Motion(type, Eigen::Vector3d(j.axis.x, j.axis.y, j.axis.z), it == q.end() ? 0.0 : it->second) * t;
    at = j.parent_link_name;
  }
  return t;
}

// REP 103: a body frame (x forward, z up) to its optical frame (z forward, x right, y down).
inline Eigen::Isometry3d BodyFromOpticalForTest() {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Rpy(Eigen::Vector3d(-M_PI / 2, 0, -M_PI / 2));
  return t;
}

}  // namespace avs::testing
