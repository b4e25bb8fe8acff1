#include "model/io/head_file.h"

#include <Eigen/Eigenvalues>
#include <map>

#include <cmath>
#include <cstdio>
#include <map>
#include <set>

namespace avs::io {

Eigen::Vector3d ReadVector3(const YamlNode& node, double scale) {
  const std::vector<YamlNode> v = node.Sequence();
  if (v.size() != 3) node.Fail("expected a list of 3 numbers, got " + std::to_string(v.size()));
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) out[i] = scale == 1.0 ? v[i].Double() : v[i].Scaled(scale, kMaxLengthMm, "mm");
  return out;
}

Eigen::Matrix3d ReadRotation(const YamlNode& node, const FileUnits& units) {
  node.CheckKeys({"matrix", "rpy", "axis_angle"});
  const auto matrix = node.Optional("matrix"), rpy = node.Optional("rpy"), aa = node.Optional("axis_angle");
  if ((matrix ? 1 : 0) + (rpy ? 1 : 0) + (aa ? 1 : 0) != 1)
    node.Fail("give exactly one of matrix, rpy or axis_angle");
  Eigen::Matrix3d r;
  if (matrix) {
    const std::vector<YamlNode> rows = matrix->Sequence();
    if (rows.size() != 3) matrix->Fail("expected 3 rows");
    for (int i = 0; i < 3; ++i) r.row(i) = ReadVector3(rows[i], 1.0).transpose();
    if (!((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < 1e-6) || !(r.determinant() > 0))
      matrix->Fail("not a rotation matrix (rows must be orthonormal with determinant +1, to 1e-6)");
    // Re-orthonormalise what is within tolerance.
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
    r = svd.matrixU() * svd.matrixV().transpose();
  } else if (rpy) {
    const std::vector<YamlNode> v = rpy->Sequence();
    if (v.size() != 3) rpy->Fail("expected a list of 3 numbers, got " + std::to_string(v.size()));
    const Eigen::Vector3d a(v[0].Angle(units), v[1].Angle(units), v[2].Angle(units));
    r = (Eigen::AngleAxisd(a.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(a.y(), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(a.x(), Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
  } else {
    const std::vector<YamlNode> v = aa->Sequence();
    if (v.size() != 4) aa->Fail("expected [x, y, z, angle]");
    Eigen::Vector3d axis(v[0].Double(), v[1].Double(), v[2].Double());
    if (!(axis.norm() > 0)) aa->Fail("the axis must not be zero");
    if (!std::isfinite(axis.norm())) aa->Fail("the axis is too long to normalise");
    r = Eigen::AngleAxisd(v[3].Angle(units), axis.normalized()).toRotationMatrix();
  }
  return r;
}

Eigen::Isometry3d ReadPose(const YamlNode& n, const FileUnits& units) {
  n.CheckKeys({"rotation", "translation"});
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = ReadRotation(n["rotation"], units);
  t.translation() = ReadVector3(n["translation"], units.length.millimetres);
  return t;
}

std::string YamlQuote(const std::string& s) {
  // Control characters are escaped too: YAML folds a raw line break in a quoted scalar into a
  // space, so a name holding one would not read back. UTF-8 bytes pass through unchanged.
  std::string out = "\"";
  for (char c : s) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

namespace {

struct RawLink {
  Link link;
  std::string parent_name;
  YamlNode node;
};

// as_built.target: {pose: {rotation, translation}, sigma: {tx, ty, tz, rx, ry, rz}} in the file's
// units; a σ key left out is a parameter the data could not determine.
// sigma: {tx, ty, tz, rx, ry, rz} of a pose correction in the file's units; a key left out: NaN.
Eigen::Matrix<double, 6, 1> ReadPoseSigma(const std::optional<YamlNode>& s, const FileUnits& units) {
  Eigen::Matrix<double, 6, 1> sigma = Eigen::Matrix<double, 6, 1>::Constant(std::nan(""));
  if (!s) return sigma;
  static const char* kKeys[6] = {"tx", "ty", "tz", "rx", "ry", "rz"};
  s->CheckKeys({kKeys[0], kKeys[1], kKeys[2], kKeys[3], kKeys[4], kKeys[5]});
  for (int i = 0; i < 6; ++i)
    if (auto v = s->Optional(kKeys[i])) sigma[i] = v->NonNegative() * (i < 3 ? units.length.millimetres : units.angle.radians);
  return sigma;
}

AsBuiltTarget ReadAsBuiltTarget(const YamlNode& n, const FileUnits& units) {
  n.CheckKeys({"pose", "sigma"});
  AsBuiltTarget t;
  t.base_from_target = ReadPose(n["pose"], units);
  t.sigma = ReadPoseSigma(n.Optional("sigma"), units);
  return t;
}

// as_built.targets: [{name, link: base | a link, pose, sigma}, ...] (AsBuiltTargetPose).
std::vector<AsBuiltTargetPose> ReadAsBuiltTargets(const YamlNode& n, const FileUnits& units, const Head& head) {
  std::vector<AsBuiltTargetPose> out;
  std::set<std::string> names;
  for (const YamlNode& e : n.Sequence()) {
    e.CheckKeys({"name", "link", "pose", "sigma"});
    AsBuiltTargetPose t;
    t.name = e["name"].String();
    if (!names.insert(t.name).second) e["name"].Fail("target '" + t.name + "' given twice");
    const std::string link = e["link"].String();
    if (link != "base") {
      t.link = head.FindLink(link);
      if (t.link < 0) e["link"].Fail("unknown link '" + link + "' (a link of this head, or 'base' for a static target)");
    }
    t.pose = ReadPose(e["pose"], units);
    t.sigma = ReadPoseSigma(e.Optional("sigma"), units);
    out.push_back(t);
  }
  return out;
}

// as_built.intrinsics: per camera {estimated, width, height, fx: {value, sigma}, ...}; pixels and
// unitless coefficients (no file units apply). A held camera (estimated: false) has no σ.
std::vector<AsBuiltIntrinsics> ReadAsBuiltIntrinsics(const YamlNode& n, const Head& head) {
  std::vector<AsBuiltIntrinsics> out(head.num_cameras());
  std::vector<bool> seen(head.num_cameras(), false);
  for (const auto& [cname, cn] : n.Map()) {
    const int c = head.FindCamera(cname);
    if (c < 0) cn.Fail("unknown camera '" + cname + "'");
    if (seen[c]) cn.Fail("camera '" + cname + "' given twice");
    seen[c] = true;
    cn.CheckKeys({"estimated", "width", "height", "fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"});
    AsBuiltIntrinsics& k = out[c];
    k.estimated = cn["estimated"].Bool();
    const long w = cn["width"].Int(), h = cn["height"].Int();
    if (w < 1 || w > 100000) cn["width"].Fail("expected an image width of 1 to 100000 px");
    if (h < 1 || h > 100000) cn["height"].Fail("expected an image height of 1 to 100000 px");
    k.width = static_cast<int>(w), k.height = static_cast<int>(h);
    for (int i = 0; i < kAsBuiltIntrinsicsSize; ++i) {
      const YamlNode p = cn[AsBuiltIntrinsicsName(i)];
      p.CheckKeys({"value", "sigma"});
      k.values[i] = i < 2 ? p["value"].Positive() : p["value"].Double();
      if (auto s = p.Optional("sigma")) {
        if (!k.estimated) s->Fail("a held parameter (estimated: false) has no sigma");
        k.sigma[i] = s->NonNegative();
      }
    }
  }
  for (int c = 0; c < head.num_cameras(); ++c)
    if (!seen[c]) n.Fail("no intrinsics for camera '" + head.cameras()[c].name + "'");
  return out;
}

}  // namespace

const char* AsBuiltIntrinsicsName(int i) {
  static const char* kNames[kAsBuiltIntrinsicsSize] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  return i >= 0 && i < kAsBuiltIntrinsicsSize ? kNames[i] : "?";
}

Head HeadFile::ModelForUse() const {
  if (!as_built) return head;
  return head.WithErrors(as_built->link_errors, as_built->mounts);
}

std::string HeadFile::ModelDescription() const {
  if (!as_built) return "head: " + path + " (nominal: it has no as_built block)";
  return "head: " + path + " is an as-built head: nominal + identified link errors" +
         (as_built->mounts.empty() ? std::string(" (mounts nominal)") : std::string(" + identified mounts")) +
         (as_built->source.empty() ? std::string() : "; " + as_built->source);
}

SweepDomain ReadStudy(const YamlNode& study, const Head& head, const FileUnits& units) {
  study.CheckKeys({"image_points", "image_grid", "workspace_points", "workspace_grid", "gaze_distances",
                   "field_of_view", "depth_range", "metric", "axes", "fixed", "path_steps", "kind"});
  SweepDomain d;
  d.base_joints = Eigen::VectorXd::Zero(head.num_joints());
  const double lu = units.length.millimetres, au = units.angle.radians;
  // [min, max, count] → count values from min to max (length unit).
  auto range = [&](const YamlNode& n) {
    const std::vector<YamlNode> r = n.Sequence();
    if (r.size() != 3) n.Fail("expected [min, max, count]");
    const double lo = r[0].Double() * lu, hi = r[1].Double() * lu;
    const long count = r[2].Int();
    if (hi < lo) n.Fail("min above max");
    if (count < 1 || count > 1000) r[2].Fail("count must be 1 to 1000");
    std::vector<double> v;
    for (long i = 0; i < count; ++i) v.push_back(count == 1 ? lo : lo + (hi - lo) * i / (count - 1));
    return v;
  };
  // Study points: exactly one kind.
  const char* kinds[] = {"image_points", "image_grid", "workspace_points", "workspace_grid", "gaze_distances"};
  int given = 0;
  for (const char* k : kinds) given += study.Has(k) ? 1 : 0;
  if (given != 1)
    study.Fail("give exactly one kind of study point: image_points or image_grid (the paper's (u, v) in every "
               "camera), workspace_points or workspace_grid (base-frame points), or gaze_distances (along the "
               "cyclopean ray)");
  if (auto pts = study.Optional("image_points")) {
    for (const YamlNode& p : pts->Sequence()) {
      const std::vector<YamlNode> uv = p.Sequence();
      if (uv.size() != 2) p.Fail("expected [u, v]");
      d.image_points.emplace_back(uv[0].Double() * lu, uv[1].Double() * lu);
    }
    if (d.image_points.empty()) pts->Fail("at least one image point is needed");
  } else if (auto g = study.Optional("image_grid")) {
    g->CheckKeys({"u", "v"});
    for (double u : range((*g)["u"]))
      for (double v : range((*g)["v"])) d.image_points.emplace_back(u, v);
  } else if (auto w = study.Optional("workspace_points")) {
    d.point_kind = StudyPointKind::kWorkspace;
    for (const YamlNode& p : w->Sequence()) d.workspace_points.push_back(ReadVector3(p, lu));
    if (d.workspace_points.empty()) w->Fail("at least one point is needed");
  } else if (auto wg = study.Optional("workspace_grid")) {
    d.point_kind = StudyPointKind::kWorkspace;
    wg->CheckKeys({"x", "y", "z"});
    const std::vector<double> xs = range((*wg)["x"]), ys = range((*wg)["y"]), zs = range((*wg)["z"]);
    if (xs.size() * ys.size() * zs.size() > 1000000) wg->Fail("more than 1000000 points");
    for (double x : xs)
      for (double y : ys)
        for (double z : zs) d.workspace_points.emplace_back(x, y, z);
  } else {
    const YamlNode gd = study["gaze_distances"];
    d.point_kind = StudyPointKind::kGaze;
    for (const YamlNode& v : gd.Sequence()) d.gaze_distances.push_back(v.Positive() * lu);
    if (d.gaze_distances.empty()) gd.Fail("at least one distance is needed");
  }
  if (auto fov = study.Optional("field_of_view")) {
    if (d.point_kind == StudyPointKind::kImage)
      fov->Fail("a field of view applies to task-space points (workspace_*, gaze_distances); image points are "
                "on the image plane already");
    const std::vector<YamlNode> h = fov->Sequence();
    if (h.size() != 2) fov->Fail("expected [half-angle x, half-angle y] (angle unit)");
    d.half_angle_x = h[0].Positive() * au;
    d.half_angle_y = h[1].Positive() * au;
    if (d.half_angle_x >= M_PI / 2 || d.half_angle_y >= M_PI / 2) fov->Fail("half-angles must be below 90 degrees");
  }
  if (auto dr = study.Optional("depth_range")) {
    const std::vector<YamlNode> r = dr->Sequence();
    if (r.size() != 2) dr->Fail("expected [min, max] (length unit; max 0: no upper limit)");
    d.min_range = r[0].Double() * lu;
    d.max_range = r[1].Double() * lu;
    if (d.min_range < 0 || d.max_range < 0) dr->Fail("ranges must not be negative");
    if (d.max_range > 0 && d.max_range <= d.min_range) dr->Fail("max must be above min");
  }
  if (auto m = study.Optional("metric")) {
    if (m->IsMap()) {
      m->CheckKeys({"working_distance"});
      d.metric = ErrorMetric::kWorkingDistance;
      d.working_distance = (*m)["working_distance"].Positive() * lu;
    } else {
      const std::string s = m->String();
      if (s == "relative")
        d.metric = ErrorMetric::kRelative;
      else if (s == "absolute")
        d.metric = ErrorMetric::kAbsolute;
      else
        m->Fail("expected relative, absolute or {working_distance: D}, got '" + s + "'");
    }
  }
  if (auto k = study.Optional("kind")) {
    const std::string s = k->String();
    if (s == "grid")
      d.kind = SweepDomain::Kind::kGrid;
    else if (s == "path")
      d.kind = SweepDomain::Kind::kPath;
    else
      k->Fail("expected grid or path, got '" + s + "'");
  }
  if (auto ps = study.Optional("path_steps")) {
    const long n = ps->Int();
    if (n < 2 || n > 10000000) ps->Fail("expected 2 to 10000000");
    d.path_steps = static_cast<int>(n);
  }
  std::set<int> moved;
  for (const YamlNode& an : study["axes"].Sequence()) {
    an.CheckKeys({"name", "joints", "min", "max", "step"});
    SweepAxis a;
    a.name = an["name"].String();
    bool any_prismatic = false, any_revolute = false;
    double lo = -INFINITY, hi = INFINITY;
    for (const auto& [jname, coef] : an["joints"].Map()) {
      const int j = head.FindJoint(jname);
      if (j < 0) coef.Fail("unknown joint '" + jname + "'");
      if (moved.count(j)) coef.Fail("joint '" + jname + "' is already moved by another axis");
      const double c = coef.Double();
      if (c == 0) coef.Fail("the coefficient must not be zero");
      moved.insert(j);
      a.joints.emplace_back(j, c);
      const Joint& joint = head.joints()[j];
      (joint.type == JointType::kRevolute ? any_revolute : any_prismatic) = true;
      const double l = joint.lower / c, h = joint.upper / c;
      lo = std::max(lo, std::min(l, h));
      hi = std::min(hi, std::max(l, h));
    }
    if (a.joints.empty()) an["joints"].Fail("an axis must move at least one joint");
    if (any_revolute && any_prismatic) an["joints"].Fail("an axis cannot mix revolute and prismatic joints");
    a.angular = any_revolute;
    const double scale = a.angular ? au : lu;
    a.lower = an.Has("min") ? an["min"].Double() * scale : lo;
    a.upper = an.Has("max") ? an["max"].Double() * scale : hi;
    if (a.upper < a.lower) an.Fail("min is above max");
    const double eps = 1e-9 * std::max(1.0, std::max(std::abs(lo), std::abs(hi)));
    if (a.lower < lo - eps || a.upper > hi + eps)
      an.Fail("the axis range leaves the joint limits of the joints it moves");
    a.step = an["step"].Positive() * scale;
    d.axes.push_back(a);
  }
  if (auto fixed = study.Optional("fixed")) {
    for (const auto& [jname, value] : fixed->Map()) {
      const int j = head.FindJoint(jname);
      if (j < 0) value.Fail("unknown joint '" + jname + "'");
      if (moved.count(j)) value.Fail("joint '" + jname + "' is moved by an axis; it cannot also be fixed");
      const Joint& joint = head.joints()[j];
      const double v = value.Double() * (joint.type == JointType::kRevolute ? au : lu);
      if (v < joint.lower - 1e-12 || v > joint.upper + 1e-12) value.Fail("outside the joint's limits");
      d.base_joints[j] = v;
      moved.insert(j);
    }
  }
  for (int j = 0; j < head.num_joints(); ++j) {
    if (!moved.count(j))
      study.Fail("joint '" + head.joints()[j].name + "' is neither moved by an axis nor fixed (add it to 'fixed')");
  }
  return d;
}

namespace {
// A covariance read from a file must be symmetric and positive semi-definite (up to rounding).
void CheckCovariance(const YamlNode& node, const Eigen::MatrixXd& c) {
  const double scale = std::max(1e-300, c.cwiseAbs().maxCoeff());
  if (!c.allFinite()) node.Fail("covariance: not every entry is a finite number");
  if ((c - c.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) node.Fail("covariance: not symmetric");
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (c + c.transpose()), Eigen::EigenvaluesOnly);
  if (c.size() && eig.eigenvalues().minCoeff() < -1e-9 * scale) node.Fail("covariance: not positive semi-definite");
}

// A square covariance written as rows, checked as above.
Eigen::MatrixXd ReadCovariance(const YamlNode& node, const std::vector<YamlNode>& rows) {
  const int size = static_cast<int>(rows.size());
  Eigen::MatrixXd c(size, size);
  for (int i = 0; i < size; ++i) {
    const std::vector<YamlNode> row = rows[i].Sequence();
    if (static_cast<int>(row.size()) != size) rows[i].Fail("wrong row length");
    for (int j = 0; j < size; ++j) c(i, j) = row[j].Double();
  }
  CheckCovariance(node, c);
  return c;
}
}  // namespace

HeadFile ParseHeadFile(const YamlNode& root) {
  root.CheckKeys({"name", "description", "units", "joints", "links", "cameras", "targets", "study", "as_built"});
  const FileUnits units = ReadUnits(root);
  const double lu = units.length.millimetres, au = units.angle.radians;

  std::vector<Joint> joints;
  std::map<std::string, int> joint_index;
  for (const YamlNode& jn : root["joints"].Sequence()) {
    jn.CheckKeys({"name", "type", "min", "max"});
    Joint j;
    j.name = jn["name"].String();
    if (joint_index.count(j.name)) jn["name"].Fail("duplicate joint name '" + j.name + "'");
    const std::string type = jn["type"].String();
    if (type == "revolute")
      j.type = JointType::kRevolute;
    else if (type == "prismatic")
      j.type = JointType::kPrismatic;
    else
      jn["type"].Fail("expected revolute or prismatic, got '" + type + "'");
    const bool angular = j.type == JointType::kRevolute;
    j.lower = jn["min"].Quantity(units, angular);
    j.upper = jn["max"].Quantity(units, angular);
    if (j.lower > j.upper) jn.Fail("joint limits reversed: min is above max");
    joint_index[j.name] = static_cast<int>(joints.size());
    joints.push_back(j);
  }

  std::vector<RawLink> raw;
  std::map<std::string, int> raw_index;
  for (const YamlNode& ln : root["links"].Sequence()) {
    ln.CheckKeys({"name", "parent", "joint", "theta", "d", "r", "alpha"});
    RawLink r{Link{}, "", ln};
    r.link.name = ln["name"].String();
    if (r.link.name == "base") ln["name"].Fail("'base' is reserved for the world frame");
    if (raw_index.count(r.link.name)) ln["name"].Fail("duplicate link name '" + r.link.name + "'");
    r.parent_name = ln["parent"].String();
    const std::string jn = ln["joint"].String();
    if (jn == "none") {
      r.link.joint = -1;
    } else {
      auto it = joint_index.find(jn);
      if (it == joint_index.end()) ln["joint"].Fail("unknown joint '" + jn + "' (or 'none' for a fixed link)");
      r.link.joint = it->second;
    }
    r.link.nominal.theta = ln["theta"].Angle(units);
    r.link.nominal.d = ln["d"].Length(units);
    r.link.nominal.r = ln["r"].Length(units);
    r.link.nominal.alpha = ln["alpha"].Angle(units);
    raw_index[r.link.name] = static_cast<int>(raw.size());
    raw.push_back(r);
  }
  // A head without links is a camera or a rig of cameras on the base (`avs calibrate`).
  bool all_on_base = true;
  for (const YamlNode& cn : root["cameras"].Sequence()) all_on_base &= cn["link"].String() == "base";
  if (raw.empty() && !all_on_base)
    root["links"].Fail("a head needs at least one link (a head without links has every camera on link: base)");
  // Parents, then a topological order (a cycle or an unknown parent is an error).
  for (const RawLink& r : raw) {
    if (r.parent_name != "base" && !raw_index.count(r.parent_name))
      r.node["parent"].Fail("unknown parent link '" + r.parent_name + "' (or 'base')");
    if (r.parent_name == r.link.name) r.node["parent"].Fail("a link cannot be its own parent");
  }
  std::vector<int> order;
  std::vector<int> state(raw.size(), 0);  // 0 new, 1 visiting, 2 done
  std::function<void(int)> visit = [&](int i) {
    if (state[i] == 2) return;
    if (state[i] == 1) raw[i].node["parent"].Fail("the links form a cycle through '" + raw[i].link.name + "'");
    state[i] = 1;
    if (raw[i].parent_name != "base") visit(raw_index[raw[i].parent_name]);
    state[i] = 2;
    order.push_back(i);
  };
  for (size_t i = 0; i < raw.size(); ++i) visit(static_cast<int>(i));
  std::vector<int> new_index(raw.size());
  for (size_t k = 0; k < order.size(); ++k) new_index[order[k]] = static_cast<int>(k);
  std::vector<Link> links;
  for (int i : order) {
    Link l = raw[i].link;
    l.parent = raw[i].parent_name == "base" ? -1 : new_index[raw_index[raw[i].parent_name]];
    links.push_back(l);
  }

  std::vector<Camera> cameras;
  std::set<std::string> camera_names;
  for (const YamlNode& cn : root["cameras"].Sequence()) {
    cn.CheckKeys({"name", "link", "focal_length", "mount"});
    Camera c;
    c.name = cn["name"].String();
    if (!camera_names.insert(c.name).second) cn["name"].Fail("duplicate camera name '" + c.name + "'");
    const std::string ln = cn["link"].String();
    if (ln == "base") {
      c.link = -1;  // a static camera: its mount is base_from_camera
    } else {
      auto it = raw_index.find(ln);
      if (it == raw_index.end()) cn["link"].Fail("unknown link '" + ln + "' (or 'base' for a static camera)");
      c.link = new_index[it->second];
    }
    {
      const YamlNode f = cn["focal_length"];
      c.focal_length = f.Length(units, Sign::kPositive);
      if (c.focal_length < kMinFocalLengthMm || c.focal_length > kMaxFocalLengthMm)
        f.Fail("a focal length must be 0.001 mm to 100 m (docs/limits.md), got " + Excerpt(f.String()) + " " +
               units.length.name);
    }
    c.link_from_camera = ReadPose(cn["mount"], units);
    cameras.push_back(c);
  }
  if (cameras.empty()) root["cameras"].Fail("a head needs at least one camera");

  // Targets (issue 13): which link carries which target, fixed in the world, or moved by hand.
  std::vector<TargetMount> targets;
  std::set<std::string> target_names;
  if (auto tl = root.Optional("targets")) {
    for (const YamlNode& tn : tl->Sequence()) {
      tn.CheckKeys({"name", "link", "mount"});
      TargetMount t;
      t.name = tn["name"].String();
      if (!target_names.insert(t.name).second) tn["name"].Fail("duplicate target name '" + t.name + "'");
      const std::string ln = tn["link"].String();
      if (ln == "base") {
        t.placement = TargetPlacement::kStatic;
      } else if (ln == "moving") {
        t.placement = TargetPlacement::kFree;
        if (tn.Optional("mount")) tn["mount"].Fail("a moving target has no mount (its pose is unknown in every frame)");
      } else {
        auto it = raw_index.find(ln);
        if (it == raw_index.end())
          tn["link"].Fail("unknown link '" + ln + "' (a link of this head, 'base' for a target fixed in the world, or "
                          "'moving' for one moved by hand between frames)");
        t.placement = TargetPlacement::kOnLink;
        t.link = new_index[it->second];
        if (!tn.Optional("mount")) tn.Fail("a target on link '" + ln + "' needs its mount (the target frame in the link frame)");
      }
      if (auto m = tn.Optional("mount")) t.link_from_target = ReadPose(*m, units);
      targets.push_back(t);
    }
  }

  const std::string name = root["name"].String();
  HeadFile out{root.file(), Head(name, joints, links, cameras, targets), units, std::nullopt, std::nullopt};
  if (auto study = root.Optional("study")) out.study = ReadStudy(*study, out.head, units);
  if (auto ab = root.Optional("as_built")) {
    AsBuiltBlock b;
    ab->CheckKeys({"source", "link_errors", "mounts", "covariance", "target", "targets", "intrinsics", "combinations",
                   "estimable_covariance", "noise"});
    const Head& head = out.head;
    b.link_errors = Eigen::VectorXd::Zero(head.num_errors());
    b.link_error_sigma = Eigen::VectorXd::Constant(head.num_errors(), std::nan(""));
    b.determined.assign(head.num_errors(), false);
    b.weak.assign(head.num_errors(), "");
    if (auto s = ab->Optional("source")) b.source = s->String();
    for (const auto& [lname, errs] : (*ab)["link_errors"].Map()) {
      const int l = head.FindLink(lname);
      if (l < 0) errs.Fail("unknown link '" + lname + "'");
      errs.CheckKeys({"dtheta", "dd", "dr", "dalpha"});
      for (int p = 0; p < 4; ++p) {
        const YamlNode e = errs[DhErrorName(p)];
        e.CheckKeys({"value", "sigma", "determined", "weak"});
        const double scale = DhIsAngular(p) ? au : lu;
        b.link_errors[4 * l + p] = e["value"].Double() * scale;
        b.determined[4 * l + p] = e["determined"].Bool();
        if (b.determined[4 * l + p]) b.link_error_sigma[4 * l + p] = e["sigma"].NonNegative() * scale;
        if (auto w = e.Optional("weak")) b.weak[4 * l + p] = w->String();
      }
    }
    if (auto m = ab->Optional("mounts")) {
      b.mounts.resize(head.num_cameras());
      for (int c = 0; c < head.num_cameras(); ++c) b.mounts[c] = head.cameras()[c].link_from_camera;
      for (const auto& [cname, mn] : m->Map()) {
        const int c = head.FindCamera(cname);
        if (c < 0) mn.Fail("unknown camera '" + cname + "'");
        b.mounts[c] = ReadPose(mn, units);
      }
    }
    if (auto t = ab->Optional("target")) b.target = ReadAsBuiltTarget(*t, units);
    if (auto t = ab->Optional("targets")) b.targets = ReadAsBuiltTargets(*t, units, head);
    if (auto in = ab->Optional("intrinsics")) b.intrinsics = ReadAsBuiltIntrinsics(*in, head);
    if (auto cov = ab->Optional("covariance")) {
      // Rows in internal units (rad, mm): the link errors (model/head.h order), optionally followed
      // by each camera's mount correction (tx, ty, tz, rx, ry, rz; right-multiplied, camera frame).
      const std::vector<YamlNode> rows = cov->Sequence();
      const int ne = head.num_errors(), nm = ne + 6 * head.num_cameras();
      const int size = static_cast<int>(rows.size());
      if (size != ne && size != nm)
        cov->Fail("expected " + std::to_string(ne) + " rows (link errors) or " + std::to_string(nm) +
                  " (link errors and mounts)");
      b.covariance = ReadCovariance(*cov, rows);
    }
    // Estimable combinations (internal units, like the covariance): terms by link-error label.
    if (auto combos = ab->Optional("combinations")) {
      std::map<std::string, int> index;
      for (int k = 0; k < head.num_errors(); ++k) index[head.ErrorLabel(k)] = k;
      for (const YamlNode& c : combos->Sequence()) {
        c.CheckKeys({"terms", "value", "sigma"});
        LinkCombination lc;
        for (const auto& [label, coef] : c["terms"].Map()) {
          const auto it = index.find(label);
          if (it == index.end()) coef.Fail("unknown link error '" + label + "'");
          lc.terms.emplace_back(it->second, coef.Double());
        }
        if (lc.terms.empty()) c["terms"].Fail("a combination needs at least one term");
        lc.value = c["value"].Double();
        lc.sigma = c["sigma"].Positive();
        b.combinations.push_back(lc);
      }
    }
    int measured = 0;
    for (bool d : b.determined) measured += d;
    if (auto ec = ab->Optional("estimable_covariance")) {
      const std::vector<YamlNode> rows = ec->Sequence();
      const int size = static_cast<int>(rows.size());
      if (size != measured + static_cast<int>(b.combinations.size()))
        ec->Fail("expected " + std::to_string(measured + b.combinations.size()) +
                 " rows (the measured link errors, then the combinations)");
      b.estimable_covariance = ReadCovariance(*ec, rows);
    } else if (!b.combinations.empty()) {
      ab->Fail("combinations given without estimable_covariance");
    }
    if (auto nz = ab->Optional("noise")) {
      nz->CheckKeys({"trusted", "note"});
      b.noise_trusted = (*nz)["trusted"].Bool();
      if (auto note = nz->Optional("note")) b.noise = note->String();
    }
    out.as_built = b;
  }
  return out;
}

HeadFile LoadHeadFile(const std::string& path) { return ParseHeadFile(YamlNode::LoadFile(path)); }

}  // namespace avs::io
