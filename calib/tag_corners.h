#pragma once
// Sub-pixel AprilTag corners that do not assume straight edges (issue 13).
//
// WHY. libapriltag fits a straight line to each edge of a tag's detection square and reports the
// lines' intersections. Through a lens with distortion the edges are curved, and a straight fit
// moves every corner along the neighbouring edges by about 2/3 of the edge's sag (its bow over
// the chord). The shift grows with the tag's size in px squared and with the distortion at the
// tag's place in the image: a systematic error that a calibration takes for distortion
// (docs/arrangements.md, "avs calibrate", has the measurements). Here each edge is measured
// again, point by point across its length, and fitted by a QUADRATIC curve; the corners are the
// intersections of neighbouring curves. A straight edge stays straight (the fit's curvature is
// then ~0), so on a pinhole camera the corners are libapriltag's to within its own noise.
//
// Each edge point is the centroid of the intensity gradient along the edge's normal, in a window
// of at most 0.4 cell each side (the next edge inside the tag is a cell away), re-centred
// until it is symmetric about the point (so a blurred step is located without bias). Points
// within max(2 px, 0.6 cell) of a corner are not used (the other edge's blur reaches them).
#include <Eigen/Core>
#include <array>

#include <opencv2/core.hpp>

namespace avs::calib {

// Refines the four corners of one tag (px, OpenCV convention, libapriltag's corner order) in an
// 8-bit grey image. cells: cells across the detection square (TagFamilyInfo::width_at_border).
// Returns false and leaves *corners unchanged when an edge cannot be measured (too short, partly
// outside the image, too few edge points) or a corner would move by more than max(1.5 px,
// 0.3 cell) (then the detection was not what it seemed).
bool RefineTagCorners(const cv::Mat& gray, int cells, std::array<Eigen::Vector2d, 4>* corners);

}  // namespace avs::calib
