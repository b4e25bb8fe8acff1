#include "model/io/head_file.h"

#include <Eigen/Eigenvalues>
#include <map>

#include <cmath>
#include <map>
#include <set>

namespace avs::io {

Eigen::Vector3d ReadVector3(const YamlNode& node, double scale) {
  const std::vector<YamlNode> v = node.Sequence();
  if (v.size() != 3) node.Fail("expected a list of 3 numbers, got " + std::to_string(v.size()));
  return Eigen::Vector3d(v[0].Double(), v[1].Double(), v[2].Double()) * scale;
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
    const Eigen::Vector3d a = ReadVector3(*rpy, units.angle.radians);
    r = (Eigen::AngleAxisd(a.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(a.y(), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(a.x(), Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
  } else {
    const std::vector<YamlNode> v = aa->Sequence();
    if (v.size() != 4) aa->Fail("expected [x, y, z, angle]");
    Eigen::Vector3d axis(v[0].Double(), v[1].Double(), v[2].Double());
    if (!(axis.norm() > 0)) aa->Fail("the axis must not be zero");
    r = Eigen::AngleAxisd(v[3].Double() * units.angle.radians, axis.normalized()).toRotationMatrix();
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
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

namespace {

struct RawLink {
  Link link;
  std::string parent_name;
  YamlNode node;
};

}  // namespace

SweepDomain ReadStudy(const YamlNode& study, const Head& head, const FileUnits& units) {
  study.CheckKeys({"image_points", "image_grid", "axes", "fixed", "path_steps", "kind"});
  SweepDomain d;
  d.base_joints = Eigen::VectorXd::Zero(head.num_joints());
  const double lu = units.length.millimetres, au = units.angle.radians;
  // Image points.
  if (study.Has("image_points") == study.Has("image_grid"))
    study.Fail("give exactly one of image_points (a list of [u, v]) or image_grid");
  if (auto pts = study.Optional("image_points")) {
    for (const YamlNode& p : pts->Sequence()) {
      const std::vector<YamlNode> uv = p.Sequence();
      if (uv.size() != 2) p.Fail("expected [u, v]");
      d.image_points.emplace_back(uv[0].Double() * lu, uv[1].Double() * lu);
    }
    if (d.image_points.empty()) pts->Fail("at least one image point is needed");
  } else {
    const YamlNode g = study["image_grid"];
    g.CheckKeys({"u", "v"});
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
    for (double u : range(g["u"]))
      for (double v : range(g["v"])) d.image_points.emplace_back(u, v);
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
}  // namespace

HeadFile ParseHeadFile(const YamlNode& root) {
  root.CheckKeys({"name", "description", "units", "joints", "links", "cameras", "study", "as_built"});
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
    const double scale = j.type == JointType::kRevolute ? au : lu;
    j.lower = jn["min"].Double() * scale;
    j.upper = jn["max"].Double() * scale;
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
    r.link.nominal.theta = ln["theta"].Double() * au;
    r.link.nominal.d = ln["d"].Double() * lu;
    r.link.nominal.r = ln["r"].Double() * lu;
    r.link.nominal.alpha = ln["alpha"].Double() * au;
    raw_index[r.link.name] = static_cast<int>(raw.size());
    raw.push_back(r);
  }
  if (raw.empty()) root["links"].Fail("a head needs at least one link");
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
    auto it = raw_index.find(ln);
    if (it == raw_index.end()) cn["link"].Fail("unknown link '" + ln + "'");
    c.link = new_index[it->second];
    c.focal_length = cn["focal_length"].Positive() * lu;
    c.link_from_camera = ReadPose(cn["mount"], units);
    cameras.push_back(c);
  }
  if (cameras.empty()) root["cameras"].Fail("a head needs at least one camera");

  const std::string name = root["name"].String();
  HeadFile out{root.file(), Head(name, joints, links, cameras), units, std::nullopt, std::nullopt};
  if (auto study = root.Optional("study")) out.study = ReadStudy(*study, out.head, units);
  if (auto ab = root.Optional("as_built")) {
    AsBuiltBlock b;
    ab->CheckKeys({"source", "link_errors", "mounts", "covariance", "combinations", "estimable_covariance", "noise"});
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
    if (auto cov = ab->Optional("covariance")) {
      // Rows in internal units (rad, mm): the link errors (model/head.h order), optionally followed
      // by each camera's mount correction (tx, ty, tz, rx, ry, rz; right-multiplied, camera frame).
      const std::vector<YamlNode> rows = cov->Sequence();
      const int ne = head.num_errors(), nm = ne + 6 * head.num_cameras();
      const int size = static_cast<int>(rows.size());
      if (size != ne && size != nm)
        cov->Fail("expected " + std::to_string(ne) + " rows (link errors) or " + std::to_string(nm) +
                  " (link errors and mounts)");
      b.covariance.resize(size, size);
      for (int i = 0; i < size; ++i) {
        const std::vector<YamlNode> row = rows[i].Sequence();
        if (static_cast<int>(row.size()) != size) rows[i].Fail("wrong row length");
        for (int j = 0; j < size; ++j) b.covariance(i, j) = row[j].Double();
      }
      CheckCovariance(*cov, b.covariance);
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
      b.estimable_covariance.resize(size, size);
      for (int i = 0; i < size; ++i) {
        const std::vector<YamlNode> row = rows[i].Sequence();
        if (static_cast<int>(row.size()) != size) rows[i].Fail("wrong row length");
        for (int j = 0; j < size; ++j) b.estimable_covariance(i, j) = row[j].Double();
      }
      CheckCovariance(*ec, b.estimable_covariance);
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
