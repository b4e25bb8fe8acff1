#include "calib/pose_measurements.h"

#include <Eigen/SVD>
#include <cmath>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "model/io/head_file.h"
#include "model/io/input_error.h"
#include "model/io/input_file.h"
#include "model/io/parse_number.h"
#include "model/io/yaml_node.h"
#include "model/kinematics.h"
#include "model/units.h"

namespace avs {

namespace {

using io::InputError;
using io::YamlNode;

constexpr double kMaxRotationVectorRad = 2 * kPi;  // beyond one turn: a unit mistake

std::string Names(const std::vector<PoseFrameMount>& mounts) {
  std::string s;
  for (const PoseFrameMount& m : mounts) s += (s.empty() ? "'" : ", '") + m.name + "'";
  return s;
}

std::string LinkNames(const Head& head) {
  std::string s;
  for (const Link& l : head.links()) s += ", " + l.name;
  return s;
}

std::string FolderOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? "" : path.substr(0, slash + 1);
}

std::string Resolve(const std::string& relative_to, const std::string& name) {
  return !name.empty() && name[0] == '/' ? name : FolderOf(relative_to) + name;
}

// Why a quaternion (w, x, y, z) is not accepted, or nullopt.
std::optional<std::string> QuaternionProblem(const Eigen::Vector4d& q) {
  const double norm = q.norm();
  if (std::abs(norm - 1) <= kQuaternionNormTolerance) return std::nullopt;
  std::ostringstream s;
  s << "not a unit quaternion: |q| = " << io::ExactNumber(norm) << ", expected 1 within "
    << io::ExactNumber(kQuaternionNormTolerance) << " (check the column order w, x, y, z and that the export is "
    << "not scaled; avs does not normalise beyond the tolerance)";
  return s.str();
}

Eigen::Matrix3d QuaternionRotation(const Eigen::Vector4d& q) {
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

std::optional<std::string> RotationVectorProblem(const Eigen::Vector3d& r) {
  if (r.norm() <= kMaxRotationVectorRad) return std::nullopt;
  return "rotation vector of " + io::ExactNumber(r.norm()) +
         " rad, more than one turn (2π): check the angle unit";
}

Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& r) {
  const double angle = r.norm();
  return angle > 0 ? Eigen::AngleAxisd(angle, r / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
}

int ReadLink(const YamlNode& n, const Head& head) {
  const std::string name = n.String();
  const int link = head.FindLink(name);
  if (name == "base") {
    if (link >= 0) n.Fail("ambiguous: 'base' names the base frame, and the head has a link named 'base' too");
    return -1;
  }
  if (link < 0) n.Fail("unknown link '" + io::Excerpt(name) + "' (expected base" + LinkNames(head) + ")");
  return link;
}

std::vector<PoseFrameMount> ReadMounts(const YamlNode& node, const Head& head, const io::FileUnits& units) {
  std::vector<PoseFrameMount> out;
  for (const auto& [name, n] : node.Map()) {
    n.CheckKeys({"link", "pose", "known"});
    PoseFrameMount m;
    m.name = name;
    m.line = n.line();
    m.link = ReadLink(n["link"], head);
    if (const auto pose = n.Optional("pose")) m.parent_from_frame = io::ReadPose(*pose, units);
    if (const auto known = n.Optional("known")) {
      m.known = known->Bool();
      if (m.known && !m.parent_from_frame) known->Fail("a known pose needs its pose: {rotation, translation}");
    }
    out.push_back(m);
  }
  if (out.empty()) node.Fail("expected at least one entry");
  return out;
}

struct Sigma {
  double position = 0, angle = 0;  // mm, rad
};

Sigma ReadSigma(const YamlNode& n, const io::FileUnits& units) {
  n.CheckKeys({"position", "angle"});
  return {n["position"].Length(units, io::Sign::kPositive), n["angle"].Angle(units, io::Sign::kPositive)};
}

Eigen::Vector3d ReadPosition(const YamlNode& n, const io::FileUnits& units) {
  const std::vector<YamlNode> v = n.Sequence();
  if (v.size() != 3) n.Fail("expected [x, y, z], got " + std::to_string(v.size()) + " numbers");
  return Eigen::Vector3d(v[0].Length(units), v[1].Length(units), v[2].Length(units));
}

// A device or tool by name; the only one when the frame names none.
int Choose(const std::optional<YamlNode>& n, const std::vector<PoseFrameMount>& mounts, const char* what,
           const YamlNode& frame) {
  if (!n) {
    if (mounts.size() == 1) return 0;
    frame.Fail(std::string("no ") + what + ": the file declares " + std::to_string(mounts.size()) + " (" +
               Names(mounts) + "), so each frame must name its " + what);
  }
  const std::string name = n->String();
  for (size_t i = 0; i < mounts.size(); ++i)
    if (mounts[i].name == name) return static_cast<int>(i);
  n->Fail(std::string("unknown ") + what + " '" + io::Excerpt(name) + "' (declared: " + Names(mounts) + ")");
}

PoseMeasurement ReadYamlFrame(const YamlNode& fn, const Head& head, const io::FileUnits& units,
                              const PoseMeasurementSet& set, const std::optional<Sigma>& file_sigma) {
  fn.CheckKeys({"id", "joints", "device", "tool", "position", "quaternion", "rotation_vector", "sigma"});
  PoseMeasurement m;
  m.file = set.path;
  m.line = fn.line();
  m.id = fn["id"].String();
  if (m.id.empty()) fn["id"].Fail("empty frame id");
  // Joint readings: every head joint once (the layer refuses a key given twice).
  const YamlNode jn = fn["joints"];
  m.joints = Eigen::VectorXd::Zero(head.num_joints());
  std::vector<bool> given(head.num_joints(), false);
  for (const auto& [name, v] : jn.Map()) {
    const int j = head.FindJoint(name);
    if (j < 0) v.Fail("unknown joint '" + io::Excerpt(name) + "'");
    m.joints[j] = v.Quantity(units, head.joints()[j].type == JointType::kRevolute);
    given[j] = true;
  }
  for (int j = 0; j < head.num_joints(); ++j)
    if (!given[j])
      jn.Fail("no reading for joint '" + head.joints()[j].name + "' (every frame needs all " +
              std::to_string(head.num_joints()) + " joint readings)");
  m.device = Choose(fn.Optional("device"), set.devices, "device", fn);
  m.tool = Choose(fn.Optional("tool"), set.tools, "tool", fn);
  m.device_from_tool.translation() = ReadPosition(fn["position"], units);
  const auto qn = fn.Optional("quaternion"), rn = fn.Optional("rotation_vector");
  if (qn.has_value() == rn.has_value()) fn.Fail("expected exactly one of quaternion or rotation_vector");
  if (qn) {
    qn->CheckKeys({"w", "x", "y", "z"});
    const Eigen::Vector4d q((*qn)["w"].Double(), (*qn)["x"].Double(), (*qn)["y"].Double(), (*qn)["z"].Double());
    if (const auto why = QuaternionProblem(q)) qn->Fail(*why);
    m.device_from_tool.linear() = QuaternionRotation(q);
  } else {
    const std::vector<YamlNode> v = rn->Sequence();
    if (v.size() != 3) rn->Fail("expected [rx, ry, rz], got " + std::to_string(v.size()) + " numbers");
    const Eigen::Vector3d r(v[0].Angle(units), v[1].Angle(units), v[2].Angle(units));
    if (const auto why = RotationVectorProblem(r)) rn->Fail(*why);
    m.device_from_tool.linear() = RotationFromVector(r);
  }
  Sigma sigma;
  if (const auto sn = fn.Optional("sigma")) {
    sigma = ReadSigma(*sn, units);
  } else if (file_sigma) {
    sigma = *file_sigma;
  } else {
    fn.Fail("no sigma: give sigma: {position, angle} for this frame or for the whole file");
  }
  m.sigma_position = sigma.position;
  m.sigma_angle = sigma.angle;
  return m;
}

// ---- CSV rows ----

std::vector<std::string> CsvFields(const std::string& line) {
  std::vector<std::string> fields(1);
  for (char ch : line) {
    if (ch == ',') {
      fields.emplace_back();
    } else {
      fields.back() += ch;
    }
  }
  for (std::string& f : fields) {
    const size_t a = f.find_first_not_of(" \t\r");
    f = a == std::string::npos ? "" : f.substr(a, f.find_last_not_of(" \t\r") - a + 1);
  }
  return fields;
}

enum class Column { kId, kDevice, kTool, kJoint, kPx, kPy, kPz, kQw, kQx, kQy, kQz, kRx, kRy, kRz, kSigmaPosition,
                    kSigmaAngle };

struct CsvColumn {
  Column kind = Column::kId;
  int joint = -1;
  double scale = 1;        // to mm or rad
  double max_abs = 0;      // after scaling
  std::string header;
};

CsvColumn ParseHeaderField(const std::string& field, const Head& head, const std::string& file, int line) {
  const auto fail = [&](const std::string& why) { return InputError(file, line, "header '" + io::Excerpt(field) + "'", why); };
  static const std::map<std::string, Column> plain = {{"id", Column::kId},   {"device", Column::kDevice},
                                                       {"tool", Column::kTool}, {"qw", Column::kQw},
                                                       {"qx", Column::kQx},   {"qy", Column::kQy},
                                                       {"qz", Column::kQz}};
  CsvColumn c;
  c.header = field;
  if (const auto it = plain.find(field); it != plain.end()) {
    c.kind = it->second;
    c.max_abs = 2;  // quaternion components
    return c;
  }
  static const std::regex with_unit("^([^\\[\\]]+?)\\s*\\[\\s*([A-Za-z]+)\\s*\\]$");
  std::smatch m;
  if (!std::regex_match(field, m, with_unit))
    throw fail("expected id, device, tool, qw..qz, or name[unit] (px[mm], rx[deg], sigma_position[mm], sigma_angle[deg], "
         "or a joint such as pan[deg])");
  const std::string name = m[1], unit = m[2];
  static const std::map<std::string, std::pair<Column, bool>> quantities = {
      {"px", {Column::kPx, false}}, {"py", {Column::kPy, false}}, {"pz", {Column::kPz, false}},
      {"rx", {Column::kRx, true}},  {"ry", {Column::kRy, true}},  {"rz", {Column::kRz, true}},
      {"sigma_position", {Column::kSigmaPosition, false}},      {"sigma_angle", {Column::kSigmaAngle, true}}};
  bool angular;
  if (const auto it = quantities.find(name); it != quantities.end()) {
    if (head.FindJoint(name) >= 0) throw fail("ambiguous: '" + name + "' is a reserved column and a joint of the head");
    c.kind = it->second.first;
    angular = it->second.second;
  } else {
    c.kind = Column::kJoint;
    c.joint = head.FindJoint(name);
    if (c.joint < 0) throw fail("unknown joint '" + io::Excerpt(name) + "'");
    angular = head.joints()[c.joint].type == JointType::kRevolute;
  }
  if (angular) {
    const auto u = ParseAngleUnit(unit);
    if (!u) throw fail("expected an angle unit (deg, rad, mrad, arcmin, arcsec), got '" + io::Excerpt(unit) + "'");
    c.scale = u->radians;
    c.max_abs = io::kMaxAngleRad;
  } else {
    const auto u = ParseLengthUnit(unit);
    if (!u) throw fail("expected a length unit (mm, cm, m, um, in), got '" + io::Excerpt(unit) + "'");
    c.scale = u->millimetres;
    c.max_abs = io::kMaxLengthMm;
  }
  return c;
}

void ReadCsvFrames(const std::string& csv, const Head& head, const std::optional<Sigma>& file_sigma,
                   PoseMeasurementSet* set) {
  const std::string text = io::ReadInputFile(csv);
  set->inputs.push_back(csv);
  std::istringstream in(text);
  std::string line;
  int ln = 0;
  std::vector<CsvColumn> columns;
  std::map<Column, int> where;  // column kind (not joints) -> index
  std::vector<int> joint_column(head.num_joints(), -1);
  int header_line = 0;
  while (std::getline(in, line)) {
    ++ln;
    const std::vector<std::string> f = CsvFields(line);
    if ((f.size() == 1 && f[0].empty()) || (!f[0].empty() && f[0][0] == '#')) continue;
    if (line.find('"') != std::string::npos) throw InputError(csv, ln, "", "quoted fields are not supported");
    if (const size_t bad = io::FirstInvalidUtf8(line); bad != line.size())
      throw InputError(csv, ln, "", "text is not valid UTF-8 (byte " + std::to_string(bad + 1) + " of the line)");
    if (columns.empty()) {
      header_line = ln;
      for (size_t i = 0; i < f.size(); ++i) {
        const CsvColumn c = ParseHeaderField(f[i], head, csv, ln);
        if (i == 0 && c.kind != Column::kId) throw InputError(csv, ln, "header", "the first column must be 'id'");
        const bool dup = c.kind == Column::kJoint ? joint_column[c.joint] >= 0 : where.count(c.kind) > 0;
        if (dup) throw InputError(csv, ln, "header '" + io::Excerpt(f[i]) + "'", "column given twice");
        if (c.kind == Column::kJoint) {
          joint_column[c.joint] = static_cast<int>(i);
        } else {
          where[c.kind] = static_cast<int>(i);
        }
        columns.push_back(c);
      }
      const auto need = [&](std::initializer_list<Column> kinds, const std::string& what) {
        for (Column k : kinds)
          if (!where.count(k)) throw InputError(csv, ln, "header", "missing column(s) " + what);
      };
      need({Column::kPx, Column::kPy, Column::kPz}, "px, py, pz (the position, with a length unit)");
      const bool q = where.count(Column::kQw) || where.count(Column::kQx) || where.count(Column::kQy) || where.count(Column::kQz);
      const bool r = where.count(Column::kRx) || where.count(Column::kRy) || where.count(Column::kRz);
      if (q == r) throw InputError(csv, ln, "header", "expected exactly one rotation: qw, qx, qy, qz or rx, ry, rz");
      if (q) need({Column::kQw, Column::kQx, Column::kQy, Column::kQz}, "qw, qx, qy, qz");
      if (r) need({Column::kRx, Column::kRy, Column::kRz}, "rx, ry, rz (with an angle unit)");
      const bool sp = where.count(Column::kSigmaPosition), sa = where.count(Column::kSigmaAngle);
      if (sp != sa) throw InputError(csv, ln, "header", "give both sigma_position and sigma_angle columns, or neither");
      if (!sp && !file_sigma)
        throw InputError(csv, ln, "header", "no sigma: no sigma_position/sigma_angle columns and no sigma in " + set->path);
      for (int j = 0; j < head.num_joints(); ++j)
        if (joint_column[j] < 0)
          throw InputError(csv, ln, "header", "no column for joint '" + head.joints()[j].name + "' (every frame needs all " +
                                                  std::to_string(head.num_joints()) + " joint readings)");
      if (set->devices.size() > 1 && !where.count(Column::kDevice))
        throw InputError(csv, ln, "header", "no device column: " + set->path + " declares " + Names(set->devices));
      if (set->tools.size() > 1 && !where.count(Column::kTool))
        throw InputError(csv, ln, "header", "no tool column: " + set->path + " declares " + Names(set->tools));
      continue;
    }
    if (f.size() != columns.size())
      throw InputError(csv, ln, "", "expected " + std::to_string(columns.size()) + " fields (as the header at line " +
                                        std::to_string(header_line) + "), got " + std::to_string(f.size()));
    PoseMeasurement m;
    m.file = csv;
    m.line = ln;
    m.id = f[0];
    if (m.id.empty()) throw InputError(csv, ln, "id", "empty frame id");
    m.joints = Eigen::VectorXd::Zero(head.num_joints());
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), rv = Eigen::Vector3d::Zero();
    Eigen::Vector4d q = Eigen::Vector4d::Zero();
    Sigma sigma = file_sigma.value_or(Sigma{});
    for (size_t i = 1; i < f.size(); ++i) {
      const CsvColumn& c = columns[i];
      const auto pick = [&](const std::vector<PoseFrameMount>& mounts, const char* what) {
        for (size_t k = 0; k < mounts.size(); ++k)
          if (mounts[k].name == f[i]) return static_cast<int>(k);
        throw InputError(csv, ln, c.header, std::string("unknown ") + what + " '" + io::Excerpt(f[i]) + "' (declared: " +
                                                Names(mounts) + ")");
      };
      if (c.kind == Column::kDevice) {
        m.device = pick(set->devices, "device");
        continue;
      }
      if (c.kind == Column::kTool) {
        m.tool = pick(set->tools, "tool");
        continue;
      }
      std::string why;
      const auto v = io::ParseDouble(f[i], &why);
      if (!v) throw InputError(csv, ln, c.header, "expected a number, got '" + io::Excerpt(f[i]) + "' (" + why + ")");
      const double x = *v * c.scale;
      if (!(std::abs(x) <= c.max_abs))
        throw InputError(csv, ln, c.header, "'" + io::Excerpt(f[i]) + "' is beyond the physical limit (docs/limits.md)");
      switch (c.kind) {
        case Column::kJoint: m.joints[c.joint] = x; break;
        case Column::kPx: p.x() = x; break;
        case Column::kPy: p.y() = x; break;
        case Column::kPz: p.z() = x; break;
        case Column::kQw: q[0] = x; break;
        case Column::kQx: q[1] = x; break;
        case Column::kQy: q[2] = x; break;
        case Column::kQz: q[3] = x; break;
        case Column::kRx: rv.x() = x; break;
        case Column::kRy: rv.y() = x; break;
        case Column::kRz: rv.z() = x; break;
        case Column::kSigmaPosition: sigma.position = x; break;
        case Column::kSigmaAngle: sigma.angle = x; break;
        default: break;
      }
      if ((c.kind == Column::kSigmaPosition || c.kind == Column::kSigmaAngle) && !(x > 0))
        throw InputError(csv, ln, c.header, "expected a number > 0, got '" + io::Excerpt(f[i]) + "'");
    }
    m.device_from_tool.translation() = p;
    if (where.count(Column::kQw)) {
      if (const auto why = QuaternionProblem(q)) throw InputError(csv, ln, "qw, qx, qy, qz", *why);
      m.device_from_tool.linear() = QuaternionRotation(q);
    } else {
      if (const auto why = RotationVectorProblem(rv)) throw InputError(csv, ln, "rx, ry, rz", *why);
      m.device_from_tool.linear() = RotationFromVector(rv);
    }
    m.sigma_position = sigma.position;
    m.sigma_angle = sigma.angle;
    set->measurements.push_back(m);
  }
  if (columns.empty()) throw InputError(csv, ln, "", "no header line (expected id,...)");
}

}  // namespace

