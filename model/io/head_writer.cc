#include "model/io/head_writer.h"

#include "model/io/parse_number.h"
#include "model/io/yaml_node.h"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace avs::io {

namespace {

// The one shortest round-trip number format of model/io (parse_number.h).
std::string Num(double v) { return ExactNumber(v); }

// A pose as ReadPose reads it: rotation matrix rows, translation in the file's length unit.
void WritePose(std::ostringstream& s, const char* indent, const Eigen::Isometry3d& pose, const FileUnits& units) {
  const Eigen::Matrix3d r = pose.linear();
  const Eigen::Vector3d t = pose.translation() / units.length.millimetres;
  s << indent << "rotation: {matrix: [";
  for (int i = 0; i < 3; ++i)
    s << (i ? ", " : "") << "[" << Num(r(i, 0)) << ", " << Num(r(i, 1)) << ", " << Num(r(i, 2)) << "]";
  s << "]}\n" << indent << "translation: [" << Num(t.x()) << ", " << Num(t.y()) << ", " << Num(t.z()) << "]\n";
}

// sigma of a pose correction as ReadPoseSigma reads it: {tx: ..., rz: ...}, NaN keys left out.
void WritePoseSigma(std::ostringstream& s, const Eigen::Matrix<double, 6, 1>& sigma, const FileUnits& units) {
  static const char* kKeys[6] = {"tx", "ty", "tz", "rx", "ry", "rz"};
  s << "{";
  bool first = true;
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(sigma[i])) continue;
    const double scale = i < 3 ? units.length.millimetres : units.angle.radians;
    s << (first ? "" : ", ") << kKeys[i] << ": " << Num(sigma[i] / scale);
    first = false;
  }
  s << "}\n";
}

}  // namespace

