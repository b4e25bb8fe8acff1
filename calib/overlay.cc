#include "calib/overlay.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "calib/apriltag_adapter.h"
#include "model/io/atomic_file.h"
#include "model/io/input_file.h"

namespace avs::calib {

cv::Mat DrawDetections(const cv::Mat& gray, const std::vector<TagDetection>& tags) {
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
  return out;
}

std::string EncodeOverlayPng(const cv::Mat& gray) {
  std::vector<uchar> buf;
  cv::imencode(".png", gray, buf, {cv::IMWRITE_PNG_COMPRESSION, 3});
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
      outputs->Stage(path, EncodeOverlayPng(DrawDetections(gray, im.tags)));
      staged.push_back(path);
    }
  return staged;
}

}  // namespace avs::calib
