#pragma once
// A planar calibration target of one of three kinds: an AprilTag grid, an OpenCV chessboard, or
// a ChArUco board (docs/capture.md, datasets/targets/*.yaml).
//
// Target frame (mm), every kind: x to the right along a row, y down along a column, z = x × y
// into the board (away from a viewer in front of it); the board is the z = 0 plane. This is the
// handedness of a camera frame looking at the board, so a camera straight in front of the
// board, upright, has camera_from_target rotation = identity. Origin:
//   apriltag    the top-left corner of the detection square of the first tag (row 0, column 0);
//   chessboard  the top-left corner of the top-left square (which is black);
//   charuco     the top-left corner of the top-left square (black, no marker): OpenCV 4.6's
//               cv::aruco::CharucoBoard frame, so ChArUco corner ids are OpenCV's.
//
// FEATURES. Every kind is a set of features with integer ids; a feature has 4 corners (an
// AprilTag: its detection square) or 1 (a chessboard or ChArUco inner corner):
//   apriltag    tag id = first_id + row·cols + col, row 0 at the top. A tag's detection square
//               (the outer edge of its black border, the square whose corners the detector
//               reports) has edge tag_size_mm; neighbouring squares are spacing_mm apart edge to
//               edge (a GAP, not a pitch), so the pitch is tag_size_mm + spacing_mm.
//   chessboard  rows × cols squares of edge square_mm; the (rows-1)·(cols-1) inner corners have
//               ids r·(cols-1) + c (row-major, r, c from 0 at the top-left), at
//               ((c+1)·square_mm, (r+1)·square_mm). rows + cols must be odd: the square colours
//               then tell the board's orientation, which a 180°-symmetric board cannot.
//   charuco     rows × cols squares, the white ones holding ArUco markers of edge marker_mm
//               (centred) from `dictionary`, marker ids first_id, first_id+1, ... row-major over
//               the white squares; inner corners (ChArUco ids) as for the chessboard.
#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "model/units.h"

namespace avs::calib {

enum class TargetKind { kAprilTag, kChessboard, kCharuco };
const char* TargetKindName(TargetKind k);  // "apriltag", "chessboard", "charuco"

struct Target {
  std::string path;               // file it came from ("" when built in code)
  TargetKind kind = TargetKind::kAprilTag;
  int rows = 0, cols = 0;         // apriltag: tags; chessboard, charuco: squares
  // apriltag
  std::string family = "tag36h11";
  double tag_size_mm = 0;         // edge of a tag's detection square, mm
  double spacing_mm = 0;          // gap between neighbouring detection squares, mm
  int first_id = 0;               // apriltag: first tag id; charuco: first marker id
  // chessboard, charuco
  double square_mm = 0;           // edge of a square, mm
  // charuco
  double marker_mm = 0;           // edge of an ArUco marker (its black border's outer edge), mm
  std::string dictionary;         // OpenCV predefined dictionary name, e.g. DICT_4X4_50
  LengthUnit unit{"mm", 1.0};     // the unit the file was written in (for printing)