std::string PoseFileHeadPath(const std::string& path) {
  const YamlNode root = YamlNode::LoadFile(path);
  const auto head = root.Optional("head");
  return head ? Resolve(path, head->String()) : std::string();
}

PoseMeasurementSet LoadPoseMeasurements(const std::string& path, const Head& head) {
  const YamlNode root = YamlNode::LoadFile(path);
  root.CheckKeys({"units", "head", "devices", "tools", "sigma", "frames", "frames_csv"});
  PoseMeasurementSet set;
  set.path = path;
  set.inputs.push_back(path);
  if (const auto h = root.Optional("head")) set.head_path = Resolve(path, h->String());
  const io::FileUnits units = io::ReadUnits(root);
  set.devices = ReadMounts(root["devices"], head, units);
  set.tools = ReadMounts(root["tools"], head, units);
  std::optional<Sigma> file_sigma;
  if (const auto s = root.Optional("sigma")) file_sigma = ReadSigma(*s, units);
  const auto frames = root.Optional("frames"), csv = root.Optional("frames_csv");
  if (frames.has_value() == csv.has_value()) root.Fail("expected exactly one of frames or frames_csv");
  if (frames) {
    for (const YamlNode& fn : frames->Sequence()) set.measurements.push_back(ReadYamlFrame(fn, head, units, set, file_sigma));
  } else {
    ReadCsvFrames(Resolve(path, csv->String()), head, file_sigma, &set);
  }
  if (set.measurements.empty()) (frames ? *frames : *csv).Fail("no frames");
  std::map<std::string, int> first;
  for (const PoseMeasurement& m : set.measurements) {
    const auto [it, fresh] = first.emplace(m.id, m.line);
    if (!fresh)
      throw InputError(m.file, m.line, "id", "duplicate frame id '" + io::Excerpt(m.id) + "' (first at line " +
                                                 std::to_string(it->second) + ")");
  }
  return set;
}

