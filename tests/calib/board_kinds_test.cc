// Chessboard and ChArUco targets beside AprilTag boards (calib/target.h), and several targets in
// one capture: target files (good and hostile), the feature points against OpenCV's own board
// model, the renders through OpenCV's detectors (corner accuracy per kind, orientation, a board
// not fully visible, a small chessboard inside a larger one), and the manifest's refusals.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <random>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "calib/apriltag_adapter.h"
#include "calib/board.h"
#include "calib/dataset.h"
#include "calib/detection.h"
#include "calib/opencv_board_detect.h"
#include "calib/render.h"
#include "calib/target.h"
#include "model/io/input_error.h"
#include "sim_fixture.h"

namespace avs::calib {
namespace {

Target Chessboard(int rows, int cols, double square) {
  Target t;
  t.kind = TargetKind::kChessboard;
  t.family.clear();
  t.rows = rows, t.cols = cols, t.square_mm = square;
  return t;
}

Target Charuco(int rows, int cols, double square, double marker, const std::string& dict = "DICT_4X4_50", int first = 0) {
  Target t;
  t.kind = TargetKind::kCharuco;
  t.family.clear();
  t.rows = rows, t.cols = cols, t.square_mm = square, t.marker_mm = marker, t.dictionary = dict, t.first_id = first;
  return t;
}

Target AprilGrid(int rows, int cols, double size, int first = 0) {
  Target t;
  t.rows = rows, t.cols = cols, t.tag_size_mm = size, t.spacing_mm = size / 4, t.first_id = first;
  return t;
}

CameraIntrinsics Camera(int w, int h, double f) {
  CameraIntrinsics k;
  k.width = w, k.height = h, k.fx = f, k.fy = f * 1.002, k.cx = w / 2.0 - 0.3, k.cy = h / 2.0 + 0.7;
  k.k1 = -0.15, k.k2 = 0.08, k.p1 = 0.0005, k.p2 = -0.0004;
  return k;
}

// camera_from_target looking at the board centre from `distance` mm, turned by `tilt` about the
// board's vertical axis (and 0.3·tilt about its horizontal one), then `roll` about the optical axis.
Eigen::Isometry3d Pose(const Target& t, double distance, double tilt, double roll, double dx = 0, double dy = 0) {
  const Eigen::Vector3d centre(t.width_mm() / 2, t.height_mm() / 2, 0);
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = (Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(0.3 * tilt, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  p.translation() = Eigen::Vector3d(dx, dy, distance) - p.linear() * centre;
  return p;
}

Eigen::Vector2d TruePixel(const Target& t, const CameraIntrinsics& k, const Eigen::Isometry3d& pose, int id, int corner = 0) {
  return Project(k, pose * *FeaturePoint(t, id, corner));
}

ImageDetections DetectAll(const std::vector<Target>& targets, const cv::Mat& gray) {
  AprilTagSettings s;
  s.quad_decimate = 1;
  TargetDetectors detectors(targets, s);
  ImageDetections im;
  detectors.Detect(gray, &im);
  return im;
}

// ---------------------------------------------------------------------------------------------
// Target files.

TEST(BoardKindsFile, ChessboardAndCharucoReadWithExplicitUnitsAndRoundTrip) {
  const Target c = ParseTargetFile("kind: chessboard\nrows: 7\ncols: 10\nunits: {length: cm}\nsquare_size: 2.5\n", "c.yaml");
  EXPECT_EQ(c.kind, TargetKind::kChessboard);
  EXPECT_DOUBLE_EQ(c.square_mm, 25);
  EXPECT_EQ(c.num_features(), 54);
  EXPECT_EQ(c.corners_per_feature(), 1);
  const Target h = ParseTargetFile(
      "kind: charuco\nrows: 5\ncols: 7\nunits: {length: in}\nsquare_size: 1.5\nmarker_size: 1.125\ndictionary: DICT_5X5_100\n"
      "first_id: 20\n",
      "h.yaml");
  EXPECT_EQ(h.kind, TargetKind::kCharuco);
  EXPECT_DOUBLE_EQ(h.square_mm, 38.1);
  EXPECT_DOUBLE_EQ(h.marker_mm, 28.575);
  EXPECT_EQ(h.num_markers(), 17);
  EXPECT_EQ(h.num_features(), 24);
  for (const Target& t : {c, h}) {
    const Target back = ParseTargetFile(FormatTargetFile(t), "back.yaml");
    EXPECT_EQ(back.kind, t.kind);
    EXPECT_EQ(back.rows, t.rows);
    EXPECT_EQ(back.cols, t.cols);
    EXPECT_DOUBLE_EQ(back.square_mm, t.square_mm);
    EXPECT_DOUBLE_EQ(back.marker_mm, t.marker_mm);
    EXPECT_EQ(back.dictionary, t.dictionary);
    EXPECT_EQ(back.first_id, t.first_id);
  }
  // Today's AprilTag files (no `kind`) read as before.
  const Target a = LoadTargetFile("datasets/targets/triclops-6x8.yaml");
  EXPECT_EQ(a.kind, TargetKind::kAprilTag);
  EXPECT_EQ(a.num_features(), 48);
}

void ExpectRefused(const std::string& text, const std::string& needle) {
  try {
    ParseTargetFile(text, "bad.yaml");
    ADD_FAILURE() << "accepted:\n" << text;
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
  }
}

TEST(BoardKindsFile, HostileFilesAreRefusedWithTheReason) {
  const std::string chess = "kind: chessboard\nunits: {length: mm}\n";
  const std::string charuco = "kind: charuco\nunits: {length: mm}\nrows: 5\ncols: 7\n";
  ExpectRefused(chess + "rows: 7\ncols: 10\nsquare_size: 0\n", "square_size");
  ExpectRefused(chess + "rows: 7\ncols: 10\nsquare_size: -3\n", "square_size");
  ExpectRefused(chess + "rows: 7\ncols: 10\nsquare_size: 1e300\n", "square_size");
  ExpectRefused(chess + "rows: 999\ncols: 1000\nsquare_size: 5000\n", "1 km");
  ExpectRefused(chess + "rows: 0\ncols: 10\nsquare_size: 20\n", "rows");
  ExpectRefused(chess + "rows: -7\ncols: 10\nsquare_size: 20\n", "rows");
  ExpectRefused(chess + "rows: 2\ncols: 3\nsquare_size: 20\n", "at least 3");
  ExpectRefused(chess + "rows: 8\ncols: 10\nsquare_size: 20\n", "180 degrees");
  ExpectRefused(chess + "rows: 7\ncols: 10\nsquare_size: 20\nmarker_size: 10\n", "marker_size");
  ExpectRefused(charuco + "square_size: 40\nmarker_size: 30\ndictionary: DICT_9X9_50\n", "unknown ArUco dictionary");
  ExpectRefused(charuco + "square_size: 40\nmarker_size: 40\ndictionary: DICT_4X4_50\n", "smaller than square_size");
  ExpectRefused(charuco + "square_size: 40\nmarker_size: 45\ndictionary: DICT_4X4_50\n", "smaller than square_size");
  ExpectRefused(charuco + "square_size: 40\nmarker_size: 0\ndictionary: DICT_4X4_50\n", "marker_size");
  ExpectRefused(charuco + "square_size: 40\nmarker_size: 30\n", "dictionary");
  ExpectRefused(charuco + "square_size: 40\nmarker_size: 30\ndictionary: DICT_4X4_50\nfirst_id: 40\n", "do not fit");
  ExpectRefused("kind: chessboard\nrows: 7\ncols: 10\nunits: {length: furlong}\nsquare_size: 1\n", "unknown length unit");
  ExpectRefused("kind: hexagons\nrows: 7\ncols: 10\nunits: {length: mm}\n", "unknown target kind");
  ExpectRefused("kind: chessboard\nrows: 7\ncols: 10\nunits: {length: mm}\nsquare_size: 20\nfamily: tag36h11\n", "family");
}

// ---------------------------------------------------------------------------------------------
// The feature points and the printed ink against OpenCV's own ChArUco board (independent).

TEST(BoardKindsGeometry, CharucoCornersAndInkAreOpenCvsBoard) {
  const Target t = Charuco(5, 7, 40, 30, "DICT_4X4_50", 3);
  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  cv::Ptr<cv::aruco::CharucoBoard> board = cv::aruco::CharucoBoard::create(7, 5, 40, 30, dict);
  ASSERT_EQ(static_cast<int>(board->chessboardCorners.size()), t.num_features());
  for (int id = 0; id < t.num_features(); ++id) {
    const Eigen::Vector3d p = *FeaturePoint(t, id);
    EXPECT_NEAR(p.x(), board->chessboardCorners[id].x, 1e-4) << id;
    EXPECT_NEAR(p.y(), board->chessboardCorners[id].y, 1e-4) << id;
    EXPECT_EQ(p.z(), 0);
  }
  // OpenCV draws the board (ids from 0) at 1 px per mm; our ink with first_id 0 must cover the
  // same pixels. Marker cells are 5 mm, squares 40 mm: every edge falls on a pixel boundary.
  cv::Mat drawn;
  board->draw(cv::Size(280, 200), drawn, 0, 1);
  Target t0 = t;
  t0.first_id = 0;
  cv::Mat ours(200, 280, CV_8UC1, cv::Scalar(255));
  for (const InkRect& r : TargetInk(t0))
    ours(cv::Rect(cv::Point(static_cast<int>(std::lround(r.x0)), static_cast<int>(std::lround(r.y0))),
                  cv::Point(static_cast<int>(std::lround(r.x1)), static_cast<int>(std::lround(r.y1)))))
        .setTo(0);
  EXPECT_EQ(cv::countNonZero(drawn != ours), 0);
  // The texture says the same at every pixel centre.
  const BoardTexture tex(t0, 0);
  int differ = 0;
  for (int v = 0; v < 200; ++v)
    for (int u = 0; u < 280; ++u) differ += (tex.At(u + 0.5, v + 0.5) > 0.5) != (drawn.at<uint8_t>(v, u) > 127);
  EXPECT_EQ(differ, 0);
  // The chessboard: corner r·(cols-1)+c at ((c+1)·s, (r+1)·s), square (0,0) black.
  const Target c = Chessboard(7, 10, 25);
  EXPECT_EQ(*FeaturePoint(c, 0), Eigen::Vector3d(25, 25, 0));
  EXPECT_EQ(*FeaturePoint(c, 10), Eigen::Vector3d(50, 50, 0));
  EXPECT_FALSE(FeaturePoint(c, 54));
  EXPECT_FALSE(FeaturePoint(c, 0, 1));
  EXPECT_EQ(BoardTexture(c).At(10, 10), 0);
  EXPECT_EQ(BoardTexture(c).At(35, 10), 1);
}

// ---------------------------------------------------------------------------------------------
// Corner accuracy on renders: |detected - true| px over a set of poses, per kind. Render settings:
// RenderOptions' defaults (4x4 supersampling, blur σ 0.7 px, noise σ 0.3 grey levels, lighting
// 0.25), 640x480 px, f = 800 px with the distortion of Camera(); boards 500-900 mm away, tilted
// up to 45°, at every roll. Figures quoted in docs/capture.md.
struct Accuracy {
  std::vector<double> errors;
  int images = 0, found = 0;
  double Rms() const {
    double s = 0;
    for (double e : errors) s += e * e;
    return std::sqrt(s / std::max<size_t>(1, errors.size()));
  }
  double P95() const {
    std::vector<double> e = errors;
    std::sort(e.begin(), e.end());
    return e.empty() ? 0 : e[static_cast<size_t>(0.95 * (e.size() - 1))];
  }
};

Accuracy MeasureAccuracy(const Target& t, int poses, bool classic_chessboard = false) {
  const CameraIntrinsics k = Camera(640, 480, 800);
  const BoardTexture tex(t);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  Accuracy a;
  for (int i = 0; i < poses; ++i) {
    const double distance = 500 + 400 * u(rng), tilt = (2 * u(rng) - 1) * 0.785, roll = 2 * M_PI * u(rng);
    const Eigen::Isometry3d pose = Pose(t, distance, tilt, roll, 30 * (2 * u(rng) - 1), 20 * (2 * u(rng) - 1));
    const cv::Mat img = RenderView(tex, k, pose, RenderOptions{}, RenderKey{3, static_cast<uint64_t>(i), 0});
    ++a.images;
    if (classic_chessboard) {
      std::vector<cv::Point2f> p;
      if (!cv::findChessboardCorners(img, cv::Size(t.cols - 1, t.rows - 1), p,
                                     cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
        continue;
      cv::cornerSubPix(img, p, cv::Size(5, 5), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 0.001));
      ++a.found;
      // Order-free: nearest true corner (the classic detector's order is not made avs's here).
      for (const cv::Point2f& q : p) {
        double best = 1e9;
        for (int id : t.FeatureIds()) best = std::min(best, (TruePixel(t, k, pose, id) - Eigen::Vector2d(q.x, q.y)).norm());
        a.errors.push_back(best);
      }
      continue;
    }
    const ImageDetections im = DetectAll({t}, img);
    if (im.tags.empty() && im.points.empty()) continue;
    ++a.found;
    for (const TagDetection& d : im.tags)
      for (int c = 0; c < 4; ++c) a.errors.push_back((d.corners[c] - TruePixel(t, k, pose, d.tag_id, c)).norm());
    for (const PointDetection& d : im.points) a.errors.push_back((d.pixel - TruePixel(t, k, pose, d.id)).norm());
  }
  return a;
}

// "Slow" (CTest label slow): 72 renders of 640x480 px at 4x4 samples, about 40 s.
TEST(BoardKindsAccuracySlow, CornerErrorOnRendersPerKind) {
  struct Case {
    const char* name;
    Target target;
    double rms_bound, p95_bound;
  };
  const std::vector<Case> cases = {
      {"apriltag 4x5 tag36h11 40 mm", AprilGrid(4, 5, 40), 0.15, 0.3},
      {"chessboard 7x10 25 mm", Chessboard(7, 10, 25), 0.1, 0.2},
      {"charuco 7x10 25/19 mm DICT_4X4_50", Charuco(7, 10, 25, 19), 0.1, 0.2},
  };
  for (const Case& c : cases) {
    const Accuracy a = MeasureAccuracy(c.target, 24);
    std::printf("[ accuracy ] %-36s %2d/%2d images, %5zu corners: RMS %.3f px, 95th percentile %.3f px\n", c.name,
                a.found, a.images, a.errors.size(), a.Rms(), a.P95());
    RecordProperty(std::string(c.name) + " rms_px", std::to_string(a.Rms()));
    EXPECT_GE(a.found, a.images * 3 / 4) << c.name;
    EXPECT_LT(a.Rms(), c.rms_bound) << c.name;
    EXPECT_LT(a.P95(), c.p95_bound) << c.name;
  }
  // The alternatives measured when choosing (docs/capture.md): findChessboardCornersSB's own
  // corners RMS 0.086 px, 95th 0.180 px; OpenCV 4.6's interpolateCornersCharuco corners
  // RMS 1.77 px, 95th 4.69 px (some on a marker's corner); findChessboardCorners + cornerSubPix
  // in a fixed 11x11 window RMS 0.051 px. MeasureAccuracy(..., true) reruns the last.
}

// ---------------------------------------------------------------------------------------------
// Orientation, visibility, nesting.

TEST(BoardKindsDetect, ChessboardIdsFollowTheBoardAtEveryRoll) {
  const Target t = Chessboard(5, 8, 30);
  const CameraIntrinsics k = Camera(640, 480, 700);
  const BoardTexture tex(t);
  for (int r = 0; r < 8; ++r) {
    const Eigen::Isometry3d pose = Pose(t, 600, 0.3, r * M_PI / 4);
    const ImageDetections im = DetectAll({t}, RenderView(tex, k, pose, RenderOptions{}, RenderKey{1, 0, 0}));
    ASSERT_EQ(static_cast<int>(im.points.size()), t.num_features()) << "roll " << r * 45;
    double worst = 0;
    for (const PointDetection& p : im.points) worst = std::max(worst, (p.pixel - TruePixel(t, k, pose, p.id)).norm());
    EXPECT_LT(worst, 0.5) << "roll " << r * 45 << " deg";
  }
}

TEST(BoardKindsDetect, AChessboardNotFullyVisibleIsAListedSkipNeverAPartialGrid) {
  const Target t = Chessboard(7, 10, 30);
  const CameraIntrinsics k = Camera(640, 480, 700);
  // Shifted so that its right third lies beyond the image.
  const Eigen::Isometry3d pose = Pose(t, 600, 0.1, 0.05, 200, 0);
  const ImageDetections im = DetectAll({t}, RenderView(BoardTexture(t), k, pose, RenderOptions{}, RenderKey{1, 0, 0}));
  EXPECT_TRUE(im.points.empty());
  ASSERT_EQ(im.missed.size(), 1u);
  EXPECT_EQ(im.missed[0].target, 0);
  EXPECT_NE(im.missed[0].reason.find("every inner corner must be visible"), std::string::npos) << im.missed[0].reason;
  // A ChArUco board in the same place gives the corners it shows, each in the right place.
  const Target h = Charuco(7, 10, 30, 22);
  const ImageDetections ih = DetectAll({h}, RenderView(BoardTexture(h), k, pose, RenderOptions{}, RenderKey{1, 0, 0}));
  EXPECT_GT(ih.points.size(), 10u);
  EXPECT_LT(static_cast<int>(ih.points.size()), h.num_features());
  for (const PointDetection& p : ih.points) EXPECT_LT((p.pixel - TruePixel(h, k, pose, p.id)).norm(), 0.5) << p.id;
}

TEST(BoardKindsDetect, ASmallerChessboardInsideALargerPatternIsRefused) {
  const Target big = Chessboard(7, 10, 25), small = Chessboard(5, 6, 25);
  const CameraIntrinsics k = Camera(640, 480, 700);
  const Eigen::Isometry3d pose = Pose(big, 650, 0.2, 0.1);
  const cv::Mat img = RenderView(BoardTexture(big), k, pose, RenderOptions{}, RenderKey{1, 0, 0});
  const ImageDetections im = DetectAll({small, big}, img);
  ASSERT_EQ(im.missed.size(), 1u);
  EXPECT_EQ(im.missed[0].target, 0);
  for (const PointDetection& p : im.points) EXPECT_EQ(p.target, 1);
  EXPECT_EQ(static_cast<int>(im.points.size()), big.num_features());
  std::vector<PointFeature> corners;
  std::string why;
  EXPECT_FALSE(DetectChessboard(small, img, &corners, &why));
  EXPECT_TRUE(corners.empty());
}

TEST(BoardKindsDetect, SeveralTargetsInOneImageEachFeatureToItsBoard) {
  // An AprilTag grid on the left, a ChArUco board on the right, a chessboard below, in one view.
  const Target a = AprilGrid(3, 3, 30), h = Charuco(5, 5, 24, 18, "DICT_4X4_50", 10), c = Chessboard(4, 7, 20);
  const CameraIntrinsics k = Camera(640, 480, 600);
  const auto place = [](double x, double y) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = Eigen::AngleAxisd(0.15, Eigen::Vector3d::UnitY()).toRotationMatrix();
    p.translation() = Eigen::Vector3d(x, y, 700);
    return p;
  };
  const std::vector<Target> targets = {a, h, c};
  const std::vector<Eigen::Isometry3d> poses = {place(-260, -200), place(40, -200), place(-140, 40)};
  std::vector<BoardTexture> tex;
  for (const Target& t : targets) tex.emplace_back(t, 5);
  const cv::Mat img = RenderView({&tex[0], &tex[1], &tex[2]}, k, poses, RenderOptions{}, RenderKey{2, 0, 0});
  const ImageDetections im = DetectAll(targets, img);
  EXPECT_EQ(static_cast<int>(im.tags.size()), a.num_features());
  EXPECT_TRUE(im.missed.empty()) << im.missed[0].reason;
  std::map<int, int> per_target;
  for (const TagDetection& d : im.tags) {
    EXPECT_EQ(d.target, 0);
    for (int j = 0; j < 4; ++j) EXPECT_LT((d.corners[j] - TruePixel(a, k, poses[0], d.tag_id, j)).norm(), 0.5);
  }
  for (const PointDetection& p : im.points) {
    ++per_target[p.target];
    EXPECT_LT((p.pixel - TruePixel(targets[p.target], k, poses[p.target], p.id)).norm(), 0.5) << p.target << " " << p.id;
  }
  EXPECT_GE(per_target[1], h.num_features() - 4);  // corners whose gap is under 2 px (tilted) are skipped
  EXPECT_EQ(per_target[2], c.num_features());
}

// `avs target` for every kind: the page, the ink where TargetInk says, the fit-to-paper check.
TEST(BoardKindsPrint, ChessboardAndCharucoPagesCarryTheirInkAndFitCheck) {
  for (const Target& t : {Chessboard(7, 10, 25), Charuco(7, 10, 40, 30)}) {
    const BoardPage page = LayoutBoard(t);
    EXPECT_DOUBLE_EQ(page.tags_left_mm, kBoardMarginMm);  // no quiet zone beyond the squares
    EXPECT_DOUBLE_EQ(page.width_mm, t.width_mm() + 2 * kBoardMarginMm);
    const std::string svg = BoardSvg(t, "test");
    EXPECT_NE(svg.find(TargetKindName(t.kind)), std::string::npos);
    // PNG at 254 dpi (10 px per mm): the centre of square (0, 0) is ink, of square (0, 1) paper.
    const std::string png = BoardPng(t, "test", 254);
    const cv::Mat img = DecodeGrayImage(png);
    ASSERT_FALSE(img.empty());
    const auto at = [&](double x_mm, double y_mm) {
      return img.at<uint8_t>(static_cast<int>((page.tags_top_mm + y_mm) * 10), static_cast<int>((page.tags_left_mm + x_mm) * 10));
    };
    EXPECT_LT(at(0.5 * t.square_mm, 0.5 * t.square_mm), 50);
    EXPECT_GT(at(1.5 * t.square_mm, 0.5 * t.square_mm - 0.45 * t.square_mm), 200);
    EXPECT_FALSE(BoardCaption(t, "test").empty());
  }
  const PaperFit a4 = FitOnPaper(Chessboard(7, 10, 21), *ParsePaper("A4"));
  EXPECT_TRUE(a4.fits) << a4.advice;
  EXPECT_FALSE(FitOnPaper(Chessboard(7, 10, 25), *ParsePaper("A4")).fits);
  const PaperFit no = FitOnPaper(Charuco(7, 10, 40, 30), *ParsePaper("A4"));
  EXPECT_FALSE(no.fits);
  EXPECT_NE(no.advice.find("square_size to at most"), std::string::npos) << no.advice;
}

// ---------------------------------------------------------------------------------------------
// The manifest: targets lists, and the configurations it refuses.

std::string WriteManifest(const std::string& dir, const std::vector<std::pair<std::string, std::string>>& files,
                          const std::string& targets_line) {
  for (const auto& [name, text] : files) std::ofstream(dir + "/" + name) << text;
  std::ofstream(dir + "/manifest.yaml")
      << "format: avs-dataset-1\nhead: " << AVS_SOURCE_DIR << "/datasets/heads/triclops.yaml\n"
      << targets_line << "\nunits: {length: mm, angle: deg}\n"
      << "cameras:\n  - {name: left, image_size: [320, 240]}\n  - {name: right, image_size: [320, 240]}\n"
      << "frames:\n  - {id: f0, joints: {pan: 0, tilt: 0, verge_left: 0, verge_right: 0}, images: {left: a.png, right: b.png}}\n";
  return dir + "/manifest.yaml";
}

std::string LoadError(const std::string& manifest) {
  try {
    LoadDataset(manifest);
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(BoardKindsDataset, TargetsListLoadsAndConflictsAreRefusedNamingBothFilesAndTheId) {
  const std::string dir = testing_support::MakeTempDir("board-kinds-manifest");
  const std::string april = "family: tag36h11\nrows: 2\ncols: 3\nunits: {length: mm}\ntag_size: 60\nspacing: 20\n";
  const std::string april_far = april + "first_id: 6\n";
  const std::string april_overlap = april + "first_id: 4\n";
  const std::string chess = "kind: chessboard\nrows: 7\ncols: 10\nunits: {length: mm}\nsquare_size: 25\n";
  const std::string chess_turned = "kind: chessboard\nrows: 10\ncols: 7\nunits: {length: mm}\nsquare_size: 30\n";
  const std::string charuco = "kind: charuco\nrows: 5\ncols: 7\nunits: {length: mm}\nsquare_size: 40\nmarker_size: 30\ndictionary: DICT_4X4_50\n";
  const std::vector<std::pair<std::string, std::string>> files = {
      {"a.yaml", april}, {"b.yaml", april_far}, {"o.yaml", april_overlap}, {"c.yaml", chess},
      {"t.yaml", chess_turned}, {"h.yaml", charuco}, {"h2.yaml", charuco + "first_id: 10\n"}};
  {
    const Dataset d = LoadDataset(WriteManifest(dir, files, "targets: [a.yaml, b.yaml, c.yaml, h.yaml]"));
    ASSERT_EQ(d.targets.size(), 4u);
    EXPECT_EQ(d.targets[1].first_id, 6);
    EXPECT_EQ(d.targets[2].kind, TargetKind::kChessboard);
    EXPECT_EQ(d.targets[3].kind, TargetKind::kCharuco);
  }
  {
    const Dataset d = LoadDataset(WriteManifest(dir, files, "target: a.yaml"));
    ASSERT_EQ(d.targets.size(), 1u);
  }
  std::string e = LoadError(WriteManifest(dir, files, "targets: [a.yaml, o.yaml]"));
  EXPECT_NE(e.find("manifest.yaml:"), std::string::npos) << e;  // the manifest's line and field
  EXPECT_NE(e.find("targets[1]"), std::string::npos) << e;
  EXPECT_NE(e.find("a.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("o.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("tag 4"), std::string::npos) << e;
  e = LoadError(WriteManifest(dir, files, "targets: [h.yaml, h2.yaml]"));
  EXPECT_NE(e.find("marker 10"), std::string::npos) << e;
  EXPECT_NE(e.find("h2.yaml"), std::string::npos) << e;
  e = LoadError(WriteManifest(dir, files, "targets: [c.yaml, t.yaml]"));
  EXPECT_NE(e.find("same size"), std::string::npos) << e;
  e = LoadError(WriteManifest(dir, files, "target: a.yaml\ntargets: [b.yaml]"));
  EXPECT_NE(e.find("exactly one of target"), std::string::npos) << e;
  e = LoadError(WriteManifest(dir, files, "targets: []"));
  EXPECT_NE(e.find("at least one"), std::string::npos) << e;
}

}  // namespace
}  // namespace avs::calib

namespace avs::calib {
namespace {

// The fuzz seed (tests/fuzz/seeds/detections.yaml) is a valid cache of the current format.
TEST(BoardKindsDataset, DetectionsSeedReadsBack) {
  const Dataset d = LoadDataset("datasets/triclops-sim");
  const DatasetDetections r = LoadDetections("tests/fuzz/seeds/detections.yaml", d);
  ASSERT_EQ(r.images[0][0].status, ImageStatus::kOk);
  ASSERT_EQ(r.images[0][0].tags.size(), 3u);
  EXPECT_EQ(r.images[0][0].tags[2].tag_id, 2);
  EXPECT_EQ(r.images[0][0].tags[2].target, 0);
  EXPECT_EQ(r.images[0][1].dropped.size(), 1u);
}

}  // namespace
}  // namespace avs::calib
