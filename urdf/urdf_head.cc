#include "urdf/urdf_head.h"
#include "model/io/yaml_node.h"

#include <algorithm>

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "model/dh.h"
#include "model/io/head_writer.h"
#include "model/io/input_error.h"
#include "model/io/parse_number.h"
#include "model/kinematics.h"
#include "model/units.h"

namespace avs::urdfio {
namespace {

constexpr double kMetre = 1000.0;  // mm per URDF length unit (URDF is SI: metres, radians)
const char* kOpticalSuffix = "_optical_frame";

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// urdfdom reports through console_bridge; collect its messages for our error instead of
// letting it print.
class CollectingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages += (messages.empty() ? "" : "; ") + text;
  }
  std::string messages;
};

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw io::IoError(path + ": cannot read the URDF file");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The URDF, parsed by urdfdom, with the line of every <joint> and <link> element (TinyXML knows
// them; urdfdom does not) for the error messages.
struct Robot {
  std::string path;
  std::string text;
  urdf::ModelInterfaceSharedPtr model;
  std::map<std::string, int> joint_line, link_line;
  int JointLine(const std::string& name) const {
    auto it = joint_line.find(name);
    return it == joint_line.end() ? 0 : it->second;
  }
  int LinkLine(const std::string& name) const {
    auto it = link_line.find(name);
    return it == link_line.end() ? 0 : it->second;
  }
};

urdf::ModelInterfaceSharedPtr ParseWithUrdfdom(const std::string& text, const std::string& what) {
  CollectingHandler handler;
  console_bridge::useOutputHandler(&handler);
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(text);
  console_bridge::restorePreviousOutputHandler();
  if (!model)
    throw io::InputError(what, 0, "robot",
                         "not a URDF urdfdom can read: " + (handler.messages.empty() ? "parse failed" : handler.messages));
  return model;
}

// urdfdom (ModelInterface::initTree, called by urdf::parseURDF) links every joint's child link
// into its parent's Link::child_links, a shared_ptr. A joint graph with a cycle (a joint whose
// parent is its own child, or a -> b -> a) makes a shared_ptr cycle nothing frees: parseURDF
// leaks it when initRoot then finds no root link and it drops the model, and a model it accepts
// with a cycle beside the tree leaks when released (~1 KB an input), and Chain's walk from a
// camera frame on such a cycle up to the base never ended, its path text growing without bound
// (fuzz_urdf: ~900 MB in 20 s). So the joints must form a tree (a link is the child of at most one joint, no cycle) before urdfdom sees them;
// the URDF specification requires one anyway. Read from TinyXML's tree, as urdfdom reads it (the
// <joint> elements of <robot>, their <parent link> and <child link>); a joint without them is
// left for urdfdom to refuse.
void CheckJointTree(const TiXmlElement* robot, const std::string& path) {
  struct Edge {
    std::string parent, joint;
    int line;
  };
  std::map<std::string, Edge> parent_of;  // child link -> its joint
  for (const TiXmlElement* e = robot->FirstChildElement("joint"); e; e = e->NextSiblingElement("joint")) {
    const TiXmlElement* p = e->FirstChildElement("parent");
    const TiXmlElement* c = e->FirstChildElement("child");
    const char* parent = p ? p->Attribute("link") : nullptr;
    const char* child = c ? c->Attribute("link") : nullptr;
    if (!parent || !child) continue;
    const char* name = e->Attribute("name");
    const std::string field = "joint '" + std::string(name ? name : "") + "'";
    if (std::string(parent) == child)
      throw io::InputError(path, e->Row(), field,
                           "its parent and child are the same link '" + io::Excerpt(child) +
                               "': expected the joints to form a tree");
    const auto [it, fresh] = parent_of.emplace(child, Edge{parent, name ? name : "", e->Row()});
    if (!fresh)
      throw io::InputError(path, e->Row(), field,
                           "link '" + io::Excerpt(child) + "' is already the child of joint '" + io::Excerpt(it->second.joint) +
                               "' (line " + std::to_string(it->second.line) +
                               "): expected the joints to form a tree, each link the child of at most one joint");
  }
  // Each link has at most one parent now: a walk up from any link either ends at a root or
  // comes back within parent_of.size() steps.
  for (const auto& [start, edge] : parent_of) {
    std::string at = edge.parent;
    for (size_t steps = 0; steps <= parent_of.size(); ++steps) {
      if (at == start)
        throw io::InputError(path, edge.line, "joint '" + io::Excerpt(edge.joint) + "'",
                             "the joints form a cycle through link '" + io::Excerpt(start) +
                                 "': expected a tree (one root link, each link below it once)");
      const auto up = parent_of.find(at);
      if (up == parent_of.end()) break;
      at = up->second.parent;
    }
  }
}

Robot LoadRobot(const std::string& path) {
  Robot r;
  r.path = path;
  r.text = ReadText(path);
  // Names go into the head file: text that is not UTF-8 would be written into a head file avs
  // itself then refuses (found by tests/fuzz/fuzz_urdf).
  if (const size_t bad = io::FirstInvalidUtf8(r.text); bad != r.text.size())
    throw io::InputError(path, 1 + static_cast<int>(std::count(r.text.begin(), r.text.begin() + bad, '\n')), "",
                         "text is not valid UTF-8 (byte " + std::to_string(bad + 1) + ")");
  TiXmlDocument doc;
  doc.Parse(r.text.c_str());
  if (doc.Error())
    throw io::InputError(path, doc.ErrorRow(), "", std::string("not well-formed XML: ") + doc.ErrorDesc());
  if (const TiXmlElement* robot = doc.FirstChildElement("robot")) {
    for (const TiXmlElement* e = robot->FirstChildElement("joint"); e; e = e->NextSiblingElement("joint"))
      if (const char* n = e->Attribute("name")) r.joint_line[n] = e->Row();
    for (const TiXmlElement* e = robot->FirstChildElement("link"); e; e = e->NextSiblingElement("link"))
      if (const char* n = e->Attribute("name")) r.link_line[n] = e->Row();
    CheckJointTree(robot, path);
  }
  r.model = ParseWithUrdfdom(r.text, path);
  return r;
}

Eigen::Isometry3d ToIsometry(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  t.translation() = kMetre * Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}

// The rotation from a ROS body frame (REP 103: x forward, y left, z up) to the optical frame
// (REP 103 _optical_frame: z forward, x right, y down): columns x_c, y_c, z_c in the body frame.
Eigen::Isometry3d BodyFromOptical() {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return t;
}

// One joint of a camera chain, in internal units.
struct ChainJoint {
  std::string name;
  std::string child;  // the child link
  bool moving = false;
  JointType type = JointType::kRevolute;
  Eigen::Isometry3d parent_from_joint = Eigen::Isometry3d::Identity();  // the <origin>
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();                       // unit, in the joint frame
  double lower = 0, upper = 0;                                           // rad or mm
};

// "base" and "none" are reserved words of head files.
std::string SafeName(const std::string& n) { return n == "base" || n == "none" ? n + "_" : n; }

std::string JointField(const std::string& name) { return "joint '" + name + "'"; }

// The joints from `base` down to `frame`, base first. Every check of the chain's joints is here.
std::vector<ChainJoint> Chain(const Robot& r, const std::string& base, const std::string& frame) {
  if (!r.model->getLink(frame)) {
    std::string known;
    for (const auto& [name, link] : r.model->links_) known += (known.empty() ? "" : ", ") + name;
    throw io::InputError(r.path, 0, "link '" + frame + "'",
                         "no such link for a camera frame (the URDF's links: " + known + ")");
  }
  std::vector<urdf::JointConstSharedPtr> up;
  std::string at = frame, path = frame;
  while (at != base) {
    urdf::LinkConstSharedPtr link = r.model->getLink(at);
    if (!link->parent_joint)
      throw io::InputError(r.path, r.LinkLine(frame), "link '" + frame + "'",
                           "no path from the base link '" + base + "' to this camera frame: its ancestors are " +
                               path + " (expected --base to be one of them)");
    up.push_back(link->parent_joint);
    at = link->parent_joint->parent_link_name;
    path += " <- " + at;
  }
  std::vector<ChainJoint> chain;
  for (auto it = up.rbegin(); it != up.rend(); ++it) {
    const urdf::Joint& j = **it;
    const int line = r.JointLine(j.name);
    const std::string field = JointField(j.name);
    if (j.mimic)
      throw io::InputError(r.path, line, field,
                           "a <mimic> joint (copies '" + j.mimic->joint_name +
                               "') is not supported: avs needs every joint of a camera chain to be read independently; "
                               "expected a revolute, continuous (with limits), prismatic or fixed joint");
    ChainJoint c;
    c.name = j.name;
    c.child = j.child_link_name;
    c.parent_from_joint = ToIsometry(j.parent_to_joint_origin_transform);
    switch (j.type) {
      case urdf::Joint::FIXED: break;
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS:
      case urdf::Joint::PRISMATIC: {
        c.moving = true;
        c.type = j.type == urdf::Joint::PRISMATIC ? JointType::kPrismatic : JointType::kRevolute;
        const Eigen::Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
        if (!(axis.norm() > 1e-12))
          throw io::InputError(r.path, line, field + ".axis", "expected a non-zero axis, got 0 0 0");
        c.axis = axis.normalized();
        const bool has_limits = j.limits && j.limits->lower < j.limits->upper;
        if (j.type == urdf::Joint::CONTINUOUS && !has_limits)
          throw io::InputError(r.path, line, field,
                               "a continuous joint without limits: avs needs every joint's range (design sweeps, "
                               "identification priors); expected <limit lower=\"...\" upper=\"...\"/> in rad, or "
                               "type=\"revolute\" with its limits");
        if (!j.limits || j.limits->lower > j.limits->upper)
          throw io::InputError(r.path, line, field + ".limit",
                               "expected <limit lower=\"...\" upper=\"...\"/> with lower <= upper");
        const double scale = c.type == JointType::kRevolute ? 1.0 : kMetre;
        c.lower = j.limits->lower * scale;
        c.upper = j.limits->upper * scale;
        break;
      }
      case urdf::Joint::FLOATING:
      case urdf::Joint::PLANAR:
      default:
        throw io::InputError(r.path, line, field,
                             std::string("a ") + (j.type == urdf::Joint::FLOATING ? "floating" :
                                                  j.type == urdf::Joint::PLANAR   ? "planar" : "joint of unknown type") +
                                 " joint on the chain from '" + base + "' to '" + frame +
                                 "': expected revolute, continuous (with limits), prismatic or fixed (a head is a "
                                 "chain of one-axis joints)");
    }
    chain.push_back(c);
  }
  return chain;
}

// Builds the DH links (docs/formats.md, "URDF to DH"). Frames are kept as their pose in the base
// frame at q = 0.
class DhBuilder {
 public:
  std::vector<Joint> joints;
  std::vector<Link> links;
  std::vector<Eigen::Isometry3d> base_from_link;  // at q = 0
  std::vector<std::string> notes;

  int JointIndex(const ChainJoint& c) {
    for (size_t i = 0; i < joints.size(); ++i)
      if (joints[i].name == SafeName(c.name)) return static_cast<int>(i);
    joints.push_back(Joint{SafeName(c.name), c.type, c.lower, c.upper});
    return static_cast<int>(joints.size()) - 1;
  }

  // Adds links from frame `from` (index, -1 base; pose at q = 0) to a frame whose z is the line
  // (point, dir) in the base frame. The first link is driven by `joint` (-1: fixed) and named
  // `name`; a parallel-axes construction adds a fixed link "<name>_parallel". Returns the last
  // link (the frame with z on the line); *driven receives the first.
  int Transition(int from, int joint, const std::string& name, const Eigen::Vector3d& point,
                 const Eigen::Vector3d& dir, int* driven) {
    const Eigen::Isometry3d f = Pose(from);
    const Eigen::Vector3d p = f.inverse() * point;
    const Eigen::Vector3d u = (f.linear().transpose() * dir).normalized();
    const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d zxu = z.cross(u);
    const double s = zxu.norm(), c = u.z();
    if (s >= std::sin(kParallelAxesRad)) {
      // The common normal: x along z × u, from the foot on z (at d) to the foot on the line.
      const Eigen::Vector3d x = zxu / s;
      const double d = (p.z() - c * u.dot(p)) / (s * s);
      const double sigma = d * c - u.dot(p);
      const Eigen::Vector3d foot = p + sigma * u;
      DhParameters dh;
      dh.theta = std::atan2(x.y(), x.x());
      dh.d = d;
      dh.r = (foot - d * z).dot(x);
      dh.alpha = std::atan2(s, c);
      *driven = Add(name, from, joint, dh);
      return *driven;
    }
    // Parallel (or anti-parallel) axes: to where the line crosses z = 0, then a fixed link.
    const Eigen::Vector3d cross = p - (p.z() / u.z()) * u;
    DhParameters dh;
    const double rho = std::hypot(cross.x(), cross.y());
    if (rho > 1e-12) {
      dh.theta = std::atan2(cross.y(), cross.x());
      dh.r = rho;
    }
    dh.alpha = u.z() > 0 ? 0.0 : kPi;
    *driven = Add(name, from, joint, dh);
    const Eigen::Vector3d v = (Pose(*driven).linear().transpose() * dir).normalized();
    const Eigen::Vector3d w = z.cross(v);
    DhParameters tilt;
    if (w.norm() > 1e-15) {
      tilt.theta = std::atan2(w.y(), w.x());
      tilt.alpha = std::atan2(w.norm(), v.z());
    } else {
      tilt.theta = kPi / 2;  // dα of this link is the tilt about y that DH lacks (Hayati's β)
    }
    notes.push_back("link '" + SafeName(name) + "': the next axis is parallel to this one (within " +
                    io::ExactNumber(RadToDeg(std::asin(std::min(1.0, s)))) +
                    " deg); d = 0 where it crosses, and fixed link '" + SafeName(name) +
                    "_parallel' carries the tilt (docs/formats.md, parallel axes)");
    return Add(name + "_parallel", *driven, -1, tilt);
  }

  int Add(const std::string& name, int parent, int joint, const DhParameters& dh) {
    std::string unique = SafeName(name);
    for (int k = 2; Find(unique) >= 0; ++k) unique = SafeName(name) + "_" + std::to_string(k);
    links.push_back(Link{unique, parent, joint, dh});
    base_from_link.push_back(Pose(parent) * DhTransform(dh));
    return static_cast<int>(links.size()) - 1;
  }

  Eigen::Isometry3d Pose(int link) const {
    return link < 0 ? Eigen::Isometry3d::Identity() : base_from_link[link];
  }

 private:
  int Find(const std::string& name) const {
    for (size_t i = 0; i < links.size(); ++i)
      if (links[i].name == name) return static_cast<int>(i);
    return -1;
  }
};

std::string CameraName(const ImportOptions& o, size_t i) {
  if (i < o.camera_names.size()) return o.camera_names[i];
  const std::string& f = o.camera_frames[i];
  return EndsWith(f, kOpticalSuffix) ? f.substr(0, f.size() - std::string(kOpticalSuffix).size()) : f;
}

ImportedHead Import(const Robot& r, const ImportOptions& o) {
  if (o.base.empty()) throw io::InputError(r.path, 0, "--base", "expected the base link's name");
  if (!r.model->getLink(o.base))
    throw io::InputError(r.path, 0, "--base", "no link '" + o.base + "' in the URDF");
  if (o.camera_frames.empty()) throw io::InputError(r.path, 0, "--cameras", "expected one or more camera frames");
  if (!o.camera_names.empty() && o.camera_names.size() != o.camera_frames.size())
    throw io::InputError(r.path, 0, "--camera_names", "expected one name per camera frame");
  if (!(o.focal_length_mm > 0)) throw io::InputError(r.path, 0, "--focal_length_mm", "expected a focal length > 0 mm");

  // Each chain's moving joints with their axis lines and child frames at q = 0 (base frame).
  struct Moving {
    const ChainJoint* joint;
    Eigen::Isometry3d base_from_child;  // = base_from_(joint frame): the axis passes through its origin
    std::string prefix;                 // the moving joints before it, "a/b"
  };
  struct ChainInfo {
    std::vector<Moving> moving;
    Eigen::Isometry3d base_from_frame;
  };
  std::vector<std::vector<ChainJoint>> chains;
  for (const std::string& f : o.camera_frames) chains.push_back(Chain(r, o.base, f));
  std::vector<ChainInfo> info(chains.size());
  for (size_t ci = 0; ci < chains.size(); ++ci) {
    Eigen::Isometry3d w = Eigen::Isometry3d::Identity();
    std::string prefix;
    for (const ChainJoint& j : chains[ci]) {
      w = w * j.parent_from_joint;
      if (!j.moving) continue;
      info[ci].moving.push_back(Moving{&j, w, prefix});
      prefix += (prefix.empty() ? "" : "/") + j.name;
    }
    info[ci].base_from_frame = w;
  }

  DhBuilder b;
  std::vector<UrdfJointFrame> joint_frames;
  std::vector<UrdfCameraFrame> camera_frames;
  // frame_of["a/b>c"]: the link whose frame has z along joint c's axis, reached through a, b
  // (b drives it); driven_of["a/b"]: the first link driven by b on that path.
  std::map<std::string, int> frame_of, driven_of;
  auto key = [](const Moving& m) { return m.prefix + ">" + m.joint->name; };
  // A joint whose chain branches drives one link per branch, named "<child>-<next joint>".
  std::map<std::string, std::set<std::string>> next_joints;
  for (const ChainInfo& ch : info)
    for (const Moving& m : ch.moving) next_joints[m.prefix].insert(m.joint->name);
  for (const ChainInfo& ch : info) {
    for (size_t k = 0; k < ch.moving.size(); ++k) {
      const Moving& m = ch.moving[k];
      const ChainJoint& j = *m.joint;
      b.JointIndex(j);
      if (frame_of.count(key(m))) continue;
      const Eigen::Vector3d point = m.base_from_child.translation(), dir = m.base_from_child.linear() * j.axis;
      int frame = -1, driven = -1;
      if (k == 0) {
        const bool on_z = dir.normalized().isApprox(Eigen::Vector3d::UnitZ(), 1e-15) && point.head<2>().norm() < 1e-12;
        if (!on_z) {
          frame = b.Transition(-1, -1, j.name + "_axis", point, dir, &driven);
          b.notes.push_back("fixed link '" + b.links[driven].name + "': from the base frame to joint '" + j.name +
                            "''s axis (the base's z is not that axis)");
        }
      } else {
        const Moving& prev = ch.moving[k - 1];
        const std::string name = prev.joint->child + (next_joints[m.prefix].size() > 1 ? "-" + j.name : std::string());
        frame = b.Transition(frame_of.at(key(prev)), b.JointIndex(*prev.joint), name, point, dir, &driven);
        if (!driven_of.count(m.prefix)) driven_of[m.prefix] = driven;
      }
      frame_of[key(m)] = frame;
      UrdfJointFrame jf;
      jf.joint = j.name;
      jf.dh_parent = frame;
      jf.dh_parent_from_child = b.Pose(frame).inverse() * m.base_from_child;
      joint_frames.push_back(jf);
    }
  }
  // Cameras hang from a link driven by their last joint (the one toward another joint, or a
  // link of zero parameters made for them).
  std::vector<Camera> cameras;
  for (size_t ci = 0; ci < info.size(); ++ci) {
    const ChainInfo& ch = info[ci];
    int link;
    if (ch.moving.empty()) {
      link = b.Add(o.camera_frames[ci] + "_mount", -1, -1, DhParameters{});
      b.notes.push_back("camera frame '" + o.camera_frames[ci] + "' has no moving joint from the base: fixed link '" +
                        b.links[link].name + "'");
    } else {
      const Moving& last = ch.moving.back();
      const std::string path = last.prefix + (last.prefix.empty() ? "" : "/") + last.joint->name;
      auto it = driven_of.find(path);
      if (it != driven_of.end()) {
        link = it->second;
      } else {
        int driven = -1;
        link = b.Add(last.joint->child, frame_of.at(key(last)), b.JointIndex(*last.joint), DhParameters{});
        driven = link;
        driven_of[path] = driven;
      }
    }
    const std::string& frame = o.camera_frames[ci];
    const bool optical = EndsWith(frame, kOpticalSuffix);
    UrdfCameraFrame cf;
    cf.frame = frame;
    cf.joint = chains[ci].empty() ? std::string() : chains[ci].back().name;
    cf.frame_from_camera = optical ? Eigen::Isometry3d::Identity() : BodyFromOptical();
    if (!optical)
      b.notes.push_back("camera frame '" + frame + "' does not end in _optical_frame: read as a ROS body frame " +
                        "(REP 103: x forward, z up), the camera looking along its x axis");
    camera_frames.push_back(cf);
    Camera c;
    c.name = CameraName(o, ci);
    c.link = link;
    c.link_from_camera = b.Pose(link).inverse() * ch.base_from_frame * cf.frame_from_camera;
    c.focal_length = o.focal_length_mm;
    cameras.push_back(c);
  }
  try {
    return ImportedHead{Head(r.model->getName(), b.joints, b.links, cameras), joint_frames, camera_frames, b.notes};
  } catch (const HeadError& e) {
    throw io::InputError(r.path, 0, "--cameras", e.what());
  }
}

// URDF's rpy: R = Rz(yaw)·Ry(pitch)·Rx(roll).
Eigen::Vector3d RpyFromMatrix(const Eigen::Matrix3d& m) {
  const double pitch = std::atan2(-m(2, 0), std::hypot(m(0, 0), m(1, 0)));
  if (std::hypot(m(0, 0), m(1, 0)) < 1e-12)  // gimbal lock: only yaw - roll (or + roll) is defined
    return Eigen::Vector3d(0, pitch, std::atan2(-m(0, 1), m(1, 1)));
  return Eigen::Vector3d(std::atan2(m(2, 1), m(2, 2)), pitch, std::atan2(m(1, 0), m(0, 0)));
}

// Values below 1e-15 (m or rad: rounding residue of the compositions) are written as 0, which
// moves nothing by more than 1e-12 mm.
std::string Triple(const Eigen::Vector3d& v) {
  auto num = [](double x) { return io::ExactNumber(std::abs(x) < 1e-15 ? 0.0 : x); };
  return num(v.x()) + " " + num(v.y()) + " " + num(v.z());
}

bool SameDh(const DhParameters& a, const DhParameters& b) {
  return std::abs(a.theta - b.theta) < 1e-9 && std::abs(a.d - b.d) < 1e-9 && std::abs(a.r - b.r) < 1e-9 &&
         std::abs(a.alpha - b.alpha) < 1e-9;
}

// Throws unless `h` (a head file's nominal head) is the head the import makes.
void CheckSameHead(const Head& expected, const io::HeadFile& hf, const std::string& urdf_path) {
  const Head& h = hf.head;
  auto fail = [&](const std::string& field, const std::string& what) {
    throw io::InputError(hf.path, 0, field,
                         what + ": not the head `avs import urdf` makes from " + urdf_path +
                             " with these --base and --cameras (export needs the head file imported from this URDF)");
  };
  if (h.num_links() != expected.num_links())
    fail("links", std::to_string(h.num_links()) + " links, expected " + std::to_string(expected.num_links()));
  if (h.num_joints() != expected.num_joints())
    fail("joints", std::to_string(h.num_joints()) + " joints, expected " + std::to_string(expected.num_joints()));
  if (h.num_cameras() != expected.num_cameras())
    fail("cameras", std::to_string(h.num_cameras()) + " cameras, expected " + std::to_string(expected.num_cameras()));
  for (int j = 0; j < h.num_joints(); ++j)
    if (h.joints()[j].name != expected.joints()[j].name || h.joints()[j].type != expected.joints()[j].type)
      fail("joints[" + std::to_string(j) + "]", "joint '" + h.joints()[j].name + "', expected '" + expected.joints()[j].name + "'");
  for (int l = 0; l < h.num_links(); ++l) {
    const Link &a = h.links()[l], &e = expected.links()[l];
    if (a.name != e.name || a.parent != e.parent || a.joint != e.joint || !SameDh(a.nominal, e.nominal))
      fail("links[" + std::to_string(l) + "]", "link '" + a.name + "' differs from the URDF's '" + e.name + "'");
  }
  for (int c = 0; c < h.num_cameras(); ++c)
    if (h.cameras()[c].link != expected.cameras()[c].link)
      fail("cameras[" + std::to_string(c) + "]", "camera '" + h.cameras()[c].name + "' hangs from another link");
}

}  // namespace