namespace {

void WritePose(std::ostream& s, const Eigen::Isometry3d& p) {
  const Eigen::AngleAxisd aa(p.linear());
  const Eigen::Vector3d t = p.translation();
  s << "{rotation: {axis_angle: [" << io::ExactNumber(aa.axis().x()) << ", " << io::ExactNumber(aa.axis().y()) << ", "
    << io::ExactNumber(aa.axis().z()) << ", " << io::ExactNumber(aa.angle()) << "]}, translation: ["
    << io::ExactNumber(t.x()) << ", " << io::ExactNumber(t.y()) << ", " << io::ExactNumber(t.z()) << "]}";
}

void WriteMounts(std::ostream& s, const char* key, const std::vector<PoseFrameMount>& mounts, const Head& head) {
  s << key << ":\n";
  for (const PoseFrameMount& m : mounts) {
    s << "  " << io::YamlQuote(m.name) << ": {link: " << (m.link < 0 ? "base" : io::YamlQuote(head.links()[m.link].name));
    if (m.parent_from_frame) s << ", pose: ", WritePose(s, *m.parent_from_frame);
    if (m.known) s << ", known: true";
    s << "}\n";
  }
}

}  // namespace

std::string FormatPoseMeasurements(const PoseMeasurementSet& set, const Head& head, const std::string& head_path) {
  std::ostringstream s;
  s << "# avs pose measurements (docs/pose-measurements.md)\n";
  if (!head_path.empty()) s << "head: " << io::YamlQuote(head_path) << "\n";
  s << "units: {length: mm, angle: rad}\n";
  WriteMounts(s, "devices", set.devices, head);
  WriteMounts(s, "tools", set.tools, head);
  s << "frames:\n";
  for (const PoseMeasurement& m : set.measurements) {
    s << "  - id: " << io::YamlQuote(m.id) << "\n    joints: {";
    for (int j = 0; j < head.num_joints(); ++j)
      s << (j ? ", " : "") << io::YamlQuote(head.joints()[j].name) << ": " << io::ExactNumber(m.joints[j]);
    s << "}\n    device: " << io::YamlQuote(set.devices[m.device].name) << "\n    tool: "
      << io::YamlQuote(set.tools[m.tool].name) << "\n";
    const Eigen::Vector3d p = m.device_from_tool.translation();
    Eigen::Quaterniond q(m.device_from_tool.linear());
    if (q.w() < 0) q.coeffs() *= -1;
    s << "    position: [" << io::ExactNumber(p.x()) << ", " << io::ExactNumber(p.y()) << ", " << io::ExactNumber(p.z())
      << "]\n    quaternion: {w: " << io::ExactNumber(q.w()) << ", x: " << io::ExactNumber(q.x())
      << ", y: " << io::ExactNumber(q.y()) << ", z: " << io::ExactNumber(q.z()) << "}\n    sigma: {position: "
      << io::ExactNumber(m.sigma_position) << ", angle: " << io::ExactNumber(m.sigma_angle) << "}\n";
  }
  return s.str();
}

