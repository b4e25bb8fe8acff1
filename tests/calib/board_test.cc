// Printable boards: exact physical size, every tag where the target file says.
#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <optional>
#include <regex>

#include "calib/apriltag_adapter.h"
#include "calib/board.h"

namespace avs::calib {
namespace {

Target Small() {
  Target t;
  t.rows = 2, t.cols = 3, t.tag_size_mm = 30, t.spacing_mm = 9, t.first_id = 5;
  return t;
}

struct PngResolution {
  uint32_t x_per_unit = 0, y_per_unit = 0;
  int unit = -1;
};

uint32_t BigEndian32(const std::string& s, size_t at) {
  uint32_t v = 0;
  for (size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<uint8_t>(s[at + i]);
  return v;
}

// Walks the PNG's chunks (length, type, data, CRC) to pHYs, wherever the encoder put it.
std::optional<PngResolution> ReadPhys(const std::string& png) {
  if (png.size() < 8 || png.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0) return std::nullopt;
  for (size_t at = 8; at + 12 <= png.size();) {
    const uint32_t length = BigEndian32(png, at);
    const std::string type = png.substr(at + 4, 4);
    if (at + 12 + length > png.size()) return std::nullopt;
    if (type == "pHYs" && length == 9)
      return PngResolution{BigEndian32(png, at + 8), BigEndian32(png, at + 12), static_cast<uint8_t>(png[at + 16])};
    if (type == "IEND") break;
    at += 12 + length;
  }
  return std::nullopt;
}

TEST(Board, PngHasEveryTagAtItsPlace) {
  const Target t = Small();
  const double dpi = 150;
  const std::string png = BoardPng(t, "test", dpi);
  // The printed size comes from the pHYs chunk: 150 dpi = 150 / 0.0254 m = 5905.5 → 5906 px/m
  // on both axes, unit byte 1 (metre).
  const std::optional<PngResolution> res = ReadPhys(png);
  ASSERT_TRUE(res) << "no pHYs chunk";
  EXPECT_EQ(res->x_per_unit, 5906u);
  EXPECT_EQ(res->y_per_unit, 5906u);
  EXPECT_EQ(res->unit, 1);
  const cv::Mat img = DecodeGrayImage(png);
  ASSERT_FALSE(img.empty());
  const BoardPage page = LayoutBoard(t);
  EXPECT_NEAR(img.cols, page.width_mm * dpi / 25.4, 0.51);
  EXPECT_NEAR(img.rows, page.height_mm * dpi / 25.4, 0.51);
  AprilTagDetector detector(t.family);
  std::map<int, RawTagDetection> found;
  for (const auto& d : detector.Detect(img)) found[d.tag_id] = d;
  ASSERT_EQ(found.size(), 6u);
  const double s = dpi / 25.4;
  for (int id : t.TagIds()) {
    ASSERT_TRUE(found.count(id)) << id;
    const auto corners = *TagCorners(t, id);
    for (int k = 0; k < 4; ++k) {
      // Raster pixel i covers [i, i+1) page units, so its centre (OpenCV's i) is at i + 0.5.
      const Eigen::Vector2d expected((page.tags_left_mm + corners[k].x()) * s - 0.5, (page.tags_top_mm + corners[k].y()) * s - 0.5);
      EXPECT_LT((found[id].corners[k] - expected).norm(), 0.6) << "tag " << id << " corner " << k;
    }
  }
}

TEST(Board, PdfAndSvgHaveTheExactPageSize) {
  const Target t = Small();
  const BoardPage page = LayoutBoard(t);
  const std::string pdf = BoardPdf(t, "test");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(pdf, m, std::regex(R"(/MediaBox \[0 0 ([\d.]+) ([\d.]+)\])")));
  EXPECT_NEAR(std::stod(m[1]), page.width_mm * 72 / 25.4, 1e-3);
  EXPECT_NEAR(std::stod(m[2]), page.height_mm * 72 / 25.4, 1e-3);
  // The xref offset points at the xref table.
  ASSERT_TRUE(std::regex_search(pdf, m, std::regex(R"(startxref\n(\d+))")));
  EXPECT_EQ(pdf.substr(std::stoul(m[1]), 4), "xref");
  EXPECT_NE(pdf.find("tag_size 30 mm \\(black square\\), spacing 9 mm"), std::string::npos);  // PDF escapes parentheses
  const std::string svg = BoardSvg(t, "test");
  char size[100];
  std::snprintf(size, sizeof size, "width=\"%gmm\"", page.width_mm);
  EXPECT_NE(svg.find(size), std::string::npos) << size;
  EXPECT_NE(svg.find("100 %"), std::string::npos);
}

}  // namespace
}  // namespace avs::calib
