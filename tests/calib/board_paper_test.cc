// `avs target --paper` (calib/board.h FitOnPaper): the fit check and its advice, checked against
// the board layout itself; and the tag ids and target axes printed on the board.
#include <gtest/gtest.h>

#include "calib/board.h"
#include "calib/target.h"

namespace avs::calib {
namespace {

Target Triclops() {
  Target t;
  t.rows = 6, t.cols = 8, t.tag_size_mm = 40, t.spacing_mm = 12;
  return t;
}

bool FitsOn(const Target& t, const Paper& p, bool landscape) {
  const BoardPage page = LayoutBoard(t);
  const double w = landscape ? p.height_mm : p.width_mm, h = landscape ? p.width_mm : p.height_mm;
  return page.width_mm <= w && page.height_mm <= h;
}

TEST(BoardPaper, ParsesPaperNames) {
  EXPECT_EQ(ParsePaper("A4")->width_mm, 210);
  EXPECT_EQ(ParsePaper("a3")->height_mm, 420);
  EXPECT_DOUBLE_EQ(ParsePaper("letter")->width_mm, 215.9);
  const auto custom = ParsePaper("900x600mm");
  ASSERT_TRUE(custom);
  EXPECT_EQ(custom->width_mm, 600);  // portrait: the shorter side across
  EXPECT_EQ(custom->height_mm, 900);
  EXPECT_FALSE(ParsePaper("A5"));
  EXPECT_FALSE(ParsePaper("600x900"));
  EXPECT_FALSE(ParsePaper("-1x900mm"));
}

TEST(BoardPaper, FitsWhereTheLayoutFits) {
  const Target t = Triclops();  // 444 x 373 mm with margins and caption
  const PaperFit big = FitOnPaper(t, *ParsePaper("500x700mm"));
  EXPECT_TRUE(big.fits);
  EXPECT_TRUE(FitsOn(t, *ParsePaper("500x700mm"), big.landscape));
  EXPECT_NE(big.advice.find("fits on"), std::string::npos);
}

TEST(BoardPaper, AdviceIsTheLargestBoardThatFits) {
  const Target t = Triclops();
  for (const char* name : {"A4", "A3", "letter"}) {
    const Paper paper = *ParsePaper(name);
    const PaperFit f = FitOnPaper(t, paper);
    ASSERT_FALSE(f.fits) << name;
    EXPECT_NE(f.advice.find("does not fit"), std::string::npos);
    // The suggested tag size (same spacing ratio) fits; 0.2 mm more does not.
    Target smaller = t;
    smaller.tag_size_mm = f.suggested_tag_size_mm;
    smaller.spacing_mm = f.suggested_spacing_mm;
    EXPECT_TRUE(FitsOn(smaller, paper, f.suggestion_landscape)) << name;
    Target larger = t;
    larger.tag_size_mm = f.suggested_tag_size_mm + 0.2;
    larger.spacing_mm = larger.tag_size_mm * t.spacing_mm / t.tag_size_mm;
    EXPECT_FALSE(FitsOn(larger, paper, false) || FitsOn(larger, paper, true)) << name;
    // Fewer tags at this size: the suggested grid fits, one more column does not.
    Target fewer = t;
    fewer.rows = f.max_rows, fewer.cols = f.max_cols;
    ASSERT_GE(f.max_rows, 1);
    EXPECT_TRUE(FitsOn(fewer, paper, f.suggestion_landscape)) << name;
    fewer.cols += 1;
    EXPECT_FALSE(FitsOn(fewer, paper, f.suggestion_landscape)) << name;
  }
}

TEST(BoardPaper, TagIdsAndAxesArePrinted) {
  const Target t = Triclops();
  const std::vector<BoardLabel> labels = BoardLabels(t);
  int ids = 0;
  bool x = false, y = false, origin = false;
  for (const BoardLabel& l : labels) {
    ids += l.text.find_first_not_of("0123456789") == std::string::npos;
    x |= l.text == "x", y |= l.text == "y", origin |= l.text == "origin";
  }
  EXPECT_EQ(ids, t.num_tags());  // 12 mm gaps leave room under every tag
  EXPECT_TRUE(x && y && origin);
  const std::string svg = BoardSvg(t, "test");
  EXPECT_NE(svg.find(">47</text>"), std::string::npos);
  EXPECT_NE(svg.find("Target frame: origin at the top-left corner of tag 0"), std::string::npos);
  // Tight spacing: each row's first id in the margin instead.
  Target tight = t;
  tight.spacing_mm = 10.5;
  int row_labels = 0;
  for (const BoardLabel& l : BoardLabels(tight)) row_labels += l.text.find_first_not_of("0123456789") == std::string::npos;
  EXPECT_EQ(row_labels, t.rows);
}

}  // namespace
}  // namespace avs::calib