Eigen::Isometry3d DisturbPose(const Eigen::Isometry3d& exact, double sigma_position, double sigma_angle,
                              const Eigen::Vector3d& eta, const Eigen::Vector3d& nu) {
  Eigen::Isometry3d out = exact;
  out.linear() = exact.linear() * RotationFromVector(sigma_angle * eta);
  out.translation() += sigma_position * nu;
  return out;
}

namespace {

// Chordal mean of rigid transforms: rotations through the SVD of their sum, translations averaged.
Eigen::Isometry3d MeanPose(const std::vector<Eigen::Isometry3d>& poses) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  for (const Eigen::Isometry3d& p : poses) sum += p.linear(), t += p.translation();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d fix = Eigen::Matrix3d::Identity();
  fix(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = svd.matrixU() * fix * svd.matrixV().transpose();
  out.translation() = t / static_cast<double>(poses.size());
  return out;
}

}  // namespace

PoseStartPoses StartPoses(const Head& head, const PoseMeasurementSet& set) {
  std::vector<std::optional<Eigen::Isometry3d>> device(set.devices.size()), tool(set.tools.size());
  for (size_t d = 0; d < device.size(); ++d) device[d] = set.devices[d].parent_from_frame;
  for (size_t t = 0; t < tool.size(); ++t) tool[t] = set.tools[t].parent_from_frame;
  KinematicsData kin(head);
  for (bool changed = true; changed;) {
    changed = false;
    std::vector<std::vector<Eigen::Isometry3d>> dev_votes(device.size()), tool_votes(tool.size());
    for (const PoseMeasurement& m : set.measurements) {
      if (device[m.device].has_value() == tool[m.tool].has_value()) continue;
      ForwardKinematics(head, m.joints, nullptr, &kin);
      const int dl = set.devices[m.device].link, tl = set.tools[m.tool].link;
      if (tool[m.tool]) {
        const Eigen::Isometry3d base_from_device = BaseFromLink(kin, tl) * *tool[m.tool] * m.device_from_tool.inverse();
        dev_votes[m.device].push_back(BaseFromLink(kin, dl).inverse() * base_from_device);
      } else {
        const Eigen::Isometry3d base_from_tool = BaseFromLink(kin, dl) * *device[m.device] * m.device_from_tool;
        tool_votes[m.tool].push_back(BaseFromLink(kin, tl).inverse() * base_from_tool);
      }
    }
    for (size_t d = 0; d < device.size(); ++d)
      if (!dev_votes[d].empty()) device[d] = MeanPose(dev_votes[d]), changed = true;
    for (size_t t = 0; t < tool.size(); ++t)
      if (!tool_votes[t].empty()) tool[t] = MeanPose(tool_votes[t]), changed = true;
  }
  PoseStartPoses out;
  const auto missing = [&](const PoseFrameMount& m, const char* what) {
    return InputError(set.path, m.line, std::string(what) + "s." + m.name,
                      std::string("no start pose: give pose: for this ") + what +
                          ", or for a device or tool measured together with it");
  };
  for (size_t d = 0; d < device.size(); ++d) {
    if (!device[d]) throw missing(set.devices[d], "device");
    out.parent_from_device.push_back(*device[d]);
  }
  for (size_t t = 0; t < tool.size(); ++t) {
    if (!tool[t]) throw missing(set.tools[t], "tool");
    out.parent_from_tool.push_back(*tool[t]);
  }
  return out;
}

PoseResidualData PoseResidualFor(const Head& head, const PoseMeasurementSet& set, const PoseStartPoses& start,
                                 int i) {
  const PoseMeasurement& m = set.measurements[i];
  PoseResidualData d;
  d.head = &head;
  d.device_link = set.devices[m.device].link;
  d.parent_from_device = start.parent_from_device[m.device];
  // A device standing in the world is corrected in the base frame (like identify's static target:
  // a rotation about the first joint's axis is then one coefficient of the block, as dθ of the first
  // link is); a device on a link in its own frame, like a camera mount.
  d.device_correction = d.device_link < 0 ? PoseCorrection::kLeft : PoseCorrection::kRight;
  d.tool_link = set.tools[m.tool].link;
  d.parent_from_tool = start.parent_from_tool[m.tool];
  // A tool on the base is corrected in the base frame, like identify's static target.
  d.tool_correction = d.tool_link < 0 ? PoseCorrection::kLeft : PoseCorrection::kRight;
  d.joints = m.joints;
  d.device_from_tool = m.device_from_tool;
  d.sigma_position = m.sigma_position;
  d.sigma_angle = m.sigma_angle;
  return d;
}

}  // namespace avs
