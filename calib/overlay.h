#pragma once
// Seeing what the detector saw (`avs detect --overlay DIR`, docs/formats.md): each image with its
// kept tags outlined, their corners marked (corner 0 larger, the TagCorners order going round)
// and their ids written at their centres. Grey 8-bit PNG, like the images themselves.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "calib/dataset.h"
#include "calib/detection.h"
#include "calib/identify.h"

namespace avs::io {
class OutputSet;
}

namespace avs::calib {

// The image with the detections drawn on it (black with a white core, visible on any background).
cv::Mat DrawDetections(const cv::Mat& gray, const std::vector<TagDetection>& tags,
                       const std::vector<PointDetection>& points = {});

// The one place overlays are encoded (PNG).
std::string EncodeOverlayPng(const cv::Mat& gray);

// Stages `dir`/<frame>-<camera>.png for every image that was read; returns the paths staged.
// Images are decoded again from the dataset (overlays are for looking, not for speed).
std::vector<std::string> StageDetectionOverlays(const Dataset& dataset, const DatasetDetections& detections,
                                                const std::string& dir, io::OutputSet* outputs);

// ---- After `avs identify` ----

// One corner's residual at the solution: projected − observed, px (the identification's own
// residual, calib/identify.h EvaluateCorners, so what is drawn is what was minimised).
struct CornerResidual {
  int frame = 0, camera = 0, tag_id = 0, corner = 0;
  Eigen::Vector2d observed = Eigen::Vector2d::Zero();  // px, OpenCV convention
  Eigen::Vector2d residual = Eigen::Vector2d::Zero();  // px
  bool ok = true;  // false: the point fell behind the camera (no residual)
};
std::vector<CornerResidual> IdentifiedCornerResiduals(const CaptureData& data, const IdentifyOptions& options,
                                                      const IdentificationResult& result);

// The image with each observed corner circled, its reprojection crossed, and the residual drawn
// from the observation, `scale` times its length (so a 0.3 px residual is visible).
cv::Mat DrawResiduals(const cv::Mat& gray, const std::vector<const CornerResidual*>& corners, double scale);
// Stages `dir`/<frame>-<camera>.png for every image of `dataset` with observations.
std::vector<std::string> StageResidualOverlays(const Dataset& dataset, const CaptureData& data,
                                               const std::vector<CornerResidual>& residuals, double scale,
                                               const std::string& dir, io::OutputSet* outputs);

// Where in each image corners were observed: counts on a cols × rows grid of the image.
struct CoverageMap {
  int cols = 8, rows = 6;
  int width = 0, height = 0;  // px
  std::vector<int> counts;    // rows × cols, row-major from the top left
  int CellsCovered() const;
};
std::vector<CoverageMap> CornerCoverage(const CaptureData& data);
// A text map per camera ('.' no corner, then 1-9 by count decile, '#' the most), for the report.
std::string FormatCoverage(const Head& head, const std::vector<CoverageMap>& maps);

}  // namespace avs::calib
