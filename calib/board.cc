#include "calib/board.h"

#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <vector>

#include "calib/apriltag_adapter.h"

namespace avs::calib {
namespace {

// A black rectangle in page millimetres (from the top-left, y down).
struct Rect {
  double x, y, w, h;
};

// Every black area of the board: runs of black cells merged along rows.
std::vector<Rect> BlackRects(const Target& t, const BoardPage& page) {
  const TagFamilyInfo fam = *FindTagFamily(t.family);
  const double cell = t.tag_size_mm / fam.width_at_border;
  const double quiet = cell * (fam.total_width - fam.width_at_border) / 2;
  std::vector<Rect> out;
  for (int id : t.TagIds()) {
    const int k = id - t.first_id, row = k / t.cols, col = k % t.cols;
    const std::vector<uint8_t> bits = TagBitmap(t.family, id);
    const double x0 = page.tags_left_mm + col * t.pitch_mm() - quiet, y0 = page.tags_top_mm + row * t.pitch_mm() - quiet;
    for (int y = 0; y < fam.total_width; ++y) {
      int x = 0;
      while (x < fam.total_width) {
        if (bits[y * fam.total_width + x]) {
          ++x;
          continue;
        }
        int e = x;
        while (e < fam.total_width && !bits[y * fam.total_width + e]) ++e;
        out.push_back({x0 + x * cell, y0 + y * cell, (e - x) * cell, cell});
        x = e;
      }
    }
  }
  // Scale bar: a bar with end ticks, in the text band.
  const double bar_y = page.height_mm - kBoardMarginMm - 3;
  out.push_back({kBoardMarginMm, bar_y, page.scale_bar_mm, 0.8});
  for (double x : {0.0, page.scale_bar_mm - 0.3}) out.push_back({kBoardMarginMm + x, bar_y - 3, 0.3, 3.8});
  for (int i = 1; i < 10; ++i) out.push_back({kBoardMarginMm + page.scale_bar_mm * i / 10 - 0.15, bar_y - 1.5, 0.3, 1.5});
  return out;
}

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", v);
  std::string s = buf;
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

std::string Escape(const std::string& s, bool pdf) {
  std::string out;
  for (char c : s) {
    if (pdf && (c == '(' || c == ')' || c == '\\')) out += '\\';
    if (!pdf && c == '<') { out += "&lt;"; continue; }
    if (!pdf && c == '&') { out += "&amp;"; continue; }
    out += c;
  }
  return out;
}

uint32_t Crc32(const std::string& data) {
  uint32_t c = 0xFFFFFFFFu;
  for (unsigned char b : data) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return c ^ 0xFFFFFFFFu;
}

std::string Be32(uint32_t v) {
  return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8), static_cast<char>(v)};
}

// Baseline of the first caption line (page mm from the top); lines are 4.5 mm apart, above the
// scale bar.
double CaptionTop(const BoardPage& page) { return page.height_mm - kBoardMarginMm - 19; }

}  // namespace

BoardPage LayoutBoard(const Target& t) {
  const TagFamilyInfo fam = *FindTagFamily(t.family);
  const double quiet = t.tag_size_mm / fam.width_at_border * (fam.total_width - fam.width_at_border) / 2;
  BoardPage p;
  p.tags_left_mm = kBoardMarginMm + quiet;
  p.tags_top_mm = kBoardMarginMm + quiet;
  p.width_mm = t.width_mm() + 2 * (kBoardMarginMm + quiet);
  p.height_mm = t.height_mm() + 2 * (kBoardMarginMm + quiet) + kBoardTextBandMm;
  const double room = p.width_mm - 2 * kBoardMarginMm;
  for (double bar : {100.0, 50.0, 20.0, 10.0}) {
    if (bar <= room) {
      p.scale_bar_mm = bar;
      break;
    }
  }
  if (p.scale_bar_mm == 0) p.scale_bar_mm = std::floor(room);
  return p;
}

