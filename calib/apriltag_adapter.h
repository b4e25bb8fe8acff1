#pragma once
// The one adapter over libapriltag (a C library). No apriltag type appears here: the detector
// and the tag families are owned by RAII objects in apriltag_adapter.cc.
//
// PIXEL CONVENTION. avs uses OpenCV's convention everywhere: the centre of pixel (column i,
// row j) is at (i, j), so pixel (i, j) covers [i-0.5, i+0.5] x [j-0.5, j+0.5]. libapriltag puts
// pixel centres at (i+0.5, j+0.5). AprilTagDetector::Detect is the ONE place that converts:
// every corner it returns is libapriltag's corner minus (0.5, 0.5). Nothing else in avs
// shifts by half a pixel.
//
// CORNER ORDER. Corner k of a detection is libapriltag's p[k]: for a tag seen upright (its
// bitmap as printed, image y down) p[0] is the bottom-left, p[1] the bottom-right, p[2] the
// top-right and p[3] the top-left corner of the tag's detection square. TagCorners
// (calib/target.h) uses the same order in the target frame.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace avs::calib {

// What a family looks like, read from libapriltag's family struct.
struct TagFamilyInfo {
  std::string name;         // "tag36h11"
  int num_codes = 0;        // ids 0 .. num_codes-1
  int width_at_border = 0;  // cells across the detection square (its corners are the tag corners)
  int total_width = 0;      // cells across the whole printed tag, white quiet zone included
  bool reversed_border = false;
  int min_hamming = 0;      // minimum Hamming distance between codes
};

// Every family libapriltag ships (tag36h11, tag25h9, tag16h5, tagCircle21h7, tagCircle49h12,
// tagCustom48h12, tagStandard41h12, tagStandard52h13).
std::vector<std::string> TagFamilyNames();
// nullopt for an unknown family name.
std::optional<TagFamilyInfo> FindTagFamily(const std::string& name);

// The printed tag as total_width x total_width cells, row-major, row 0 at the top, column 0 at
// the left; 0 = black, 255 = white (libapriltag's apriltag_to_image). Throws
// std::invalid_argument for an unknown family or an id out of range.
std::vector<uint8_t> TagBitmap(const std::string& family, int id);

// Detector settings; the defaults are libapriltag's apriltag_detector_create() defaults.
struct AprilTagSettings {
  double quad_decimate = 2.0;
  double quad_sigma = 0.0;
  bool refine_edges = true;
  double decode_sharpening = 0.25;
  int max_hamming = 2;  // bits corrected (apriltag_detector_add_family_bits)
  // avs's own step after libapriltag (calib/tag_corners.h): each tag's corners from quadratic
  // fits of its edges, unbiased through lens distortion. Off here (libapriltag's corners, as
  // upstream reports them); `avs detect` turns it on (calib/detection.h DetectOptions).
  bool refine_corners = false;
  bool operator==(const AprilTagSettings& o) const {
    return quad_decimate == o.quad_decimate && quad_sigma == o.quad_sigma &&
           refine_edges == o.refine_edges && decode_sharpening == o.decode_sharpening &&
           max_hamming == o.max_hamming && refine_corners == o.refine_corners;
  }
};

// One detection from libapriltag, corners already in OpenCV's pixel convention (and refined when
// AprilTagSettings::refine_corners; a tag whose edges cannot be measured keeps libapriltag's
// corners and says so: refinement_failed, and `avs detect` drops it, calib/detection.h).
struct RawTagDetection {
  int tag_id = -1;
  std::array<Eigen::Vector2d, 4> corners;  // px, OpenCV convention, libapriltag's order
  double decision_margin = 0;
  int hamming = 0;
  bool refinement_failed = false;  // refine_corners was asked for and RefineTagCorners failed
};

// One detector for one family. Not thread-safe: use one per thread. They are cheap: every
// detector of a family and max_hamming shares one decode table (built once, freed with the last
// detector), so a second thread costs neither the 0.12 s nor the ~45 MiB of building one.
class AprilTagDetector {
 public:
  // Throws std::invalid_argument for an unknown family.
  AprilTagDetector(const std::string& family, const AprilTagSettings& settings = {});
  ~AprilTagDetector();
  AprilTagDetector(const AprilTagDetector&) = delete;
  AprilTagDetector& operator=(const AprilTagDetector&) = delete;

  // gray: CV_8UC1. Detections in libapriltag's output order.
  std::vector<RawTagDetection> Detect(const cv::Mat& gray) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Decodes image bytes to 8-bit grey. Baseline JPEG (ending in its EOI marker) goes through
// libapriltag's own decoder (pjpeg, luma channel), as the upstream AprilTag tests do; other
// decoders move corners by up to ~0.14 px. PNG (and JPEG pjpeg cannot read, e.g. progressive or
// cut short) goes through DecodeGray8
// (calib/image_io.h: libpng / libjpeg, the pixels cv::imdecode(IMREAD_GRAYSCALE) gives). An
// empty Mat when the bytes cannot be decoded; *why (if given) then says why.
cv::Mat DecodeGrayImage(const std::string& bytes, std::string* why = nullptr);

}  // namespace avs::calib
