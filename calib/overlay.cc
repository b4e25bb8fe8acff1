#include "calib/overlay.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "calib/apriltag_adapter.h"
#include "calib/image_io.h"
#include "model/io/atomic_file.h"
#include "model/io/input_file.h"

namespace avs::calib {

cv::Mat DrawDetections(const cv::Mat& gray, const std::vector<TagDetection>& tags,
                       const std::vector<PointDetection>& points) {
  cv::Mat out = gray.clone();
  const int scale = std::max(1, static_cast<int>(std::lround(std::max(gray.cols, gray.rows) / 640.0)));
  // Sub-pixel drawing: 4 fractional bits, so a corner lands where the detector put it.
  constexpr int kShift = 4;
  auto pt = [](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(std::lround(p.x() * (1 << kShift))), static_cast<int>(std::lround(p.y() * (1 << kShift))));
  };
  for (const TagDetection& t : tags) {
    std::vector<cv::Point> poly;
    for (const Eigen::Vector2d& c : t.corners) poly.push_back(pt(c));
    for (int pass = 0; pass < 2; ++pass) {
      const cv::Scalar colour(pass ? 255 : 0);
      const int thick = pass ? scale : 3 * scale;
      cv::polylines(out, poly, true, colour, thick, cv::LINE_AA, kShift);
      for (int k = 0; k < 4; ++k) cv::circle(out, poly[k], (k ? 3 : 6) * scale << kShift, colour, thick, cv::LINE_AA, kShift);
    }
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& c : t.corners) centre += c / 4;
    const std::string id = std::to_string(t.tag_id);
    const double font = 0.5 * scale;
    int base = 0;
    const cv::Size sz = cv::getTextSize(id, cv::FONT_HERSHEY_SIMPLEX, font, scale, &base);
    const cv::Point at(static_cast<int>(centre.x()) - sz.width / 2, static_cast<int>(centre.y()) + sz.height / 2);
    cv::putText(out, id, at, cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(0), 3 * scale, cv::LINE_AA);
    cv::putText(out, id, at, cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(255), scale, cv::LINE_AA);
  }
  // Chessboard / ChArUco corners: a ring on each, its id beside it.
  for (const PointDetection& p : points) {
    for (int pass = 0; pass < 2; ++pass) {
      const cv::Scalar colour(pass ? 255 : 0);
      cv::circle(out, pt(p.pixel), 4 * scale << kShift, colour, pass ? scale : 3 * scale, cv::LINE_AA, kShift);
      cv::putText(out, std::to_string(p.id), cv::Point(static_cast<int>(p.pixel.x()) + 5 * scale, static_cast<int>(p.pixel.y()) - 5 * scale),
                  cv::FONT_HERSHEY_SIMPLEX, 0.35 * scale, colour, pass ? scale : 3 * scale, cv::LINE_AA);
    }
  }
  return out;
}

std::string EncodeOverlayPng(const cv::Mat& gray) {
  const std::vector<uint8_t> buf = EncodePng(gray, 3);  // libpng directly: no imgcodecs (issue 15)
  return std::string(buf.begin(), buf.end());
}

std::vector<std::string> StageDetectionOverlays(const Dataset& dataset, const DatasetDetections& detections,
                                                const std::string& dir, io::OutputSet* outputs) {
  std::vector<std::string> staged;
  for (size_t f = 0; f < detections.images.size(); ++f)
    for (const ImageDetections& im : detections.images[f]) {
      if (im.status != ImageStatus::kOk) continue;
      const cv::Mat gray = DecodeGrayImage(io::ReadInputFile(dataset.dir + "/" + im.path));
      if (gray.empty()) continue;
      const std::string path = dir + "/" + dataset.frames[f].id + "-" + dataset.head.head.cameras()[im.camera].name + ".png";
      outputs->Stage(path, EncodeOverlayPng(DrawDetections(gray, im.tags, im.points)));
      staged.push_back(path);
    }
  return staged;
}

std::vector<CornerResidual> IdentifiedCornerResiduals(const CaptureData& data, const IdentifyOptions& options,
                                                      const IdentificationResult& result) {
  const IdentifyProblem p = BuildIdentifyProblem(data, options);
  const CornerResiduals e = EvaluateCorners(p, result.estimate, result.frame_local);
  std::vector<CornerResidual> out(data.observations.size());
  for (size_t i = 0; i < out.size(); ++i) {
    const CornerObservation& o = data.observations[i];
    out[i] = {o.frame, o.camera, o.tag_id, o.corner, o.pixel, e.residuals[i], static_cast<bool>(e.ok[i])};
  }
  return out;
}

