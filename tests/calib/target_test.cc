// Target files: layout, corner coordinates, and every mistake reported with file, line, field.
#include <gtest/gtest.h>

#include "calib/apriltag_adapter.h"
#include "calib/target.h"
#include "model/io/input_error.h"

namespace avs::calib {
namespace {

const char* kGood =
    "family: tag36h11\nrows: 2\ncols: 3\nunits: {length: cm}\ntag_size: 4\nspacing: 1\nfirst_id: 10\n";

TEST(Target, ParsesAndLaysOutTags) {
  const Target t = ParseTargetFile(kGood, "t.yaml");
  EXPECT_EQ(t.rows, 2);
  EXPECT_EQ(t.cols, 3);
  EXPECT_DOUBLE_EQ(t.tag_size_mm, 40);
  EXPECT_DOUBLE_EQ(t.spacing_mm, 10);
  EXPECT_DOUBLE_EQ(t.pitch_mm(), 50);
  EXPECT_EQ(t.TagIds(), (std::vector<int>{10, 11, 12, 13, 14, 15}));
  EXPECT_FALSE(TagCorners(t, 9));
  EXPECT_FALSE(TagCorners(t, 16));
  // Tag 14: row 1, column 1. Corner order: bottom-left, bottom-right, top-right, top-left.
  const auto c = *TagCorners(t, 14);
  EXPECT_EQ(c[0], Eigen::Vector3d(50, 90, 0));
  EXPECT_EQ(c[1], Eigen::Vector3d(90, 90, 0));
  EXPECT_EQ(c[2], Eigen::Vector3d(90, 50, 0));
  EXPECT_EQ(c[3], Eigen::Vector3d(50, 50, 0));
  EXPECT_DOUBLE_EQ(t.width_mm(), 140);
  EXPECT_DOUBLE_EQ(t.height_mm(), 90);
  // Round trip through the file format.
  const Target u = ParseTargetFile(FormatTargetFile(t), "u.yaml");
  EXPECT_EQ(u.family, t.family);
  EXPECT_EQ(u.first_id, 10);
  EXPECT_DOUBLE_EQ(u.tag_size_mm, 40);
}

void ExpectError(const std::string& text, int line, const std::string& field, const std::string& what) {
  try {
    ParseTargetFile(text, "bad.yaml");
    FAIL() << "no error for:\n" << text;
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.file(), "bad.yaml");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(Target, ReportsMistakes) {
  ExpectError("family: tag99h1\nrows: 2\ncols: 3\nunits: {length: mm}\ntag_size: 4\nspacing: 1\n", 1, "family",
              "unknown tag family");
  ExpectError("rows: 2\ncols: 3\nunits: {length: mm}\ntag_size: 4\n", 1, "spacing", "missing");
  ExpectError("rows: two\ncols: 3\nunits: {length: mm}\ntag_size: 4\nspacing: 1\n", 1, "rows", "expected");
  ExpectError("rows: 2\ncols: 3\nunits: {length: furlong}\ntag_size: 4\nspacing: 1\n", 3, "units.length", "unknown length unit");
  ExpectError("rows: 2\ncols: 3\nunits: {length: mm}\ntag_size: -4\nspacing: 1\n", 4, "tag_size",
              "must be greater than zero, got -4");
  ExpectError("rows: 2\ncols: 3\nunits: {length: mm}\ntag_size: 40\nspacing: 1\n", 5, "spacing", "white borders");
  ExpectError("rows: 30\ncols: 30\nunits: {length: mm}\ntag_size: 40\nspacing: 10\n", 1, "", "do not fit");
  ExpectError("rows: 2\ncols: 3\nunits: {length: mm}\ntag_size: 4\nspacing: 1\ncolour: red\n", 6, "colour", "unknown field");
}

TEST(TagFamilies, AllShippedFamiliesAreKnown) {
  for (const std::string& name : TagFamilyNames()) {
    const auto f = FindTagFamily(name);
    ASSERT_TRUE(f) << name;
    EXPECT_GT(f->num_codes, 0);
    const auto bits = TagBitmap(name, 0);
    EXPECT_EQ(static_cast<int>(bits.size()), f->total_width * f->total_width);
  }
  const auto f = *FindTagFamily("tag36h11");
  EXPECT_EQ(f.num_codes, 587);
  EXPECT_EQ(f.width_at_border, 8);
  EXPECT_EQ(f.total_width, 10);
  EXPECT_THROW(TagBitmap("tag36h11", 587), std::invalid_argument);
}

}  // namespace
}  // namespace avs::calib