ImportedHead ImportUrdf(const std::string& path, const ImportOptions& options) {
  ImportedHead imported = Import(LoadRobot(path), options);
  // The head must load as a head file, under the same validation as every head (physical limits
  // of lengths, angles and joint ranges: docs/limits.md). fuzz_urdf found joint origins 1.3 km
  // away and joint limits of 1e6 rad imported into heads avs then refused.
  try {
    io::ParseHeadFile(io::YamlNode::LoadString(FormatImportedHead(imported, path, options), path + " (imported)"));
  } catch (const io::InputError& e) {
    throw io::InputError(path, 0, "", std::string("the imported head is not a valid head: ") + e.what());
  }
  return imported;
}

std::string FormatImportedHead(const ImportedHead& imported, const std::string& urdf_path, const ImportOptions& o) {
  std::string frames;
  for (const std::string& f : o.camera_frames) frames += (frames.empty() ? "" : ",") + f;
  std::string comment = "Imported by `avs import urdf " + urdf_path + " --base " + o.base + " --cameras " + frames +
                        "`\n(URDF to DH: docs/formats.md). Export the as-built head back with `avs export urdf` and the same "
                        "options.\n";
  for (const std::string& n : imported.notes) comment += "Note: " + n + "\n";
  const io::FileUnits units{*ParseLengthUnit("mm"), *ParseAngleUnit("deg")};
  return io::FormatHeadFile(imported.head, units, "from " + urdf_path, comment);
}

