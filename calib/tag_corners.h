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
// Each edge point is the centroid of the intensity gradient in a window of at most 0.4 cell each
// side, re-centred until it is symmetric about the point (so a blurred step is located without
// bias). Points within max(2 px, 0.6 cell) of a corner are not used. Two things would make the
// profile asymmetric, and each biased the corners outwards on small or tilted tags, which a
// camera calibration took for a larger focal length (fx, fy +0.07 px, ~1.5σ, in every seed:
// docs/arrangements.md, "avs calibrate"):
// - Sampling along the edge's normal near a corner of a sheared (perspective) tag crosses the
//   other edge's blur obliquely. Each point is sampled along the tag's grid line through it
//   instead (interpolated between the neighbouring edges' directions), along which everything
//   printed is the same: the other edge, and the data cells' ends, stay at one distance.
// - Where the data cell beside the border cell has the outside's colour, the border is a bar one
//   cell wide whose inner edge, of opposite sign, is a cell away: with cells of 2.5-4 px its blur
//   takes gradient off the window's inner side. There the profile across both edges is fitted by
//   a blurred bar (BarEdgeOffset in tag_corners.cc).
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

// One point of an edge (exposed for the tests): where the line p + t·q meets the edge. p: a point
// near the edge; dir: along the edge; n: its outward normal; q: the sampling direction, outwards
// (q·n > 0.2), the tag's grid line through p (RefineTagCorners interpolates it between the
// neighbouring edges); cell: the tag's cell across the edge (normal distance, px); h: the
// half-window of the gradient centroid (normal distance, px); sign: +1 when the outside is
// brighter; level, in: the grey level halfway between the sides, and the inside's. False when
// the edge cannot be measured there.
bool EdgePoint(const cv::Mat& gray, const Eigen::Vector2d& p, const Eigen::Vector2d& dir, const Eigen::Vector2d& n,
               const Eigen::Vector2d& q, double cell, double h, double sign, double level, double in,
               Eigen::Vector2d* point);

// The blurred bar that BarEdgeOffset (tag_corners.cc) fits across an edge point beside a data
// cell of the outside's colour, at τ (px along the sampling line), exposed for the tests:
//   v(τ) = a − b·(Φ((c − τ)/σ) − m·Φ((c − w − τ)/σ)),  x = (a, b, c, w, σ, m),
// with *jacobian (if given) its derivatives in x's order. Φ and φ from TabulatedNormal.
double BarProfile(const std::array<double, 6>& x, double tau, std::array<double, 6>* jacobian);

// The standard normal's distribution Φ(z) and, if density is given, its density φ(z), from the
// table the bar fit uses (within 3e-10 of 0.5·erfc(−z/√2) and exp(−z²/2)/√(2π) everywhere;
// std::erfc and std::exp were most of the fit's time).
double TabulatedNormal(double z, double* density);

}  // namespace avs::calib
