#pragma once
// Seeing what the detector saw (`avs detect --overlay DIR`, docs/formats.md): each image with its
// kept tags outlined, their corners marked (corner 0 larger, the TagCorners order going round)
// and their ids written at their centres. Grey 8-bit PNG, like the images themselves.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "calib/dataset.h"
#include "calib/detection.h"

namespace avs::io {
class OutputSet;
}

namespace avs::calib {

// The image with the detections drawn on it (black with a white core, visible on any background).
cv::Mat DrawDetections(const cv::Mat& gray, const std::vector<TagDetection>& tags);

// The one place overlays are encoded (PNG).
std::string EncodeOverlayPng(const cv::Mat& gray);

// Stages `dir`/<frame>-<camera>.png for every image that was read; returns the paths staged.
// Images are decoded again from the dataset (overlays are for looking, not for speed).
std::vector<std::string> StageDetectionOverlays(const Dataset& dataset, const DatasetDetections& detections,
                                                const std::string& dir, io::OutputSet* outputs);

}  // namespace avs::calib