void CheckUrdfText(const std::string& xml, const std::string& what) { ParseWithUrdfdom(xml, what); }

std::string ExportUrdf(const std::string& urdf_path, const ImportOptions& o, const io::HeadFile& hf) {
  const Robot r = LoadRobot(urdf_path);
  const ImportedHead imp = Import(r, o);
  CheckSameHead(imp.head, hf, urdf_path);
  const Head ab = hf.ModelForUse();
  KinematicsData data(ab);
  ForwardKinematics(ab, Eigen::VectorXd::Zero(ab.num_joints()), nullptr, &data);
  // The child frame of every joint to rewrite, in the base frame at q = 0 (docs/formats.md):
  // a moving joint's child rides on the as-built frame whose z is its axis, as it did on the
  // nominal one; a camera frame is the as-built camera pose.
  std::map<std::string, Eigen::Isometry3d> wanted;
  for (const UrdfJointFrame& jf : imp.joints)
    wanted[jf.joint] = (jf.dh_parent < 0 ? Eigen::Isometry3d::Identity() : data.base_from_link[jf.dh_parent]) *
                       jf.dh_parent_from_child;
  for (int c = 0; c < ab.num_cameras(); ++c) {
    const UrdfCameraFrame& cf = imp.cameras[c];
    if (cf.joint.empty())
      throw io::InputError(urdf_path, r.LinkLine(cf.frame), "link '" + cf.frame + "'",
                           "the camera frame is the base link: nothing to calibrate between them");
    if (wanted.count(cf.joint))
      throw io::InputError(urdf_path, r.JointLine(cf.joint), JointField(cf.joint),
                           "camera frame '" + cf.frame + "' is the child of this moving joint, so its calibrated mount "
                           "cannot be written; expected a fixed joint from the moving link to the camera frame");
    wanted[cf.joint] = BaseFromCamera(ab, data, c) * cf.frame_from_camera.inverse();
  }
  // New origins, base to cameras: origin = (parent link at q = 0, as exported)⁻¹ · wanted child.
  std::map<std::string, Eigen::Isometry3d> origin;
  for (const std::string& f : o.camera_frames) {
    Eigen::Isometry3d parent = Eigen::Isometry3d::Identity();
    for (const ChainJoint& j : Chain(r, o.base, f)) {
      auto it = wanted.find(j.name);
      if (it == wanted.end()) {
        parent = parent * (origin.count(j.name) ? origin.at(j.name) : j.parent_from_joint);
        continue;
      }
      origin[j.name] = parent.inverse() * it->second;
      parent = it->second;
    }
  }
  TiXmlDocument doc;
  doc.Parse(r.text.c_str());
  TiXmlElement* robot = doc.FirstChildElement("robot");
  for (TiXmlElement* e = robot->FirstChildElement("joint"); e; e = e->NextSiblingElement("joint")) {
    const char* name = e->Attribute("name");
    if (!name || !origin.count(name)) continue;
    TiXmlElement* org = e->FirstChildElement("origin");
    if (!org) org = e->InsertEndChild(TiXmlElement("origin"))->ToElement();
    const Eigen::Isometry3d& t = origin.at(name);
    org->SetAttribute("xyz", Triple(t.translation() / kMetre));
    org->SetAttribute("rpy", Triple(RpyFromMatrix(t.linear())));
  }
  TiXmlComment note(("calibrated by `avs export urdf` from " + hf.path + " (" + hf.ModelDescription() +
                     "): the origins of the camera chains' joints and camera frames are the as-built head's")
                        .c_str());
  robot->Parent()->InsertBeforeChild(robot, note);
  TiXmlPrinter printer;
  printer.SetIndent("  ");
  doc.Accept(&printer);
  const std::string xml = printer.Str();
  CheckUrdfText(xml, "the exported URDF");
  return xml;
}

}  // namespace avs::urdfio
