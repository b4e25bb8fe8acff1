#include "calib/target.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "calib/apriltag_adapter.h"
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
  if (t.first_id < 0 || t.first_id + t.num_tags() > fam->num_codes)
    return "ids " + std::to_string(t.first_id) + ".." + std::to_string(t.first_id + t.num_tags() - 1) +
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
  const long rows = root["rows"].Int(), cols = root["cols"].Int();
  if (rows < 1 || rows > 1000) root["rows"].Fail("expected 1 to 1000");
  if (cols < 1 || cols > 1000) root["cols"].Fail("expected 1 to 1000");
  t.rows = static_cast<int>(rows);
  t.cols = static_cast<int>(cols);
  t.tag_size_mm = root["tag_size"].Positive() * lu->millimetres;
  t.spacing_mm = root["spacing"].NonNegative() * lu->millimetres;
  if (auto f = root.Optional("first_id")) {
    const long id = f->Int();
    if (id < 0) f->Fail("must not be negative");
    t.first_id = static_cast<int>(id);
  }
  const std::string why = ValidateTarget(t);
  if (!why.empty()) {
    if (why.find("spacing") != std::string::npos) root["spacing"].Fail(why);
    if (why.find("ids") != std::string::npos) root.Fail(why);
    root.Fail(why);
  }
  return t;
}

std::string Number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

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
