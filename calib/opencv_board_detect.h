#pragma once
// The one adapter over OpenCV's chessboard and ChArUco detectors (calib3d, and the aruco module
// of opencv_contrib 4.6 as Debian 12 ships it), and over ArUco's dictionaries (for rendering and
// printing ChArUco boards, calib/target.h).
//
// PIXEL CONVENTION. OpenCV's detectors report pixel centres at integer coordinates, which is
// avs's convention (calib/apriltag_adapter.h): no shift here.
//
// Detector choice (OpenCV 4.6), measured on avs's renders (tests/calib/board_kinds_test.cc,
// figures in docs/capture.md):
//  - Chessboards: cv::findChessboardCorners (adaptive threshold) finds the grid, falling back to
//    cv::findChessboardCornersSB when it fails; then cv::cornerSubPix in a window a quarter of
//    the smallest square (px) each side. findChessboardCornersSB's own corners were less
//    accurate on the renders (RMS 0.086 px, against 0.051 px for findChessboardCorners +
//    cornerSubPix) and its EXHAUSTIVE search is slow, so it only finds boards the classic one
//    misses (strong blur).
//  - ChArUco: cv::aruco::detectMarkers, then cv::aruco::interpolateCornersCharuco (the 4.6
//    contrib API; CharucoDetector only exists from 4.7) to know which corners both neighbouring
//    markers vouch for; each such corner is then placed by those markers' homography and
//    refined by cv::cornerSubPix inside the white gap around it. 4.6's own placement left about
//    0.5 px of error and let some corners jump to a marker's corner (RMS 1.8 px on the renders).
//
// ORIENTATION. A chessboard's corner order is made avs's (calib/target.h: id r·(cols-1)+c, row 0
// at the top of the printed board) here: the detector's grid is mirrored if its axes are
// left-handed in the image, then turned 180° if the square before corner 0 is white (the target
// file requires rows + cols odd, so the two orders differ in that square's colour). A grid that
// is part of a larger pattern (squares continue beyond its outer row) is refused, not returned.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "calib/target.h"

namespace avs::calib {

// OpenCV's predefined ArUco dictionaries by name (DICT_4X4_50, ..., DICT_APRILTAG_36h11).
std::vector<std::string> ArucoDictionaryNames();
// The number of markers of a dictionary, and its bits per side; nullopt for an unknown name.
struct ArucoDictionaryInfo {
  std::string name;
  int num_markers = 0;
  int marker_bits = 0;  // cells across the code; the marker is marker_bits + 2 cells with its border
};
std::optional<ArucoDictionaryInfo> FindArucoDictionary(const std::string& name);
// The printed marker as (marker_bits+2)² cells, row-major, row 0 at the top; 0 black, 255 white.
// Throws std::invalid_argument for an unknown dictionary or an id out of range.
std::vector<uint8_t> ArucoMarkerBitmap(const std::string& dictionary, int id);

// One detected point feature (chessboard or ChArUco inner corner), px, OpenCV convention.
struct PointFeature {
  int id = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
};

// Finds a chessboard target (every inner corner, or none). On failure returns false and *why says
// what was seen ("not found: every inner corner must be visible", "part of a larger pattern").
bool DetectChessboard(const Target& t, const cv::Mat& gray, std::vector<PointFeature>* corners, std::string* why);

// ArUco markers of one dictionary in an image (detectMarkers with OpenCV's default parameters,
// marker corners unrefined: they only seed the ChArUco corners, which are refined themselves).
struct ArucoMarkers {
  std::vector<int> ids;
  std::vector<std::vector<cv::Point2f>> corners;
};
ArucoMarkers DetectArucoMarkers(const std::string& dictionary, const cv::Mat& gray);
// The ChArUco corners of target t from the markers of its dictionary (markers not on t are
// ignored). Each corner needs both of its neighbouring markers (OpenCV's interpolation with
// minMarkers = 2): it is placed by their homography (8 point pairs) and refined by cornerSubPix
// inside the white gap between it and the markers; skipped where that gap is under 2 px.
std::vector<PointFeature> DetectCharucoCorners(const Target& t, const ArucoMarkers& markers, const cv::Mat& gray);

}  // namespace avs::calib
