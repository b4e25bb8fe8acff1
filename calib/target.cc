#include "calib/target.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "calib/apriltag_adapter.h"
#include "calib/opencv_board_detect.h"
#include "model/io/parse_number.h"
#include "model/io/yaml_node.h"

namespace avs::calib {

const char* TargetKindName(TargetKind k) {
  switch (k) {
    case TargetKind::kAprilTag: return "apriltag";
    case TargetKind::kChessboard: return "chessboard";
    case TargetKind::kCharuco: return "charuco";
  }
  return "?";
}

std::vector<int> Target::FeatureIds() const {
  std::vector<int> ids;
  const int first = is_apriltag() ? first_id : 0;
  for (int i = 0; i < num_features(); ++i) ids.push_back(first + i);
  return ids;
}

namespace {

std::string Join(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

std::string Fmt(const char* format, double a, double b = 0, double c = 0, double d = 0) {
  char buf[240];
  std::snprintf(buf, sizeof buf, format, a, b, c, d);
  return buf;
}

std::string ValidateAprilTag(const Target& t) {
  const auto fam = FindTagFamily(t.family);
  if (!fam) return "unknown tag family '" + t.family + "' (libapriltag ships: " + Join(TagFamilyNames()) + ")";
  if (t.rows < 1 || t.cols < 1) return "rows and cols must be at least 1";
  if (!(t.tag_size_mm > 0)) return "tag_size must be positive";
  // In 64 bits: first_id near INT_MAX must not overflow (it is refused, not wrapped).
  const long long first = t.first_id, last = first + static_cast<long long>(t.rows) * t.cols - 1;
  if (first < 0 || last >= fam->num_codes)
    return "ids " + std::to_string(first) + ".." + std::to_string(last) + " do not fit in " + t.family + " (ids 0.." +
           std::to_string(fam->num_codes - 1) + ")";
  const double cell = t.tag_size_mm / fam->width_at_border;
  const double quiet = cell * (fam->total_width - fam->width_at_border);  // both halves
  if (!(t.spacing_mm >= quiet - 1e-9))
    return Fmt("spacing %.4g mm is less than the %.4g mm the tags' white borders need (%.0f cells of %.4g mm)",
               t.spacing_mm, quiet, fam->total_width - fam->width_at_border, cell);
  return "";
}

std::string ValidateSquares(const Target& t) {
  const bool chess = t.kind == TargetKind::kChessboard;
  const int min_squares = chess ? 3 : 2;  // findChessboardCorners wants at least 2 x 2 inner corners
  if (t.rows < min_squares || t.cols < min_squares)
    return std::string("rows and cols (squares) must be at least ") + std::to_string(min_squares) + " for a " +
           TargetKindName(t.kind);
  if (!(t.square_mm > 0)) return "square_size must be positive";
  if (!(t.width_mm() <= io::kMaxLengthMm && t.height_mm() <= io::kMaxLengthMm))
    return Fmt("the board would be %.4g x %.4g mm; at most 1 km a side", t.width_mm(), t.height_mm());
  if (chess) {
    if ((t.rows + t.cols) % 2 == 0)
      return "rows + cols must be odd (e.g. 7 x 10 squares): a board with " + std::to_string(t.rows) + " x " +
             std::to_string(t.cols) + " squares looks the same turned by 180 degrees, so its corners cannot be "
             "numbered from an image";
    return "";
  }
  const auto dict = FindArucoDictionary(t.dictionary);
  if (!dict) return "unknown ArUco dictionary '" + t.dictionary + "' (OpenCV 4.6 has: " + Join(ArucoDictionaryNames()) + ")";
  if (!(t.marker_mm > 0)) return "marker_size must be positive";
  if (!(t.marker_mm < t.square_mm))
    return Fmt("marker_size %.4g mm must be smaller than square_size %.4g mm (the marker sits inside a white square)",
               t.marker_mm, t.square_mm);
  const long long first = t.first_id, last = first + t.num_markers() - 1;
  if (first < 0 || last >= dict->num_markers)
    return "marker ids " + std::to_string(first) + ".." + std::to_string(last) + " do not fit in " + t.dictionary +
           " (ids 0.." + std::to_string(dict->num_markers - 1) + "): fewer squares, or a larger dictionary";
  return "";
}

}  // namespace

std::string ValidateTarget(const Target& t) {
  return t.is_apriltag() ? ValidateAprilTag(t) : ValidateSquares(t);
}

namespace {

Target ParseTarget(const io::YamlNode& root) {
  Target t;
  t.path = root.file();
  if (auto k = root.Optional("kind")) {
    const std::string kind = k->String();
    if (kind == "apriltag") t.kind = TargetKind::kAprilTag;
    else if (kind == "chessboard") t.kind = TargetKind::kChessboard;
    else if (kind == "charuco") t.kind = TargetKind::kCharuco;
    else k->Fail("unknown target kind '" + kind + "' (apriltag, chessboard, charuco)");
  }
  switch (t.kind) {
    case TargetKind::kAprilTag:
      root.CheckKeys({"kind", "family", "rows", "cols", "units", "tag_size", "spacing", "first_id", "description"});
      break;
    case TargetKind::kChessboard:
      root.CheckKeys({"kind", "rows", "cols", "units", "square_size", "description"});
      break;
    case TargetKind::kCharuco:
      root.CheckKeys({"kind", "rows", "cols", "units", "square_size", "marker_size", "dictionary", "first_id", "description"});
      break;
  }
  if (t.is_apriltag()) {
    if (auto f = root.Optional("family")) {
      t.family = f->String();
      if (!FindTagFamily(t.family))
        f->Fail("unknown tag family '" + t.family + "' (libapriltag ships: " + Join(TagFamilyNames()) + ")");
    }
  } else {
    t.family.clear();
  }
  if (t.kind == TargetKind::kCharuco) {
    const io::YamlNode dn = root["dictionary"];
    t.dictionary = dn.String();
    if (!FindArucoDictionary(t.dictionary))
      dn.Fail("unknown ArUco dictionary '" + t.dictionary + "' (OpenCV 4.6 has: " + Join(ArucoDictionaryNames()) + ")");
  }
  const io::YamlNode units = root["units"];
  units.CheckKeys({"length"});
  const std::string un = units["length"].String();
  const auto lu = ParseLengthUnit(un);
  if (!lu) units["length"].Fail("unknown length unit '" + un + "' (mm, cm, m, in, um)");
  t.unit = *lu;
  t.rows = root["rows"].Int(1, 1000);
  t.cols = root["cols"].Int(1, 1000);
  if (t.is_apriltag()) {
    t.tag_size_mm = root["tag_size"].Scaled(lu->millimetres, io::kMaxLengthMm, "mm", io::Sign::kPositive);
    t.spacing_mm = root["spacing"].Scaled(lu->millimetres, io::kMaxLengthMm, "mm", io::Sign::kNonNegative);
  } else {
    t.square_mm = root["square_size"].Scaled(lu->millimetres, io::kMaxLengthMm, "mm", io::Sign::kPositive);
    if (t.kind == TargetKind::kCharuco)
      t.marker_mm = root["marker_size"].Scaled(lu->millimetres, io::kMaxLengthMm, "mm", io::Sign::kPositive);
  }
  if (auto f = root.Optional("first_id")) t.first_id = f->Int(0, 2147483647);
  const std::string why = ValidateTarget(t);
  if (!why.empty()) {
    if (why.rfind("spacing", 0) == 0) root["spacing"].Fail(why);
    if (why.rfind("marker_size", 0) == 0) root["marker_size"].Fail(why);
    if (why.rfind("rows + cols", 0) == 0) root["cols"].Fail(why);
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
  switch (t.kind) {
    case TargetKind::kAprilTag:
      s << "# AprilTag target (avs, docs/capture.md). Target frame: origin at the top-left corner of\n"
           "# tag first_id's detection square, x right, y down, z into the board.\n"
        << "family: " << t.family << "\n"
        << "rows: " << t.rows << "\n"
        << "cols: " << t.cols << "\n"
        << "units: {length: " << t.unit.name << "}\n"
        << "tag_size: " << Number(t.tag_size_mm / u) << "   # edge of the detection square (black border)\n"
        << "spacing: " << Number(t.spacing_mm / u) << "    # gap between neighbouring squares, edge to edge\n"
        << "first_id: " << t.first_id << "\n";
      break;
    case TargetKind::kChessboard:
    case TargetKind::kCharuco: {
      const bool charuco = t.kind == TargetKind::kCharuco;
      s << (charuco ? "# ChArUco target (avs, docs/capture.md). Target frame: OpenCV 4.6's CharucoBoard frame,\n"
                      "# origin at the top-left corner of the top-left (black) square, x right, y down.\n"
                    : "# Chessboard target (avs, docs/capture.md). Target frame: origin at the top-left corner of\n"
                      "# the top-left (black) square, x right, y down, z into the board; inner corners row-major.\n")
        << "kind: " << TargetKindName(t.kind) << "\n"
        << "rows: " << t.rows << "   # squares\n"
        << "cols: " << t.cols << "   # squares\n"
        << "units: {length: " << t.unit.name << "}\n"
        << "square_size: " << Number(t.square_mm / u) << "\n";
      if (charuco)
        s << "marker_size: " << Number(t.marker_mm / u) << "\n"
          << "dictionary: " << t.dictionary << "\n"
          << "first_id: " << t.first_id << "   # first marker id\n";
      break;
    }
  }
  return s.str();
}

std::optional<std::array<Eigen::Vector3d, 4>> TagCorners(const Target& t, int tag_id) {
  if (!t.is_apriltag() || !t.HasFeature(tag_id)) return std::nullopt;
  const int k = tag_id - t.first_id, row = k / t.cols, col = k % t.cols;
  const double x0 = col * t.pitch_mm(), y0 = row * t.pitch_mm(), s = t.tag_size_mm;
  return std::array<Eigen::Vector3d, 4>{Eigen::Vector3d(x0, y0 + s, 0), Eigen::Vector3d(x0 + s, y0 + s, 0),
                                        Eigen::Vector3d(x0 + s, y0, 0), Eigen::Vector3d(x0, y0, 0)};
}

std::optional<Eigen::Vector3d> FeaturePoint(const Target& t, int id, int corner) {
  if (!t.HasFeature(id) || corner < 0 || corner >= t.corners_per_feature()) return std::nullopt;
  if (t.is_apriltag()) return (*TagCorners(t, id))[corner];
  const int r = id / (t.cols - 1), c = id % (t.cols - 1);
  return Eigen::Vector3d((c + 1) * t.square_mm, (r + 1) * t.square_mm, 0);
}

std::optional<std::array<Eigen::Vector3d, 4>> FeatureQuad(const Target& t, int id) {
  if (t.is_apriltag()) return TagCorners(t, id);
  const auto p = FeaturePoint(t, id);
  if (!p) return std::nullopt;
  const double h = t.square_mm / 2;
  return std::array<Eigen::Vector3d, 4>{*p + Eigen::Vector3d(-h, h, 0), *p + Eigen::Vector3d(h, h, 0),
                                        *p + Eigen::Vector3d(h, -h, 0), *p + Eigen::Vector3d(-h, -h, 0)};
}

double TargetQuietZoneMm(const Target& t) {
  if (!t.is_apriltag()) return 0;
  const TagFamilyInfo fam = *FindTagFamily(t.family);
  return t.tag_size_mm / fam.width_at_border * (fam.total_width - fam.width_at_border) / 2;
}

namespace {

// Black runs of a bitmap (n x n cells, 0 black) placed with its top-left cell corner at (x0, y0).
void BitmapInk(const std::vector<uint8_t>& bits, int n, double x0, double y0, double cell, std::vector<InkRect>* out) {
  for (int y = 0; y < n; ++y) {
    int x = 0;
    while (x < n) {
      if (bits[y * n + x]) {
        ++x;
        continue;
      }
      int e = x;
      while (e < n && !bits[y * n + e]) ++e;
      out->push_back({x0 + x * cell, y0 + y * cell, x0 + e * cell, y0 + (y + 1) * cell});
      x = e;
    }
  }
}

}  // namespace

std::vector<InkRect> TargetInk(const Target& t) {
  std::vector<InkRect> ink;
  if (t.is_apriltag()) {
    const TagFamilyInfo fam = *FindTagFamily(t.family);
    const double cell = t.tag_size_mm / fam.width_at_border, quiet = TargetQuietZoneMm(t);
    for (int id : t.FeatureIds()) {
      const Eigen::Vector3d top_left = (*TagCorners(t, id))[3];
      BitmapInk(TagBitmap(t.family, id), fam.total_width, top_left.x() - quiet, top_left.y() - quiet, cell, &ink);
    }
    return ink;
  }
  const double s = t.square_mm;
  for (int r = 0; r < t.rows; ++r)
    for (int c = 0; c < t.cols; ++c)
      if ((r + c) % 2 == 0) ink.push_back({c * s, r * s, (c + 1) * s, (r + 1) * s});
  if (t.kind == TargetKind::kCharuco) {
    const ArucoDictionaryInfo dict = *FindArucoDictionary(t.dictionary);
    const int n = dict.marker_bits + 2;
    const double cell = t.marker_mm / n, inset = (s - t.marker_mm) / 2;
    int marker = 0;
    for (int r = 0; r < t.rows; ++r)
      for (int c = 0; c < t.cols; ++c)
        if ((r + c) % 2 == 1)
          BitmapInk(ArucoMarkerBitmap(t.dictionary, t.first_id + marker++), n, c * s + inset, r * s + inset, cell, &ink);
  }
  return ink;
}

std::string TargetConflict(const Target& a, const Target& b) {
  const auto name = [](const Target& t) { return t.path.empty() ? std::string("(target)") : t.path; };
  const bool same_squares = (a.rows == b.rows && a.cols == b.cols) || (a.rows == b.cols && a.cols == b.rows);
  if (!a.is_apriltag() && !b.is_apriltag() && a.kind != b.kind && same_squares)
    return name(a) + " (" + TargetKindName(a.kind) + ") and " + name(b) + " (" + TargetKindName(b.kind) +
           ") have the same number of squares (" + std::to_string(a.rows) + " x " + std::to_string(a.cols) +
           "): the chessboard detector finds the ChArUco board's squares too";
  if (a.kind != b.kind) return "";
  if (a.is_apriltag() && a.family == b.family) {
    const int lo = std::max(a.first_id, b.first_id), hi = std::min(a.first_id + a.num_features(), b.first_id + b.num_features());
    if (lo < hi)
      return name(a) + " and " + name(b) + " both carry " + a.family + " tag " + std::to_string(lo) +
             ": a detection could not be assigned to one board (give them disjoint first_id ranges)";
  }
  if (a.kind == TargetKind::kCharuco && a.dictionary == b.dictionary) {
    const int lo = std::max(a.first_id, b.first_id), hi = std::min(a.first_id + a.num_markers(), b.first_id + b.num_markers());
    if (lo < hi)
      return name(a) + " and " + name(b) + " both carry " + a.dictionary + " marker " + std::to_string(lo) +
             ": a detection could not be assigned to one board (give them disjoint first_id ranges)";
  }
  if (a.kind == TargetKind::kChessboard && same_squares)
    return name(a) + " and " + name(b) + " are chessboards of the same size (" + std::to_string(a.rows) + " x " +
           std::to_string(a.cols) + " squares): in an image showing both, the detector cannot tell which is which";
  return "";
}

}  // namespace avs::calib