std::string FormatAsBuiltBlock(const Head& head, const FileUnits& units, const AsBuiltBlock& b) {
  if (b.link_errors.size() != head.num_errors()) throw std::invalid_argument("as-built block: wrong number of link errors");
  std::ostringstream s;
  s << "\nas_built:\n";
  s << "  # Written by avs identify. Values and sigma in the file's units (" << units.length.name << ", "
    << units.angle.name << "); determined: false: the data could not measure it (no sigma).\n";
  s << "  source: " << YamlQuote(b.source) << "\n";
  s << "  link_errors:\n";
  for (int l = 0; l < head.num_links(); ++l) {
    s << "    " << YamlQuote(head.links()[l].name) << ":\n";
    for (int p = 0; p < 4; ++p) {
      const int k = 4 * l + p;
      const double scale = DhIsAngular(p) ? units.angle.radians : units.length.millimetres;
      const bool det = k < static_cast<int>(b.determined.size()) && b.determined[k];
      s << "      " << DhErrorName(p) << ": {value: " << Num(b.link_errors[k] / scale);
      if (det && std::isfinite(b.link_error_sigma[k])) s << ", sigma: " << Num(b.link_error_sigma[k] / scale);
      s << ", determined: " << (det && std::isfinite(b.link_error_sigma[k]) ? "true" : "false");
      if (!det && k < static_cast<int>(b.weak.size()) && !b.weak[k].empty()) s << ", weak: " << YamlQuote(b.weak[k]);
      s << "}\n";
    }
  }
  if (!b.mounts.empty()) {
    s << "  mounts:\n";
    for (int c = 0; c < head.num_cameras(); ++c) {
      s << "    " << YamlQuote(head.cameras()[c].name) << ":\n";
      WritePose(s, "      ", b.mounts[c], units);
    }
  }
  if (b.target) {
    s << "  # base_from_target (the target frame in the base frame) as identified; sigma of its correction\n"
         "  # D(t, w) left-multiplied, base frame: tx, ty, tz in " << units.length.name << ", rx, ry, rz in "
      << units.angle.name << " (a key left out: not determined)\n";
    s << "  target:\n    pose:\n";
    WritePose(s, "      ", b.target->base_from_target, units);
    s << "    sigma: ";
    WritePoseSigma(s, b.target->sigma, units);
  }
  if (!b.targets.empty()) {
    s << "  # Every target's pose as identified: link base, base_from_target (sigma of its correction\n"
         "  # left-multiplied, base frame); a link, link_from_target (right-multiplied, target frame);\n"
         "  # tx, ty, tz in " << units.length.name << ", rx, ry, rz in " << units.angle.name << " (a key left out: not determined)\n";
    s << "  targets:\n";
    for (const AsBuiltTargetPose& t : b.targets) {
      s << "    - name: " << YamlQuote(t.name) << "\n      link: " << YamlQuote(t.link < 0 ? "base" : head.links()[t.link].name)
        << "\n      pose:\n";
      WritePose(s, "        ", t.pose, units);
      s << "      sigma: ";
      WritePoseSigma(s, t.sigma, units);
    }
  }
  if (!b.intrinsics.empty()) {
    if (static_cast<int>(b.intrinsics.size()) != head.num_cameras())
      throw std::invalid_argument("as-built block: intrinsics for every camera expected");
    s << "  # Intrinsics the identification used, px (OpenCV's model); estimated: false = held at the\n"
         "  # dataset's values (no sigma)\n";
    s << "  intrinsics:\n";
    for (int c = 0; c < head.num_cameras(); ++c) {
      const AsBuiltIntrinsics& k = b.intrinsics[c];
      s << "    " << YamlQuote(head.cameras()[c].name) << ":\n";
      s << "      estimated: " << (k.estimated ? "true" : "false") << "\n";
      s << "      width: " << k.width << "\n      height: " << k.height << "\n";
      for (int i = 0; i < kAsBuiltIntrinsicsSize; ++i) {
        s << "      " << AsBuiltIntrinsicsName(i) << ": {value: " << Num(k.values[i]);
        if (k.estimated && std::isfinite(k.sigma[i])) s << ", sigma: " << Num(k.sigma[i]);
        s << "}\n";
      }
    }
  }
  if (b.covariance.size() > 0) {
    s << "  # covariance, internal units (rad, mm): the link errors, link-major [dtheta, dd, dr, dalpha],\n"
         "  # then each camera's mount correction (tx, ty, tz mm; rx, ry, rz rad; right-multiplied, camera frame)\n";
    s << "  covariance:\n";
    for (int i = 0; i < b.covariance.rows(); ++i) {
      s << "    - [";
      for (int j = 0; j < b.covariance.cols(); ++j) s << (j ? ", " : "") << Num(b.covariance(i, j));
      s << "]\n";
    }
  }
  s << "  noise: {trusted: " << (b.noise_trusted ? "true" : "false") << ", note: " << YamlQuote(b.noise) << "}\n";
  if (!b.combinations.empty()) {
    s << "  # link-error combinations the data measure although their terms are not measured one by one;\n"
         "  # coefficients, value and sigma in internal units (rad, mm; the value in the first term's unit)\n";
    s << "  combinations:\n";
    for (const LinkCombination& c : b.combinations) {
      s << "    - {terms: {";
      for (size_t t = 0; t < c.terms.size(); ++t)
        s << (t ? ", " : "") << YamlQuote(head.ErrorLabel(c.terms[t].first)) << ": " << Num(c.terms[t].second);
      s << "}, value: " << Num(c.value) << ", sigma: " << Num(c.sigma) << "}\n";
    }
  }
  if (b.estimable_covariance.size() > 0) {
    s << "  # covariance of the measured link errors (in index order), then the combinations; internal units\n";
    s << "  estimable_covariance:\n";
    for (int i = 0; i < b.estimable_covariance.rows(); ++i) {
      s << "    - [";
      for (int j = 0; j < b.estimable_covariance.cols(); ++j) s << (j ? ", " : "") << Num(b.estimable_covariance(i, j));
      s << "]\n";
    }
  }
  return s.str();
}

