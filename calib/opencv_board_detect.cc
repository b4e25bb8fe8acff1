#include "calib/opencv_board_detect.h"

#include <algorithm>
#include <map>
#include <cmath>
#include <stdexcept>

#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace avs::calib {
namespace {

// In the order of cv::aruco::PREDEFINED_DICTIONARY_NAME (its values 0..20).
const char* const kDictionaryNames[] = {
    "DICT_4X4_50",        "DICT_4X4_100",       "DICT_4X4_250",       "DICT_4X4_1000",    "DICT_5X5_50",
    "DICT_5X5_100",       "DICT_5X5_250",       "DICT_5X5_1000",      "DICT_6X6_50",      "DICT_6X6_100",
    "DICT_6X6_250",       "DICT_6X6_1000",      "DICT_7X7_50",        "DICT_7X7_100",     "DICT_7X7_250",
    "DICT_7X7_1000",      "DICT_ARUCO_ORIGINAL", "DICT_APRILTAG_16h5", "DICT_APRILTAG_25h9", "DICT_APRILTAG_36h10",
    "DICT_APRILTAG_36h11"};

int DictionaryIndex(const std::string& name) {
  for (int i = 0; i < static_cast<int>(std::size(kDictionaryNames)); ++i)
    if (name == kDictionaryNames[i]) return i;
  return -1;
}

cv::Ptr<cv::aruco::Dictionary> Dictionary(const std::string& name) {
  const int i = DictionaryIndex(name);
  if (i < 0) throw std::invalid_argument("unknown ArUco dictionary " + name);
  return cv::aruco::getPredefinedDictionary(i);
}

// Mean grey level in a 3x3 neighbourhood of p; NaN when outside the image.
double Sample(const cv::Mat& gray, const cv::Point2f& p) {
  const int u = static_cast<int>(std::lround(p.x)), v = static_cast<int>(std::lround(p.y));
  if (!(u >= 1 && v >= 1 && u < gray.cols - 1 && v < gray.rows - 1)) return std::nan("");
  double s = 0;
  for (int dv = -1; dv <= 1; ++dv)
    for (int du = -1; du <= 1; ++du) s += gray.at<uint8_t>(v + dv, u + du);
  return s / 9;
}

// cv::cornerSubPix on every point with half-window `half` px (at least 2). Points that move more
// than the half-window were not near a saddle: returned false for them in *ok.
void Refine(const cv::Mat& gray, int half, std::vector<cv::Point2f>* p, std::vector<bool>* ok) {
  const std::vector<cv::Point2f> start = *p;
  half = std::max(2, half);
  cv::cornerSubPix(gray, *p, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
  ok->assign(p->size(), true);
  for (size_t i = 0; i < p->size(); ++i) (*ok)[i] = cv::norm((*p)[i] - start[i]) <= half;
}

}  // namespace

std::vector<std::string> ArucoDictionaryNames() { return {std::begin(kDictionaryNames), std::end(kDictionaryNames)}; }

std::optional<ArucoDictionaryInfo> FindArucoDictionary(const std::string& name) {
  if (DictionaryIndex(name) < 0) return std::nullopt;
  const auto d = Dictionary(name);
  return ArucoDictionaryInfo{name, d->bytesList.rows, d->markerSize};
}

std::vector<uint8_t> ArucoMarkerBitmap(const std::string& dictionary, int id) {
  const auto d = Dictionary(dictionary);
  if (id < 0 || id >= d->bytesList.rows) throw std::invalid_argument("marker id out of range for " + dictionary);
  const int n = d->markerSize + 2;
  cv::Mat img;
  d->drawMarker(id, n, img, 1);  // one pixel per cell
  return std::vector<uint8_t>(img.begin<uint8_t>(), img.end<uint8_t>());
}

bool DetectChessboard(const Target& t, const cv::Mat& gray, std::vector<PointFeature>* out, std::string* why) {
  out->clear();
  const int nx = t.cols - 1, ny = t.rows - 1;
  std::vector<cv::Point2f> p;
  const cv::Size pattern(nx, ny);
  const bool found = cv::findChessboardCorners(gray, pattern, p, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE) ||
                     cv::findChessboardCornersSB(gray, pattern, p, cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE);
  if (!found || static_cast<int>(p.size()) != nx * ny) {
    *why = "chessboard not found (every inner corner must be visible, the board sharp and large enough)";
    return false;
  }
  // Sub-pixel: a window a quarter of the smallest square (in px) across each side of a corner.
  double min_edge = 1e9;
  for (int r = 0; r < ny; ++r)
    for (int c = 0; c < nx; ++c) {
      if (c + 1 < nx) min_edge = std::min<double>(min_edge, cv::norm(p[r * nx + c + 1] - p[r * nx + c]));
      if (r + 1 < ny) min_edge = std::min<double>(min_edge, cv::norm(p[(r + 1) * nx + c] - p[r * nx + c]));
    }
  std::vector<bool> refined;
  Refine(gray, std::min(12, static_cast<int>(0.25 * min_edge)), &p, &refined);
  if (std::count(refined.begin(), refined.end(), false) > 0) {
    *why = "chessboard found but some corners could not be refined to a saddle point (blur or glare)";
    return false;
  }
  const auto at = [&](int r, int c) -> cv::Point2f& { return p[r * nx + c]; };
  // Right-handed in the image (x along a row, y down the columns), as a board seen from its front.
  const cv::Point2f a = at(0, 1) - at(0, 0), b = at(1, 0) - at(0, 0);
  if (a.x * b.y - a.y * b.x < 0)
    for (int r = 0; r < ny; ++r) std::reverse(p.begin() + r * nx, p.begin() + (r + 1) * nx);
  // Square (0, 0) is black; the square beyond the last corner is white (rows + cols odd).
  const auto beyond = [&](int r, int c, int dr, int dc) {
    return at(r, c) + 0.5f * (at(r, c) - at(r + dr, c)) + 0.5f * (at(r, c) - at(r, c + dc));
  };
  const double first = Sample(gray, beyond(0, 0, 1, 1)), last = Sample(gray, beyond(ny - 1, nx - 1, -1, -1));
  if (!(std::abs(first - last) > 10)) {
    *why = "chessboard found but its orientation is unclear (the corner squares' colours cannot be told apart)";
    return false;
  }
  if (first > last) std::reverse(p.begin(), p.end());
  const double contrast = std::abs(first - last);
  // Part of a larger pattern? Along each edge, the squares of the ring beyond the outer squares
  // (1.5 squares out) alternate in colour on a larger chessboard; beyond a real board's edge lie
  // paper and background, which do not.
  const auto ring_alternates = [&](int r0, int c0, int dr, int dc, int n, int out_r, int out_c) {
    double sum = 0;
    int count = 0;
    double prev = std::nan("");
    for (int k = 0; k + 1 < n; ++k) {
      const cv::Point2f m = 0.5f * (at(r0 + k * dr, c0 + k * dc) + at(r0 + (k + 1) * dr, c0 + (k + 1) * dc));
      const cv::Point2f step = at(r0 + k * dr, c0 + k * dc) - at(r0 + k * dr + out_r, c0 + k * dc + out_c);
      const double s = Sample(gray, m + 1.5f * step);
      if (std::isfinite(s) && std::isfinite(prev)) sum += std::abs(s - prev), ++count;
      prev = s;
    }
    return count > 0 && sum / count > 0.5 * contrast;
  };
  if (ny >= 2 && nx >= 2 &&
      (ring_alternates(0, 0, 0, 1, nx, 1, 0) || ring_alternates(ny - 1, 0, 0, 1, nx, -1, 0) ||
       ring_alternates(0, 0, 1, 0, ny, 0, 1) || ring_alternates(0, nx - 1, 1, 0, ny, 0, -1))) {
    *why = "a " + std::to_string(t.rows) + " x " + std::to_string(t.cols) +
           " chessboard pattern found inside a larger pattern (another board's squares continue beyond it)";
    return false;
  }
  for (int i = 0; i < nx * ny; ++i) out->push_back({i, Eigen::Vector2d(p[i].x, p[i].y)});
  return true;
}

ArucoMarkers DetectArucoMarkers(const std::string& dictionary, const cv::Mat& gray) {
  // Marker corners unrefined (the contour polygon's): CORNER_REFINE_SUBPIX moved some onto a
  // code bit's corner, 2-5 px off, which then misplaced the ChArUco corners started from them.
  ArucoMarkers m;
  cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;
  cv::aruco::detectMarkers(gray, Dictionary(dictionary), m.corners, m.ids, params);
  return m;
}

std::vector<PointFeature> DetectCharucoCorners(const Target& t, const ArucoMarkers& markers, const cv::Mat& gray) {
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  for (size_t i = 0; i < markers.ids.size(); ++i) {
    if (markers.ids[i] >= t.first_id && markers.ids[i] < t.first_id + t.num_markers()) {
      corners.push_back(markers.corners[i]);
      ids.push_back(markers.ids[i]);
    }
  }
  std::vector<PointFeature> out;
  if (ids.empty()) return out;
  cv::Ptr<cv::aruco::CharucoBoard> board = cv::aruco::CharucoBoard::create(
      t.cols, t.rows, static_cast<float>(t.square_mm), static_cast<float>(t.marker_mm), Dictionary(t.dictionary));
  for (int& id : board->ids) id += t.first_id;
  std::vector<cv::Point2f> pts;
  std::vector<int> pids;
  cv::aruco::interpolateCornersCharuco(corners, ids, gray, board, pts, pids, cv::noArray(), cv::noArray(), 2);
  if (pids.empty()) return out;
  // OpenCV 4.6 places corners from the markers and refines them in a window that can reach the
  // markers (corners then jump to a marker corner, several px off) and stops early (about 0.5 px
  // left). Here: each corner OpenCV accepted is placed again by the homography of its two
  // neighbouring markers (8 point pairs, board mm -> px), then refined in a window inside the
  // white gap between the square corner and the markers, (square - marker) / 2 in px.
  std::map<int, size_t> detected;  // marker id -> index into corners
  for (size_t i = 0; i < ids.size(); ++i) detected[ids[i]] = i;
  for (int id : pids) {
    std::vector<cv::Point2f> src, dst;
    double px_per_mm = 1e9;  // the local scale: the shortest side of the two markers
    for (int m : board->nearestMarkerIdx[id]) {
      const auto it = detected.find(board->ids[m]);
      if (it == detected.end()) continue;
      const std::vector<cv::Point2f>& mc = corners[it->second];
      for (int k = 0; k < 4; ++k) {
        src.emplace_back(board->objPoints[m][k].x, board->objPoints[m][k].y);
        dst.push_back(mc[k]);
        px_per_mm = std::min<double>(px_per_mm, cv::norm(mc[k] - mc[(k + 1) % 4]) / t.marker_mm);
      }
    }
    const double gap_px = px_per_mm * (t.square_mm - t.marker_mm) / 2;
    if (src.size() < 8 || gap_px < 2) continue;  // too small a gap to place the corner to a fraction of a px
    const cv::Mat h = cv::findHomography(src, dst, 0);
    if (h.empty()) continue;
    std::vector<cv::Point2f> c = {cv::Point2f(board->chessboardCorners[id].x, board->chessboardCorners[id].y)}, p;
    cv::perspectiveTransform(c, p, h);
    std::vector<bool> refined;
    Refine(gray, std::min(12, static_cast<int>(0.8 * gap_px)), &p, &refined);
    if (refined[0]) out.push_back({id, Eigen::Vector2d(p[0].x, p[0].y)});
  }
  std::sort(out.begin(), out.end(), [](const PointFeature& a, const PointFeature& b) { return a.id < b.id; });
  return out;
}

}  // namespace avs::calib