cv::Mat DrawResiduals(const cv::Mat& gray, const std::vector<const CornerResidual*>& corners, double scale) {
  cv::Mat out = gray.clone();
  const int s = std::max(1, static_cast<int>(std::lround(std::max(gray.cols, gray.rows) / 640.0)));
  constexpr int kShift = 4;
  auto pt = [](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(std::lround(p.x() * (1 << kShift))), static_cast<int>(std::lround(p.y() * (1 << kShift))));
  };
  for (int pass = 0; pass < 2; ++pass) {
    const cv::Scalar colour(pass ? 255 : 0);
    const int thick = pass ? s : 3 * s;
    for (const CornerResidual* c : corners) {
      if (!c->ok) continue;
      const Eigen::Vector2d projected = c->observed + c->residual;
      cv::circle(out, pt(c->observed), 4 * s << kShift, colour, thick, cv::LINE_AA, kShift);
      const Eigen::Vector2d d(2.5 * s, 2.5 * s), e(2.5 * s, -2.5 * s);
      cv::line(out, pt(projected - d), pt(projected + d), colour, thick, cv::LINE_AA, kShift);
      cv::line(out, pt(projected - e), pt(projected + e), colour, thick, cv::LINE_AA, kShift);
      cv::line(out, pt(c->observed), pt(c->observed + scale * c->residual), colour, thick, cv::LINE_AA, kShift);
    }
  }
  const std::string legend = "o observed, x reprojected, line: residual x " + std::to_string(static_cast<int>(scale));
  cv::putText(out, legend, cv::Point(8 * s, out.rows - 8 * s), cv::FONT_HERSHEY_SIMPLEX, 0.45 * s, cv::Scalar(0), 3 * s, cv::LINE_AA);
  cv::putText(out, legend, cv::Point(8 * s, out.rows - 8 * s), cv::FONT_HERSHEY_SIMPLEX, 0.45 * s, cv::Scalar(255), s, cv::LINE_AA);
  return out;
}

std::vector<std::string> StageResidualOverlays(const Dataset& dataset, const CaptureData& data,
                                               const std::vector<CornerResidual>& residuals, double scale,
                                               const std::string& dir, io::OutputSet* outputs) {
  std::vector<std::string> staged;
  const int nc = dataset.head.head.num_cameras();
  for (int f = 0; f < data.num_frames(); ++f) {
    int df = -1;
    for (size_t k = 0; k < dataset.frames.size(); ++k)
      if (dataset.frames[k].id == data.FrameName(f)) df = static_cast<int>(k);
    if (df < 0) continue;
    for (int c = 0; c < nc; ++c) {
      std::vector<const CornerResidual*> mine;
      for (const CornerResidual& r : residuals)
        if (r.frame == f && r.camera == c) mine.push_back(&r);
      if (mine.empty()) continue;
      const cv::Mat gray = DecodeGrayImage(io::ReadInputFile(dataset.dir + "/" + dataset.frames[df].images[c]));
      if (gray.empty()) continue;
      const std::string path = dir + "/" + dataset.frames[df].id + "-" + dataset.head.head.cameras()[c].name + ".png";
      outputs->Stage(path, EncodeOverlayPng(DrawResiduals(gray, mine, scale)));
      staged.push_back(path);
    }
  }
  return staged;
}

int CoverageMap::CellsCovered() const {
  int n = 0;
  for (int v : counts) n += v > 0;
  return n;
}

std::vector<CoverageMap> CornerCoverage(const CaptureData& data) {
  std::vector<CoverageMap> maps(data.intrinsics.size());
  for (size_t c = 0; c < maps.size(); ++c) {
    maps[c].width = data.intrinsics[c].width;
    maps[c].height = data.intrinsics[c].height;
    maps[c].counts.assign(maps[c].cols * maps[c].rows, 0);
  }
  for (const CornerObservation& o : data.observations) {
    CoverageMap& m = maps[o.camera];
    if (m.width <= 0 || m.height <= 0) continue;
    const int i = std::clamp(static_cast<int>(std::floor((o.pixel.x() + 0.5) * m.cols / m.width)), 0, m.cols - 1);
    const int j = std::clamp(static_cast<int>(std::floor((o.pixel.y() + 0.5) * m.rows / m.height)), 0, m.rows - 1);
    ++m.counts[j * m.cols + i];
  }
  return maps;
}

std::string FormatCoverage(const Head& head, const std::vector<CoverageMap>& maps) {
  std::string s = "corner coverage (image split " + std::to_string(maps.empty() ? 0 : maps[0].cols) + " x " +
                  std::to_string(maps.empty() ? 0 : maps[0].rows) + "; '.' none, 1-9 by share of the fullest cell, '#' fullest):\n";
  for (size_t c = 0; c < maps.size(); ++c) {
    const CoverageMap& m = maps[c];
    const int most = m.counts.empty() ? 0 : *std::max_element(m.counts.begin(), m.counts.end());
    s += "  " + head.cameras()[c].name + ": " + std::to_string(m.CellsCovered()) + " of " + std::to_string(m.cols * m.rows) +
         " cells\n";
    for (int j = 0; j < m.rows; ++j) {
      s += "    ";
      for (int i = 0; i < m.cols; ++i) {
        const int v = m.counts[j * m.cols + i];
        s += v == 0 ? '.' : v == most ? '#' : static_cast<char>('1' + std::min(8, 9 * v / std::max(1, most)));
      }
      s += "\n";
    }
  }
  return s;
}

}  // namespace avs::calib