  bool is_apriltag() const { return kind == TargetKind::kAprilTag; }
  // Features (see above): AprilTag tags, or inner corners.
  int num_features() const { return is_apriltag() ? rows * cols : (rows - 1) * (cols - 1); }
  int corners_per_feature() const { return is_apriltag() ? 4 : 1; }
  std::vector<int> FeatureIds() const;
  bool HasFeature(int id) const {
    const int first = is_apriltag() ? first_id : 0;
    return id >= first && id - first < num_features();
  }
  // The historical names (AprilTag vocabulary), the same as the feature ones for every kind.
  int num_tags() const { return num_features(); }
  std::vector<int> TagIds() const { return FeatureIds(); }
  bool HasTag(int id) const { return HasFeature(id); }
  // ChArUco: the number of markers (the white squares) and their ids first_id .. first_id+n-1.
  int num_markers() const { return kind == TargetKind::kCharuco ? rows * cols / 2 : 0; }
  double pitch_mm() const { return is_apriltag() ? tag_size_mm + spacing_mm : square_mm; }
  // Extent of the pattern (tags' detection squares, or all squares): [0, width] x [0, height].
  double width_mm() const { return is_apriltag() ? cols * tag_size_mm + (cols - 1) * spacing_mm : cols * square_mm; }
  double height_mm() const { return is_apriltag() ? rows * tag_size_mm + (rows - 1) * spacing_mm : rows * square_mm; }
};

// Checks a target (sizes positive and below 1 km in total, family or dictionary known, ids inside
// it, AprilTag spacing leaving room for each tag's white quiet zone, ChArUco marker smaller than
// its square, chessboard rows + cols odd). Returns the reason, or "" when valid.
std::string ValidateTarget(const Target& t);

// Target file (YAML). `kind` is optional (default apriltag, so older files read unchanged).
//   kind: apriltag            kind: chessboard          kind: charuco
//   family: tag36h11          rows: 7                   rows: 5
//   rows: 6                   cols: 10                  cols: 7
//   cols: 8                   units: {length: mm}       units: {length: mm}
//   units: {length: mm}       square_size: 25           square_size: 40
//   tag_size: 40                                        marker_size: 30
//   spacing: 10                                         dictionary: DICT_4X4_50
//   first_id: 0                                         first_id: 0   # first marker id, optional
// Units: mm, cm, m, in, um. `description` is allowed in every kind.
// Throws io::InputError (file, line, field) for every mistake, io::IoError when unreadable.
Target LoadTargetFile(const std::string& path);
Target ParseTargetFile(const std::string& text, const std::string& name);
// The file text of a target (in its unit), readable by LoadTargetFile.
std::string FormatTargetFile(const Target& t);

// THE place a feature's target-frame point is defined, for every kind (mm, z = 0): corner
// `corner` (0..corners_per_feature()-1) of feature `id`. nullopt when the feature or corner is
// not on the target. AprilTag corners are in the detector's order (calib/apriltag_adapter.h):
// 0 bottom-left, 1 bottom-right, 2 top-right, 3 top-left, as the printed board is seen.
std::optional<Eigen::Vector3d> FeaturePoint(const Target& t, int id, int corner = 0);

// A feature's patch, for visibility rules (calib/simulate.h VisibleTags): an AprilTag's four
// corners; for an inner corner, the square of edge square_mm centred on it (the four square
// centres around it), in the AprilTag corner order. nullopt when the id is not on the target.
std::optional<std::array<Eigen::Vector3d, 4>> FeatureQuad(const Target& t, int id);

// The four corners of a tag's detection square (AprilTag targets; nullopt for other kinds or
// when the id is not on the target). Same points as FeaturePoint(t, id, 0..3).
std::optional<std::array<Eigen::Vector3d, 4>> TagCorners(const Target& t, int tag_id);

// The printed ink of a target: black axis-aligned rectangles in the target frame (mm), x0 < x1,
// y0 < y1. The one description of what is printed, shared by the board writer (calib/board.h)
// and the renderer (calib/render.h).
struct InkRect {
  double x0, y0, x1, y1;
};
std::vector<InkRect> TargetInk(const Target& t);
// White paper the pattern needs around [0, width] x [0, height] (mm): an AprilTag's quiet zone
// (half the family's white border), 0 for a chessboard or ChArUco board (their outer squares end
// the pattern; a margin of paper is still wise).
double TargetQuietZoneMm(const Target& t);

// Two targets of one capture that a detector could not tell apart, or "" when none: AprilTag
// boards of one family sharing an id, ChArUco boards of one dictionary sharing a marker id, two
// chessboards of the same size (rows × cols in either orientation). The reason names both files
// and the id.
std::string TargetConflict(const Target& a, const Target& b);

}  // namespace avs::calib