std::vector<std::string> BoardCaption(const Target& t, const std::string& title) {
  const double u = t.unit.millimetres;
  const std::string un = t.unit.name;
  std::vector<std::string> lines;
  lines.push_back(title + ": " + t.family + ", " + std::to_string(t.rows) + " x " + std::to_string(t.cols) + " tags, ids " +
                  std::to_string(t.first_id) + "-" + std::to_string(t.first_id + t.num_tags() - 1) + " (row-major from the top left)");
  lines.push_back("tag_size " + Fmt(t.tag_size_mm / u) + " " + un + " (black square), spacing " + Fmt(t.spacing_mm / u) + " " +
                  un + " (gap), pitch " + Fmt(t.pitch_mm() / u) + " " + un);
  const BoardPage p = LayoutBoard(t);
  lines.push_back("Print at 100 % (no fit to page). Scale bar: " + Fmt(p.scale_bar_mm) + " mm; check it and one tag with a ruler.");
  return lines;
}

std::string BoardPdf(const Target& t, const std::string& title) {
  const BoardPage page = LayoutBoard(t);
  const double pt = 72.0 / 25.4;
  const double H = page.height_mm;
  std::ostringstream content;
  content << "0 g\n";
  for (const Rect& r : BlackRects(t, page))
    content << Fmt(r.x * pt) << " " << Fmt((H - r.y - r.h) * pt) << " " << Fmt(r.w * pt) << " " << Fmt(r.h * pt) << " re\n";
  content << "f\n";
  const std::vector<std::string> caption = BoardCaption(t, title);
  double y = CaptionTop(page);
  for (const std::string& line : caption) {
    content << "BT /F1 8 Tf " << Fmt(kBoardMarginMm * pt) << " " << Fmt((H - y) * pt) << " Td (" << Escape(line, true) << ") Tj ET\n";
    y += 4.5;
  }
  content << "BT /F1 8 Tf " << Fmt((kBoardMarginMm + page.scale_bar_mm + 3) * pt) << " " << Fmt((kBoardMarginMm + 2.3) * pt)
          << " Td (" << Fmt(page.scale_bar_mm) << " mm) Tj ET\n";
  const std::string stream = content.str();
  std::vector<std::string> objects = {
      "<< /Type /Catalog /Pages 2 0 R >>",
      "<< /Type /Pages /Kids [3 0 R] /Count 1 >>",
      "<< /Type /Page /Parent 2 0 R /MediaBox [0 0 " + Fmt(page.width_mm * pt) + " " + Fmt(H * pt) +
          "] /Resources << /Font << /F1 5 0 R >> >> /Contents 4 0 R >>",
      "<< /Length " + std::to_string(stream.size()) + " >>\nstream\n" + stream + "endstream",
      "<< /Type /Font /Subtype /Type1 /BaseFont /Helvetica >>",
  };
  std::string out = "%PDF-1.4\n";
  std::vector<size_t> offsets;
  for (size_t i = 0; i < objects.size(); ++i) {
    offsets.push_back(out.size());
    out += std::to_string(i + 1) + " 0 obj\n" + objects[i] + "\nendobj\n";
  }
  const size_t xref = out.size();
  out += "xref\n0 " + std::to_string(objects.size() + 1) + "\n0000000000 65535 f \n";
  for (size_t o : offsets) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%010zu 00000 n \n", o);
    out += buf;
  }
  out += "trailer\n<< /Size " + std::to_string(objects.size() + 1) + " /Root 1 0 R >>\nstartxref\n" + std::to_string(xref) +
         "\n%%EOF\n";
  return out;
}