std::string FormatAsBuiltHeadFile(const std::string& original_text, const Head& head, const FileUnits& units,
                                  const AsBuiltBlock& block) {
  // The old as_built block is the lines from its key to the next top-level key, found by the
  // parser: a line at column 0 is not always a key (a flow map may continue there; issue 16,
  // a fuzz finding: the old line-based cut kept half a block and wrote invalid YAML).
  int first = 0, end = 0;  // 1-based lines [first, end) to leave out; end 0: to the end
  const YamlNode root = YamlNode::LoadString(original_text, "as-built head file");
  if (root.IsMap() && root.Has("as_built")) {
    first = root.KeyLine("as_built");
    const std::vector<std::string> keys = root.Keys();
    for (const std::string& k : keys) {
      const int l = root.KeyLine(k);
      if (l > first && (end == 0 || l < end)) end = l;
    }
  }
  std::istringstream in(original_text);
  std::ostringstream out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const bool skipping = first > 0 && n >= first && (end == 0 || n < end);
    if (!skipping) out << line << "\n";
  }
  std::string text = out.str();
  while (text.size() >= 2 && text[text.size() - 1] == '\n' && text[text.size() - 2] == '\n') text.pop_back();
  return text + FormatAsBuiltBlock(head, units, block);
}

std::string FormatHeadFile(const Head& head, const FileUnits& units, const std::string& description,
                           const std::string& comment) {
  std::ostringstream s;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) s << "# " << line << "\n";
  s << "name: " << YamlQuote(head.name()) << "\n";
  if (!description.empty()) s << "description: " << YamlQuote(description) << "\n";
  s << "units: {length: " << units.length.name << ", angle: " << units.angle.name << "}\n";
  const double mm = units.length.millimetres, rad = units.angle.radians;
  s << "joints:" << (head.joints().empty() ? " []" : "") << "\n";
  for (const Joint& j : head.joints()) {
    const double scale = j.type == JointType::kRevolute ? rad : mm;
    s << "  - {name: " << YamlQuote(j.name) << ", type: " << (j.type == JointType::kRevolute ? "revolute" : "prismatic")
      << ", min: " << Num(j.lower / scale) << ", max: " << Num(j.upper / scale) << "}\n";
  }
  s << "links:" << (head.links().empty() ? " []" : "") << "\n";
  for (const Link& l : head.links()) {
    s << "  - {name: " << YamlQuote(l.name) << ", parent: "
      << (l.parent < 0 ? std::string("base") : YamlQuote(head.links()[l.parent].name))
      << ", joint: " << (l.joint < 0 ? std::string("none") : YamlQuote(head.joints()[l.joint].name))
      << ", theta: " << Num(l.nominal.theta / rad) << ", d: " << Num(l.nominal.d / mm) << ", r: " << Num(l.nominal.r / mm)
      << ", alpha: " << Num(l.nominal.alpha / rad) << "}\n";
  }
  s << "cameras:\n";
  for (const Camera& c : head.cameras()) {
    s << "  - name: " << YamlQuote(c.name) << "\n    link: " << (c.link < 0 ? std::string("base") : YamlQuote(head.links()[c.link].name))
      << "\n    focal_length: " << Num(c.focal_length / mm) << "\n    mount:\n";
    WritePose(s, "      ", c.link_from_camera, units);
  }
  if (!head.targets().empty()) s << "targets:\n";
  for (const TargetMount& t : head.targets()) {
    s << "  - name: " << YamlQuote(t.name) << "\n    link: "
      << (t.placement == TargetPlacement::kOnLink ? YamlQuote(head.links()[t.link].name)
                                                  : std::string(t.placement == TargetPlacement::kFree ? "moving" : "base"))
      << "\n";
    if (t.placement != TargetPlacement::kFree) {
      s << "    mount:\n";
      WritePose(s, "      ", t.link_from_target, units);
    }
  }
  return s.str();
}

}  // namespace avs::io
