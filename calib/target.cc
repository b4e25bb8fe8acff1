#include "calib/target.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "calib/apriltag_adapter.h"
#include "model/io/parse_number.h"
#include "model/io/yaml_node.h"

namespace avs::calib {

std::vector<int> Target::TagIds() const {
  std::vector<int> ids;
  for (int i = 0; i < num_tags(); ++i) ids.push_back(first_id + i);
  return ids;
}

std::string ValidateTarget(const Target& t) {
  const auto fam = FindTagFamily(t.family);
  if (!fam) {
    std::string names;
    for (const auto& n : TagFamilyNames()) names += (names.empty() ? "" : ", ") + n;
    return "unknown tag family '" + t.family + "' (libapriltag ships: " + names + ")";
  }
  if (t.rows < 1 || t.cols < 1) return "rows and cols must be at least 1";
  if (!(t.tag_size_mm > 0)) return "tag_size must be positive";
  // In 64 bits: first_id near INT_MAX must not overflow (it is refused, not wrapped).
  const long long first = t.first_id, last = first + static_cast<long long>(t.rows) * t.cols - 1;
  if (first < 0 || last >= fam->num_codes)
    return "ids " + std::to_string(first) + ".." + std::to_string(last) +
           " do not fit in " + t.family + " (ids 0.." + std::to_string(fam->num_codes - 1) + ")";
  const double cell = t.tag_size_mm / fam->width_at_border;
  const double quiet = cell * (fam->total_width - fam->width_at_border);  // both halves
  if (!(t.spacing_mm >= quiet - 1e-9)) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "spacing %.4g mm is less than the %.4g mm the tags' white borders need (%d cells of %.4g mm)",
                  t.spacing_mm, quiet, fam->total_width - fam->width_at_border, cell);
    return buf;
  }
  return "";
}

namespace {

Target ParseTarget(const io::YamlNode& root) {
  root.CheckKeys({"family", "rows", "cols", "units", "tag_size", "spacing", "first_id", "description"});
  Target t;
  t.path = root.file();
  if (auto f = root.Optional("family")) {
    t.family = f->String();
    if (!FindTagFamily(t.family)) {
      std::string names;
      for (const auto& n : TagFamilyNames()) names += (names.empty() ? "" : ", ") + n;
      f->Fail("unknown tag family '" + t.family + "' (libapriltag ships: " + names + ")");
    }
  }
  const io::YamlNode units = root["units"];
  units.CheckKeys({"length"});
  const std::string un = units["length"].String();
  const auto lu = ParseLengthUnit(un);
  if (!lu) units["length"].Fail("unknown length unit '" + un + "' (mm, cm, m, in, um)");
  t.unit = *lu;
  t.rows = root["rows"].Int(1, 1000);
  t.cols = root["cols"].Int(1, 1000);
  t.tag_size_mm = root["tag_size"].Scaled(lu->millimetres, io::kMaxLengthMm, "mm", io::Sign::kPositive);
  t.spacing_mm = root["spacing"].Scaled(lu->millimetres, io::kMaxLengthMm, "mm", io::Sign::kNonNegative);
  if (auto f = root.Optional("first_id")) t.first_id = f->Int(0, 2147483647);
  const std::string why = ValidateTarget(t);
  if (!why.empty()) {
    if (why.find("spacing") != std::string::npos) root["spacing"].Fail(why);
    if (why.find("ids") != std::string::npos) root.Fail(why);
    root.Fail(why);
  }
  return t;
}

std::string Number(double v) { return io::ExactNumber(v); }

}  // namespace

Target LoadTargetFile(const std::string& path) { return ParseTarget(io::YamlNode::LoadFile(path)); }

Target ParseTargetFile(const std::string& text, const std::string& name) {
  return ParseTarget(io::YamlNode::LoadString(text, name));
}

std::string FormatTargetFile(const Target& t) {
  std::ostringstream s;
  const double u = t.unit.millimetres;
  s << "# AprilTag target (avs, docs/capture.md). Target frame: origin at the top-left corner of\n"
       "# tag first_id's detection square, x right, y down, z into the board.\n"
    << "family: " << t.family << "\n"
    << "rows: " << t.rows << "\n"
    << "cols: " << t.cols << "\n"
    << "units: {length: " << t.unit.name << "}\n"
    << "tag_size: " << Number(t.tag_size_mm / u) << "   # edge of the detection square (black border)\n"
    << "spacing: " << Number(t.spacing_mm / u) << "    # gap between neighbouring squares, edge to edge\n"
    << "first_id: " << t.first_id << "\n";
  return s.str();
}

std::optional<std::array<Eigen::Vector3d, 4>> TagCorners(const Target& t, int tag_id) {
  if (!t.HasTag(tag_id)) return std::nullopt;
  const int k = tag_id - t.first_id, row = k / t.cols, col = k % t.cols;
  const double x0 = col * t.pitch_mm(), y0 = row * t.pitch_mm(), s = t.tag_size_mm;
  return std::array<Eigen::Vector3d, 4>{Eigen::Vector3d(x0, y0 + s, 0), Eigen::Vector3d(x0 + s, y0 + s, 0),
                                        Eigen::Vector3d(x0 + s, y0, 0), Eigen::Vector3d(x0, y0, 0)};
}

}  // namespace avs::calib
