#include "calib/board.h"

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <vector>

#include "calib/apriltag_adapter.h"
#include "calib/image_io.h"

namespace avs::calib {
namespace {

// A black rectangle in page millimetres (from the top-left, y down).
struct Rect {
  double x, y, w, h;
};

// Where the axes are drawn: from (x0, y0) in page mm, `length` long, in the top and left margins.
struct BoardAxes {
  double x0, y0, length;
};
BoardAxes LayoutAxes(const Target& t, const BoardPage& page) {
  const double off = TargetQuietZoneMm(t) + kBoardMarginMm / 3;
  return {page.tags_left_mm - off, page.tags_top_mm - off, std::min(30.0, std::min(t.width_mm(), t.height_mm()))};
}

// Every black area of the board: runs of black cells merged along rows.
std::vector<Rect> BlackRects(const Target& t, const BoardPage& page) {
  std::vector<Rect> out;
  for (const InkRect& r : TargetInk(t))
    out.push_back({page.tags_left_mm + r.x0, page.tags_top_mm + r.y0, r.x1 - r.x0, r.y1 - r.y0});
  // The target frame's axes, in the margins beside the first tag (never in a quiet zone): x along
  // the top edge, y down the left edge, each a line with a stepped arrowhead, meeting at the
  // origin's row and column.
  // The x arrow starts straight above the origin, the y arrow straight left of it, each with a
  // short tick toward it.
  const BoardAxes ax = LayoutAxes(t, page);
  const double ox = page.tags_left_mm, oy = page.tags_top_mm;
  out.push_back({ox, ax.y0 - 0.2, ax.length, 0.4});
  out.push_back({ax.x0 - 0.2, oy, 0.4, ax.length});
  out.push_back({ox - 0.2, ax.y0, 0.4, 2.0});
  out.push_back({ax.x0, oy - 0.2, 2.0, 0.4});
  for (int i = 0; i < 4; ++i) {
    const double half = 0.3 * (4 - i), at = ax.length - 2 + 0.5 * i;
    out.push_back({ox + at, ax.y0 - half, 0.5, 2 * half});
    out.push_back({ax.x0 - half, oy + at, 2 * half, 0.5});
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
double CaptionTop(const BoardPage& page) { return page.height_mm - kBoardMarginMm - 23.5; }  // 4 lines above the scale bar

}  // namespace

BoardPage LayoutBoard(const Target& t) {
  const double quiet = TargetQuietZoneMm(t);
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

std::vector<BoardLabel> BoardLabels(const Target& t) {
  const BoardPage page = LayoutBoard(t);
  const double quiet = TargetQuietZoneMm(t);
  std::vector<BoardLabel> out;
  const BoardAxes ax = LayoutAxes(t, page);
  const double ox = page.tags_left_mm, oy = page.tags_top_mm;
  out.push_back({ox + ax.length + 1, ax.y0 + 1, 2.8, "x"});
  out.push_back({ax.x0 - 1, oy + ax.length + 3, 2.8, "y"});
  out.push_back({ox + 0.6, ax.y0 - 1.0, 2.0, "origin"});
  if (!t.is_apriltag()) {
    // Corner ids: each inner row's first id in the left margin, level with its corners.
    for (int row = 0; row + 1 < t.rows; ++row)
      out.push_back({1.5, page.tags_top_mm + (row + 1) * t.square_mm + 1, 2.5, std::to_string(row * (t.cols - 1))});
    return out;
  }
  // Tag ids: under each tag, in the white gap between neighbouring quiet zones when there is room
  // for text there; else each row's first id in the left margin.
  const double gap = t.spacing_mm - 2 * quiet;
  if (gap >= 1.2) {
    const double size = std::min(2.8, 0.75 * gap);
    for (int id : t.TagIds()) {
      const int k = id - t.first_id, row = k / t.cols, col = k % t.cols;
      out.push_back({page.tags_left_mm + col * t.pitch_mm(),
                     page.tags_top_mm + row * t.pitch_mm() + t.tag_size_mm + quiet + 0.85 * size + 0.05 * gap, size,
                     std::to_string(id)});
    }
  } else {
    for (int row = 0; row < t.rows; ++row)
      out.push_back({1.5, page.tags_top_mm + row * t.pitch_mm() + t.tag_size_mm / 2, 2.5,
                     std::to_string(t.first_id + row * t.cols)});
  }
  return out;
}

std::vector<std::string> BoardCaption(const Target& t, const std::string& title) {
  const double u = t.unit.millimetres;
  const std::string un = t.unit.name;
  std::vector<std::string> lines;
  if (!t.is_apriltag()) {
    const bool charuco = t.kind == TargetKind::kCharuco;
    lines.push_back(title + ": " + TargetKindName(t.kind) + ", " + std::to_string(t.rows) + " x " + std::to_string(t.cols) +
                    " squares, inner corners 0-" + std::to_string(t.num_features() - 1) + " (row-major from the top left)" +
                    (charuco ? ", markers " + t.dictionary + " " + std::to_string(t.first_id) + "-" +
                                   std::to_string(t.first_id + t.num_markers() - 1)
                             : std::string()));
    lines.push_back("square_size " + Fmt(t.square_mm / u) + " " + un +
                    (charuco ? ", marker_size " + Fmt(t.marker_mm / u) + " " + un + " (black border's outer edge)" : std::string()));
    const BoardPage p = LayoutBoard(t);
    lines.push_back("Print at 100 % (no fit to page). Scale bar: " + Fmt(p.scale_bar_mm) + " mm; check it and one square with a ruler.");
    lines.push_back("Target frame: origin at the top-left corner of the top-left black square (the x arrow starts above it), "
                    "x right, y down, z into the board.");
    return lines;
  }
  lines.push_back(title + ": " + t.family + ", " + std::to_string(t.rows) + " x " + std::to_string(t.cols) + " tags, ids " +
                  std::to_string(t.first_id) + "-" + std::to_string(t.first_id + t.num_tags() - 1) + " (row-major from the top left)");
  lines.push_back("tag_size " + Fmt(t.tag_size_mm / u) + " " + un + " (black square), spacing " + Fmt(t.spacing_mm / u) + " " +
                  un + " (gap), pitch " + Fmt(t.pitch_mm() / u) + " " + un);
  const BoardPage p = LayoutBoard(t);
  lines.push_back("Print at 100 % (no fit to page). Scale bar: " + Fmt(p.scale_bar_mm) + " mm; check it and one tag with a ruler.");
  lines.push_back("Target frame: origin at the top-left corner of tag " + std::to_string(t.first_id) +
                  "'s black square (the x arrow starts above it, the y arrow beside it), x right, y down, z into the board.");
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
  for (const BoardLabel& l : BoardLabels(t))
    content << "BT /F1 " << Fmt(l.size * pt) << " Tf " << Fmt(l.x * pt) << " " << Fmt((H - l.y) * pt) << " Td ("
            << Escape(l.text, true) << ") Tj ET\n";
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
  for (const BoardLabel& l : BoardLabels(t))
    s << "<text x=\"" << Fmt(l.x) << "\" y=\"" << Fmt(l.y) << "\" font-size=\"" << Fmt(l.size) << "\">" << Escape(l.text, false)
      << "</text>\n";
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
  for (const BoardLabel& l : BoardLabels(t))
    cv::putText(img, l.text, cv::Point(static_cast<int>(l.x * s), static_cast<int>(l.y * s)), cv::FONT_HERSHEY_SIMPLEX,
                l.size * s / 22.0, cv::Scalar(0), std::max(1, static_cast<int>(std::lround(0.09 * l.size * s))), cv::LINE_AA);
  cv::putText(img, Fmt(page.scale_bar_mm) + " mm",
              cv::Point(static_cast<int>((kBoardMarginMm + page.scale_bar_mm + 3) * s),
                        static_cast<int>((page.height_mm - kBoardMarginMm - 2.3) * s)),
              cv::FONT_HERSHEY_SIMPLEX, text_scale, cv::Scalar(0), thickness, cv::LINE_AA);
  const std::vector<uint8_t> buf = EncodePng(img, 9);
  std::string png(buf.begin(), buf.end());
  // Insert a pHYs chunk (pixels per metre) right after IHDR (8-byte signature + 25-byte IHDR).
  const uint32_t ppm = static_cast<uint32_t>(std::lround(dpi / 0.0254));
  const std::string body = "pHYs" + Be32(ppm) + Be32(ppm) + std::string(1, '\1');
  const std::string chunk = Be32(9) + body + Be32(Crc32(body));
  png.insert(33, chunk);
  return png;
}

std::optional<Paper> ParsePaper(const std::string& name) {
  std::string n;
  for (char c : name) n += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (n == "a4") return Paper{"A4", 210, 297};
  if (n == "a3") return Paper{"A3", 297, 420};
  if (n == "letter") return Paper{"letter", 215.9, 279.4};
  double w = 0, h = 0;
  char tail[8] = {0};
  if (std::sscanf(n.c_str(), "%lfx%lf%7s", &w, &h, tail) == 3 && std::string(tail) == "mm" && w > 0 && h > 0 && w < 1e5 &&
      h < 1e5)
    return Paper{name, std::min(w, h), std::max(w, h)};
  return std::nullopt;
}

PaperFit FitOnPaper(const Target& t, const Paper& paper) {
  const BoardPage page = LayoutBoard(t);
  PaperFit f;
  const bool portrait = page.width_mm <= paper.width_mm && page.height_mm <= paper.height_mm;
  const bool landscape = page.width_mm <= paper.height_mm && page.height_mm <= paper.width_mm;
  const std::string size = Fmt(page.width_mm) + " x " + Fmt(page.height_mm) + " mm";
  const std::string paper_size = paper.name + " (" + Fmt(paper.width_mm) + " x " + Fmt(paper.height_mm) + " mm)";
  if (portrait || landscape) {
    f.fits = true;
    // Prefer the orientation that leaves the board most room evenly (portrait on a tie).
    f.landscape = !portrait;
    const double pw = f.landscape ? paper.height_mm : paper.width_mm, ph = f.landscape ? paper.width_mm : paper.height_mm;
    f.spare_width_mm = pw - page.width_mm;
    f.spare_height_mm = ph - page.height_mm;
    f.advice = "the board (" + size + ", its 15 mm margins and caption included) fits on " + paper_size + " " +
               (f.landscape ? "landscape" : "portrait") + " with " + Fmt(f.spare_width_mm) + " mm to spare across and " +
               Fmt(f.spare_height_mm) + " mm down; print at 100 % (no fit to page) and check the scale bar";
    return f;
  }
  // What would fit: the largest tag (square) size with the same spacing ratio, or fewer tags
  // (squares) at this size.
  const bool tags = t.is_apriltag();
  const double size_mm = tags ? t.tag_size_mm : t.square_mm;
  const double qf = TargetQuietZoneMm(t) / size_mm;
  const double rho = tags ? t.spacing_mm / t.tag_size_mm : 0;
  const double spacing_mm = tags ? t.spacing_mm : 0;
  const double cw = t.cols + (t.cols - 1) * rho + 2 * qf, ch = t.rows + (t.rows - 1) * rho + 2 * qf;
  const double m = kBoardMarginMm, band = kBoardTextBandMm;
  auto largest = [&](double pw, double ph) { return std::min((pw - 2 * m) / cw, (ph - 2 * m - band) / ch); };
  const double a_port = largest(paper.width_mm, paper.height_mm), a_land = largest(paper.height_mm, paper.width_mm);
  const bool land = a_land > a_port;
  const double a = std::max(a_port, a_land);
  const double pw = land ? paper.height_mm : paper.width_mm, ph = land ? paper.width_mm : paper.height_mm;
  const double quiet = size_mm * qf;
  const int cols = static_cast<int>(std::floor((pw - 2 * m - 2 * quiet + spacing_mm) / t.pitch_mm()));
  const int rows = static_cast<int>(std::floor((ph - 2 * m - band - 2 * quiet + spacing_mm) / t.pitch_mm()));
  const double u = t.unit.millimetres;
  f.suggested_tag_size_mm = std::floor(a / u * 10) / 10 * u;
  f.suggested_spacing_mm = std::floor(a * rho / u * 10) / 10 * u;
  f.max_rows = std::max(0, std::min(rows, t.rows));
  f.max_cols = std::max(0, std::min(cols, t.cols));
  f.suggestion_landscape = land;
  f.advice = "the board (" + size + ", its 15 mm margins and caption included) does not fit on " + paper_size +
             " in either orientation. Change one of: " + (tags ? "tag_size" : "square_size") + " to at most " +
             Fmt(std::floor(a / u * 10) / 10) + " " + t.unit.name +
             (tags ? " with spacing " + Fmt(std::floor(a * rho / u * 10) / 10) + " " + t.unit.name : std::string()) +
             " (the same proportions, " + (land ? "landscape" : "portrait") + ")";
  if (cols >= 1 && rows >= 1)
    f.advice += "; or at most " + std::to_string(std::min(rows, t.rows)) + " rows x " + std::to_string(std::min(cols, t.cols)) +
                " cols at this " + (tags ? "tag" : "square") + " size (" + (land ? "landscape" : "portrait") + ")";
  f.advice += paper.width_mm * paper.height_mm < 297.0 * 420.0 ? "; or a larger paper (A3 is 297 x 420 mm, or --paper WxHmm)"
                                                                : "; or a larger sheet (--paper WxHmm, e.g. for a plotter)";
  return f;
}

}  // namespace avs::calib
