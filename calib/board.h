#pragma once
// Printable boards (`avs target`): a target at exact physical size, with a scale bar and the
// target definition in the bottom margin, so a printout can be checked with a ruler.
// Layout (mm): the tags' quiet zones, plus a margin of kBoardMarginMm on every side and a band
// of kBoardTextBandMm at the bottom for the text and the scale bar.
#include <string>

#include "calib/target.h"

namespace avs::calib {

inline constexpr double kBoardMarginMm = 15;
inline constexpr double kBoardTextBandMm = 28;

struct BoardPage {
  double width_mm = 0, height_mm = 0;
  double tags_left_mm = 0, tags_top_mm = 0;  // page position of the target frame's origin (from the top-left)
  double scale_bar_mm = 0;                   // length of the scale bar
};
BoardPage LayoutBoard(const Target& t);

// Vector PDF 1.4, one page of the board's exact size (Helvetica for the text, not embedded).
std::string BoardPdf(const Target& t, const std::string& title);
// SVG with width and height in mm.
std::string BoardSvg(const Target& t, const std::string& title);
// PNG (8-bit grey) at `dpi`, with a pHYs chunk so image viewers and printers know its size.
// Cell edges are rounded to whole pixels: at 300 dpi an edge is within 0.042 mm of its place.
std::string BoardPng(const Target& t, const std::string& title, double dpi);

// The lines printed in the margin.
std::vector<std::string> BoardCaption(const Target& t, const std::string& title);

}  // namespace avs::calib
