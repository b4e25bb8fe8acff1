#pragma once
// Printable boards (`avs target`): a target at exact physical size, with a scale bar and the
// target definition in the bottom margin, so a printout can be checked with a ruler.
// Layout (mm): the tags' quiet zones, plus a margin of kBoardMarginMm on every side and a band
// of kBoardTextBandMm at the bottom for the text and the scale bar.
#include <optional>
#include <string>
#include <vector>

#include "calib/target.h"

namespace avs::calib {

inline constexpr double kBoardMarginMm = 15;
inline constexpr double kBoardTextBandMm = 33;  // 4 caption lines and the scale bar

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

// Text placed on the board besides the caption: every tag's id (under the tag, in the white gap
// between quiet zones, or each row's first id in the left margin when the gap is too narrow), and
// the target frame's axes labels ("x", "y", "origin"); page mm from the top-left, y = baseline,
// size = text height in mm. The axes themselves are black lines in the top and left margins.
struct BoardLabel {
  double x, y, size;
  std::string text;
};
std::vector<BoardLabel> BoardLabels(const Target& t);

// Paper sizes for `avs target --paper`: A4, A3, letter, or WxHmm ("300x400mm"). nullopt when the
// name is none of these.
struct Paper {
  std::string name;
  double width_mm = 0, height_mm = 0;  // portrait
};
std::optional<Paper> ParsePaper(const std::string& name);
// Whether the board page (LayoutBoard: tags, quiet zones, 15 mm margins, the caption band) fits
// on the paper, portrait or landscape, and what to change when it does not. The board's own
// margins are wider than a printer's unprintable edge (about 5 mm), so fitting the page is enough.
struct PaperFit {
  bool fits = false;
  bool landscape = false;
  double spare_width_mm = 0, spare_height_mm = 0;  // in the orientation used
  std::string advice;                              // one paragraph, for either outcome
  // When it does not fit: the largest tag size (0.1 of the target's unit, in mm) with the same
  // spacing ratio, and the most rows and cols at the current size, in the better orientation.
  double suggested_tag_size_mm = 0, suggested_spacing_mm = 0;
  int max_rows = 0, max_cols = 0;
  bool suggestion_landscape = false;
};
PaperFit FitOnPaper(const Target& t, const Paper& paper);

// The lines printed in the margin.
std::vector<std::string> BoardCaption(const Target& t, const std::string& title);

}  // namespace avs::calib