std::string BoardSvg(const Target& t, const std::string& title) {
  const BoardPage page = LayoutBoard(t);
  std::ostringstream s;
  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << Fmt(page.width_mm) << "mm\" height=\"" << Fmt(page.height_mm)
    << "mm\" viewBox=\"0 0 " << Fmt(page.width_mm) << " " << Fmt(page.height_mm) << "\">\n"
    << "<rect x=\"0\" y=\"0\" width=\"" << Fmt(page.width_mm) << "\" height=\"" << Fmt(page.height_mm) << "\" fill=\"white\"/>\n"
    << "<g fill=\"black\" shape-rendering=\"crispEdges\">\n";
  for (const Rect& r : BlackRects(t, page))
    s << "<rect x=\"" << Fmt(r.x) << "\" y=\"" << Fmt(r.y) << "\" width=\"" << Fmt(r.w) << "\" height=\"" << Fmt(r.h) << "\"/>\n";
  s << "</g>\n<g font-family=\"Helvetica, Arial, sans-serif\" font-size=\"2.8\">\n";
  double y = CaptionTop(page);
  for (const std::string& line : BoardCaption(t, title)) {
    s << "<text x=\"" << Fmt(kBoardMarginMm) << "\" y=\"" << Fmt(y) << "\">" << Escape(line, false) << "</text>\n";
    y += 4.5;
  }
  s << "<text x=\"" << Fmt(kBoardMarginMm + page.scale_bar_mm + 3) << "\" y=\"" << Fmt(page.height_mm - kBoardMarginMm - 2.3)
    << "\">" << Fmt(page.scale_bar_mm) << " mm</text>\n</g>\n</svg>\n";
  return s.str();
}

std::string BoardPng(const Target& t, const std::string& title, double dpi) {
  const BoardPage page = LayoutBoard(t);
  const double s = dpi / 25.4;  // px per mm
  const int w = static_cast<int>(std::lround(page.width_mm * s)), h = static_cast<int>(std::lround(page.height_mm * s));
  cv::Mat img(h, w, CV_8UC1, cv::Scalar(255));
  for (const Rect& r : BlackRects(t, page)) {
    const int x0 = static_cast<int>(std::lround(r.x * s)), y0 = static_cast<int>(std::lround(r.y * s));
    const int x1 = static_cast<int>(std::lround((r.x + r.w) * s)), y1 = static_cast<int>(std::lround((r.y + r.h) * s));
    if (x1 > x0 && y1 > y0) img(cv::Rect(x0, y0, x1 - x0, y1 - y0)).setTo(0);
  }
  const double text_scale = 2.8 * s / 22.0;  // Hershey simplex is about 22 units tall at scale 1
  const int thickness = std::max(1, static_cast<int>(std::lround(0.25 * s)));
  double y = CaptionTop(page);
  for (const std::string& line : BoardCaption(t, title)) {
    cv::putText(img, line, cv::Point(static_cast<int>(kBoardMarginMm * s), static_cast<int>(y * s)), cv::FONT_HERSHEY_SIMPLEX,
                text_scale, cv::Scalar(0), thickness, cv::LINE_AA);
    y += 4.5;
  }
  cv::putText(img, Fmt(page.scale_bar_mm) + " mm",
              cv::Point(static_cast<int>((kBoardMarginMm + page.scale_bar_mm + 3) * s),
                        static_cast<int>((page.height_mm - kBoardMarginMm - 2.3) * s)),
              cv::FONT_HERSHEY_SIMPLEX, text_scale, cv::Scalar(0), thickness, cv::LINE_AA);
  std::vector<uchar> buf;
  cv::imencode(".png", img, buf, {cv::IMWRITE_PNG_COMPRESSION, 9});
  std::string png(buf.begin(), buf.end());
  // Insert a pHYs chunk (pixels per metre) right after IHDR (8-byte signature + 25-byte IHDR).
  const uint32_t ppm = static_cast<uint32_t>(std::lround(dpi / 0.0254));
  const std::string body = "pHYs" + Be32(ppm) + Be32(ppm) + std::string(1, '\1');
  const std::string chunk = Be32(9) + body + Be32(Crc32(body));
  png.insert(33, chunk);
  return png;
}

}  // namespace avs::calib
