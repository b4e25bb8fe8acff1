#pragma once
// A planar AprilTag target: a grid of rows x cols tags of one family. See docs/capture.md and
// datasets/targets/*.yaml.
//
// Target frame (mm): origin at the top-left corner of the detection square of the first tag
// (row 0, column 0) as the board is seen printed; x to the right along a row, y down along a
// column, z = x × y into the board (away from a viewer in front of it). The board is the
// z = 0 plane. This is the same handedness as a camera frame looking at the board, so a camera
// straight in front of the board, upright, has camera_from_target rotation = identity.
//
// Layout: tag id = first_id + row·cols + col, row 0 at the top. A tag's detection square (the
// outer edge of its black border, the square whose corners the detector reports) has edge
// tag_size_mm; neighbouring squares are spacing_mm apart edge to edge (a GAP, not a pitch), so
// the pitch is tag_size_mm + spacing_mm.
#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "model/units.h"

namespace avs::calib {

struct Target {
  std::string path;               // file it came from ("" when built in code)
  std::string family = "tag36h11";
  int rows = 0, cols = 0;
  double tag_size_mm = 0;         // edge of a tag's detection square, mm
  double spacing_mm = 0;          // gap between neighbouring detection squares, mm
  int first_id = 0;
  LengthUnit unit{"mm", 1.0};     // the unit the file was written in (for printing)

  int num_tags() const { return rows * cols; }
  double pitch_mm() const { return tag_size_mm + spacing_mm; }
  // first_id .. first_id + rows·cols - 1, in row-major order.
  std::vector<int> TagIds() const;
  bool HasTag(int tag_id) const { return tag_id >= first_id && tag_id - first_id < num_tags(); }
  // Extent of all detection squares: [0, width] x [0, height] in the target frame.
  double width_mm() const { return cols * tag_size_mm + (cols - 1) * spacing_mm; }
  double height_mm() const { return rows * tag_size_mm + (rows - 1) * spacing_mm; }
};

// Checks a target (family known, sizes positive, ids inside the family, spacing leaves room for
// each tag's white quiet zone). Returns the reason, or "" when valid.
std::string ValidateTarget(const Target& t);

// Target file (YAML):
//   family: tag36h11          # optional, default tag36h11
//   rows: 6
//   cols: 8
//   units: {length: mm}       # mm, cm, m, in, um
//   tag_size: 40              # edge of the detection square
//   spacing: 10               # gap between neighbouring squares
//   first_id: 0               # optional, default 0
// Throws io::InputError (file, line, field) for every mistake, io::IoError when unreadable.
Target LoadTargetFile(const std::string& path);
Target ParseTargetFile(const std::string& text, const std::string& name);
// The file text of a target (in its unit), readable by LoadTargetFile.
std::string FormatTargetFile(const Target& t);

// The four corners of a tag's detection square in the target frame (mm, z = 0), in the
// detector's corner order (calib/apriltag_adapter.h): 0 bottom-left, 1 bottom-right,
// 2 top-right, 3 top-left, as the printed board is seen. nullopt when the id is not on the target.
std::optional<std::array<Eigen::Vector3d, 4>> TagCorners(const Target& t, int tag_id);

}  // namespace avs::calib
