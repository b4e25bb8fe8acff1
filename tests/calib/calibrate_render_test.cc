// Camera calibration (`avs calibrate`, the zero-joint case of the identification) on RENDERED
// images with known intrinsics (issue 13): a board moved by hand before one static camera,
// rendered by calib/render.h, detected by avs's detectors, identified. The target: over 20 seeds
// every intrinsic within 3σ of the truth and the normalised errors (x̂ − x_true)/σ with an RMS
// of 0.8-1.25, i.e. σ that cover what rendered-and-detected corners really carry. Met by the
// chessboard; not yet by the AprilTag board (its test is disabled, see docs/arrangements.md).
//
// The diagnosis test measures what those corners carry against the true projections (bias by
// image radius and within the tag, correlation of the corners of one tag), BiasAndNoise what of
// their error the view fixes (re-rendering the same poses with other noise) and what that does to
// the intrinsics; docs/arrangements.md quotes both. Reproduce: build/tests/calib_tests --gtest_filter='CalibrateRender*' --gtest_also_run_disabled_tests
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <map>
#include <random>

#include "calib/apriltag_adapter.h"
#include "calib/identify.h"
#include "calib/opencv_board_detect.h"
#include "calib/render.h"
#include "calib/tag_corners.h"
#include "calib/target.h"
#include "model/units.h"

namespace avs::calib {
namespace {

// A small camera with a strong barrel lens (corners at the image edge move by ~25 px).
CameraIntrinsics TrueLens(bool distortion = true) {
  CameraIntrinsics k;
  k.width = 480, k.height = 360;
  k.fx = 430, k.fy = 432.5, k.cx = 241.3, k.cy = 178.6;
  if (distortion) k.k1 = -0.22, k.k2 = 0.07, k.p1 = 0.0008, k.p2 = -0.0005, k.k3 = -0.01;
  return k;
}

Target AprilBoard() {
  Target t;
  t.rows = 5, t.cols = 7, t.tag_size_mm = 36, t.spacing_mm = 9;
  return t;
}

Target Chessboard() {
  Target t;
  t.kind = TargetKind::kChessboard;
  t.rows = 7, t.cols = 10, t.square_mm = 24;
  return t;
}

// One detected corner and the true projection of the point it shows.
struct Corner {
  int frame = 0, feature = 0, corner = 0;
  Eigen::Vector3d point;
  Eigen::Vector2d detected, truth;
};

struct RenderedCapture {
  std::vector<Eigen::Isometry3d> poses;  // camera_from_target per view
  std::vector<Corner> corners;
  int tags = 0, unrefined = 0;  // tags kept; tags dropped as their refinement failed
};

bool Inside(const CameraIntrinsics& k, const Eigen::Vector2d& p, double margin) {
  return p.x() >= margin && p.y() >= margin && p.x() <= k.width - 1 - margin && p.y() <= k.height - 1 - margin;
}

// One view rendered (options o, key) and detected: the corners of the features whose every corner
// projects inside the image (3 px margin) with their true projections. False when the view is not
// kept: its detector does not find the board (chessboard), or finds fewer than 12 of the tags
// inside the image or fewer than 48 corners; all_views keeps every view with a detection
// (re-renders of kept poses, BiasAndNoise).
bool DetectView(const Target& t, const CameraIntrinsics& k, const BoardTexture& board, const AprilTagDetector* det,
                const Eigen::Isometry3d& pose, int frame, const RenderOptions& o, const RenderKey& key, bool refine,
                bool all_views, std::vector<Corner>* found, int* tags, int* unrefined) {
  std::map<int, std::vector<Eigen::Vector2d>> truth;
  for (int id : t.FeatureIds()) {
    std::vector<Eigen::Vector2d> px;
    bool in = true;
    for (int c = 0; c < t.corners_per_feature(); ++c) {
      const Eigen::Vector3d p = pose * *FeaturePoint(t, id, c);
      px.push_back(Project(k, p));
      in = in && p.z() > 0 && Inside(k, px.back(), 3);
    }
    if (in) truth[id] = px;
  }
  if (!t.is_apriltag() && static_cast<int>(truth.size()) != t.num_features()) return false;
  if (t.is_apriltag() && truth.size() < 12 && !all_views) return false;
  const cv::Mat img = RenderView(board, k, pose, o, key);
  found->clear();
  if (t.is_apriltag()) {
    std::map<int, int> count;
    *tags = *unrefined = 0;
    const std::vector<RawTagDetection> raw = det->Detect(img);
    for (const RawTagDetection& d : raw) ++count[d.tag_id];
    for (RawTagDetection d : raw) {
      const auto it = truth.find(d.tag_id);
      if (it == truth.end() || count[d.tag_id] > 1) continue;
      // A tag whose refinement fails is dropped, as avs detect does (calib/detection.h kRefinementFailed).
      if (refine && !RefineTagCorners(img, FindTagFamily(t.family)->width_at_border, &d.corners)) {
        ++*unrefined;
        continue;
      }
      ++*tags;
      for (int c = 0; c < 4; ++c)
        found->push_back({frame, d.tag_id, c, *FeaturePoint(t, d.tag_id, c), d.corners[c], it->second[c]});
    }
    return all_views || found->size() >= 48;
  }
  std::vector<PointFeature> pts;
  std::string why;
  if (!DetectChessboard(t, img, &pts, &why)) return false;
  for (const PointFeature& p : pts) found->push_back({frame, p.id, 0, *FeaturePoint(t, p.id), p.pixel, truth[p.id][0]});
  return true;
}

std::unique_ptr<AprilTagDetector> Detector(const Target& t) {
  if (!t.is_apriltag()) return nullptr;
  AprilTagSettings s;
  s.quad_decimate = 1;  // avs detect's setting (calib/detection.h)
  return std::make_unique<AprilTagDetector>(t.family, s);
}

// `views` random hand-held poses (290-400 mm away, tilted up to 40°), each rendered and detected
// (DetectView). o: the renderer's defaults unless given (4x4 supersampling, blur 0.7 px, lighting
// 0.25, noise 0.3 grey levels).
RenderedCapture RenderCapture(const Target& t, const CameraIntrinsics& k, int views, uint64_t seed, bool refine,
                              const RenderOptions& o = RenderOptions{}) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const BoardTexture board(t);
  const std::unique_ptr<AprilTagDetector> det = Detector(t);
  RenderedCapture cap;
  const Eigen::Vector3d centre(t.width_mm() / 2, t.height_mm() / 2, 0);
  for (int attempt = 0; static_cast<int>(cap.poses.size()) < views && attempt < 40 * views; ++attempt) {
    const double z = 345 + 55 * u(rng);
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(DegToRad(40) * u(rng), Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(DegToRad(40) * u(rng), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(DegToRad(25) * u(rng), Eigen::Vector3d::UnitZ()))
                                  .toRotationMatrix();
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = r;
    pose.translation() = Eigen::Vector3d(0.22 * z * u(rng), 0.15 * z * u(rng), z) - r * centre;
    const int frame = static_cast<int>(cap.poses.size());
    std::vector<Corner> found;
    int tags = 0, unrefined = 0;
    if (!DetectView(t, k, board, det.get(), pose, frame, o, RenderKey{seed, static_cast<uint64_t>(frame), 0}, refine,
                    false, &found, &tags, &unrefined))
      continue;
    cap.tags += tags, cap.unrefined += unrefined;
    cap.poses.push_back(pose);
    cap.corners.insert(cap.corners.end(), found.begin(), found.end());
  }
  return cap;
}

// The detected corners as the identification's data: one static camera, the board moved by hand.
struct Calibration {
  Head head{"camera", {}, {}, {Camera{"cam", -1, Eigen::Isometry3d::Identity(), 4}}};
  CaptureData data;
};

std::unique_ptr<Calibration> CalibrationData(const RenderedCapture& cap, const CameraIntrinsics& start) {
  auto c = std::make_unique<Calibration>();
  TargetMount board;
  board.name = "board";
  board.placement = TargetPlacement::kFree;
  c->data.head = &c->head;
  c->data.targets = {board};
  c->data.intrinsics = {start};
  c->data.frame_joints.assign(cap.poses.size(), Eigen::VectorXd(0));
  for (const Corner& k : cap.corners) {
    CornerObservation o;
    o.frame = k.frame, o.camera = 0, o.target = 0, o.tag_id = k.feature, o.corner = k.corner;
    o.target_point = k.point, o.pixel = k.detected;
    c->data.observations.push_back(o);
  }
  return c;
}

CameraIntrinsics StartLens(const CameraIntrinsics& t) {
  CameraIntrinsics k = t;
  k.fx *= 1.03, k.fy *= 1.03, k.cx += 6, k.cy -= 5, k.k1 = k.k2 = k.p1 = k.p2 = k.k3 = 0;
  return k;
}

// The intrinsics identified from `cap` (cluster-robust σ unless told), their σ; the estimated
// pixel σ in *pixel_sigma when given.
std::pair<std::array<double, kIntrinsicsSize>, std::array<double, kIntrinsicsSize>> Identified(
    const RenderedCapture& cap, const CameraIntrinsics& truth, bool cluster = true, double* pixel_sigma = nullptr) {
  auto c = CalibrationData(cap, StartLens(truth));
  IdentifyOptions o;  // avs calibrate's defaults (Huber loss at 1 px)
  o.estimate_intrinsics = true;
  o.cluster_robust_covariance = cluster;
  const IdentificationResult r = IdentifyHead(c->data, o);
  EXPECT_TRUE(r.converged) << r.message;
  std::array<double, kIntrinsicsSize> x{}, sigma{};
  for (int i = 0; i < kIntrinsicsSize; ++i) {
    const int p = r.layout.IntrinsicsOffset(0) + i;
    EXPECT_TRUE(r.measured[p]) << r.layout.labels[p];
    x[i] = r.estimate[p], sigma[i] = r.sigma[p];
  }
  if (pixel_sigma) *pixel_sigma = r.noise.pixel_sigma;
  return {x, sigma};
}

// (x̂ − x_true)/σ of the nine intrinsics, identified from `cap`.
std::array<double, kIntrinsicsSize> NormalisedErrors(const RenderedCapture& cap, const CameraIntrinsics& truth,
                                                    bool cluster, double* pixel_sigma) {
  const auto [x, sigma] = Identified(cap, truth, cluster, pixel_sigma);
  const auto t = truth.ToArray();
  std::array<double, kIntrinsicsSize> z{};
  for (int i = 0; i < kIntrinsicsSize; ++i) z[i] = (x[i] - t[i]) / sigma[i];
  return z;
}

const char* const kNames[kIntrinsicsSize] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};

// Over `seeds` captures: per intrinsic the RMS and largest |normalised error|; prints them.
struct Coverage {
  std::array<double, kIntrinsicsSize> rms{}, worst{};
  double rms_all = 0, worst_all = 0, pixel_sigma = 0;
  void Add(const std::array<double, kIntrinsicsSize>& z) {
    for (int i = 0; i < kIntrinsicsSize; ++i) rms[i] += z[i] * z[i], worst[i] = std::max(worst[i], std::abs(z[i]));
  }
  void Finish(int seeds) {
    double all = 0;
    for (int i = 0; i < kIntrinsicsSize; ++i) {
      all += rms[i];
      rms[i] = std::sqrt(rms[i] / seeds);
      worst_all = std::max(worst_all, worst[i]);
    }
    rms_all = std::sqrt(all / (seeds * kIntrinsicsSize));
  }
  void Print(const char* what, const char* sigma) const {
    std::printf("[ coverage ] %s, %s sigma: normalised-error RMS %.2f (largest %.2f);", what, sigma, rms_all, worst_all);
    for (int i = 0; i < kIntrinsicsSize; ++i) std::printf(" %s %.2f/%.2f", kNames[i], rms[i], worst[i]);
    std::printf("\n");
  }
};
// Over `seeds` captures: the normalised errors with the model's σ and with cluster-robust σ.
// flip: each detected error (detected − true) times a random sign, one per tag in an image
// (kPerTag) or per image (kPerImage): a wild cluster bootstrap of the captures, which keeps every
// error's size and the structure within the unit and destroys only the relation between units.
enum class Flip { kNone, kPerTag, kPerImage };
std::pair<Coverage, Coverage> Cover(const Target& t, const CameraIntrinsics& truth, int seeds, int views, bool refine,
                                    const char* what, const RenderOptions& o = RenderOptions{}, Flip flip = Flip::kNone,
                                    int first_seed = 1000) {
  Coverage model, cluster;
  double ps = 0;
  for (int s = 0; s < seeds; ++s) {
    RenderedCapture cap = RenderCapture(t, truth, views, first_seed + s, refine, o);
    if (flip != Flip::kNone) {
      std::mt19937_64 rng(77 + s);
      std::map<std::pair<int, int>, double> sign;
      for (Corner& c : cap.corners) {
        const std::pair<int, int> unit(c.frame, flip == Flip::kPerTag ? c.feature : -1);
        auto it = sign.find(unit);
        if (it == sign.end()) it = sign.emplace(unit, (rng() & 1) ? 1.0 : -1.0).first;
        c.detected = c.truth + it->second * (c.detected - c.truth);
      }
    }
    model.Add(NormalisedErrors(cap, truth, false, &ps));
    model.pixel_sigma += ps / seeds;
    const std::array<double, kIntrinsicsSize> z = NormalisedErrors(cap, truth, true, &ps);
    cluster.Add(z);
    // The seeds that make the largest normalised errors, and their worst corners.
    const int worst = static_cast<int>(std::max_element(z.begin(), z.end(), [](double a, double b) { return std::abs(a) < std::abs(b); }) - z.begin());
    if (std::abs(z[worst]) > 2.5) {
      double largest = 0;
      int over = 0;
      for (const Corner& c : cap.corners) largest = std::max(largest, (c.detected - c.truth).norm()), over += (c.detected - c.truth).norm() > 0.2;
      std::printf("[ coverage ] seed %d: %s %+.2f (cluster-robust); %zu corners, largest error %.3f px, %d above 0.2 px\n", first_seed + s,
                  kNames[worst], z[worst], cap.corners.size(), largest, over);
    }
  }
  model.Finish(seeds), cluster.Finish(seeds);
  std::printf("[ coverage ] %s, %d seeds x %d views, pixel sigma %.4f px\n", what, seeds, views, model.pixel_sigma);
  model.Print(what, "model");
  cluster.Print(what, "cluster-robust");
  return {model, cluster};
}

// What the detected corners carry against the true projections: mean and RMS, the radial
// component by image radius, the component towards the tag centre by tag size, and the
// correlation of the errors of one tag's corners (adjacent, diagonal) and of neighbouring tags.
// The outward offset of a tag's edge (the mean over its two ends of the corner error along the
// edge's outward normal) by the tag's cell across the edge: a bias there is a bias of the tag's
// size and foreshortening.
struct Diagnosis {
  double worst_radial = 0;      // largest |mean radial error| over the radius bins of 100 corners or more
  double small_cell_edges = 0;  // mean outward edge offset, cells 2.5-4 px across the edge
};
Diagnosis Diagnose(const Target& t, const CameraIntrinsics& k, int seeds, int views, bool refine, const char* what) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  double sq = 0;
  int n = 0;
  const int nbins = 5;
  const double rmax = std::hypot(k.width / 2.0, k.height / 2.0);
  std::vector<double> radial(nbins, 0), radial_sq(nbins, 0);
  std::vector<int> radial_n(nbins, 0);
  std::map<int, std::pair<double, int>> inward;  // tag size bin (10 px) -> sum, count
  double adj = 0, diag = 0, neigh = 0, var = 0;
  int nadj = 0, ndiag = 0, nneigh = 0, tags = 0, unrefined = 0;
  const double cell_edges[] = {0, 2.5, 3, 3.5, 4, 5, 6, 1e9};
  std::vector<double> edge_sum(7, 0), edge_sq(7, 0);
  std::vector<int> edge_n(7, 0);
  const int cells = t.is_apriltag() ? FindTagFamily(t.family)->width_at_border : 1;
  // The error common to a tag's corners (their mean) and the rest, by the tag's distance from the
  // image border (its nearest corner, px); and the mean of the tag means in each image against
  // what independent tag means would give.
  const double border_edges[] = {0, 5, 10, 20, 40, 1e9};
  std::vector<double> common_sq(5, 0), rest_sq(5, 0);
  std::vector<int> common_n(5, 0);
  double image_mean_sq = 0, image_mean_expected = 0;
  // A tag's mean error in its own axes (u: corner 0 → 1, v: corner 0 → 3; px), by tag id over
  // every view and seed: a bias that follows the tag's printed pattern (the same in every view).
  std::map<int, std::pair<Eigen::Vector2d, Eigen::Vector2d>> by_id;  // id -> sum, sum of squares
  std::map<int, int> by_id_n;
  int tail[3] = {0, 0, 0};
  // A tag's mean error along its perspective gradient P (towards its larger, nearer side; |P| the
  // relative difference of opposite edges' lengths), by |P|: sum, sum of squares, count.
  const double persp_edges[] = {0, 0.02, 0.05, 0.1, 1e9};
  std::vector<double> persp_sum(4, 0), persp_sq(4, 0);
  std::vector<int> persp_n(4, 0);
  double largest_error = 0;
  for (int s = 0; s < seeds; ++s) {
    const RenderedCapture cap = RenderCapture(t, k, views, 1000 + s, refine);
    tags += cap.tags, unrefined += cap.unrefined;
    std::map<std::pair<int, int>, std::array<Eigen::Vector2d, 4>> err, where;  // (frame, tag)
    for (const Corner& c : cap.corners) {
      const Eigen::Vector2d e = c.detected - c.truth;
      mean += e, sq += e.squaredNorm(), ++n;
      largest_error = std::max(largest_error, e.norm());
      tail[0] += e.norm() > 0.15, tail[1] += e.norm() > 0.2, tail[2] += e.norm() > 0.3;
      const Eigen::Vector2d d = c.truth - Eigen::Vector2d(k.cx, k.cy);
      const int b = std::min(nbins - 1, static_cast<int>(nbins * d.norm() / rmax));
      radial[b] += e.dot(d.normalized()), radial_sq[b] += e.squaredNorm(), ++radial_n[b];
      err[{c.frame, c.feature}][c.corner] = e;
      where[{c.frame, c.feature}][c.corner] = c.truth;
    }
    if (!t.is_apriltag()) continue;
    std::map<int, std::pair<Eigen::Vector2d, int>> per_image;  // frame -> sum of tag means, tags
    std::map<int, double> per_image_sq;
    for (const auto& [key, e] : err) {
      const auto& w = where[key];
      {
        const Eigen::Vector2d m = (e[0] + e[1] + e[2] + e[3]) / 4;
        double border = 1e9;
        for (const Eigen::Vector2d& c : w) border = std::min({border, c.x(), c.y(), k.width - 1 - c.x(), k.height - 1 - c.y()});
        const int bin = static_cast<int>(std::upper_bound(std::begin(border_edges), std::end(border_edges), border) - std::begin(border_edges)) - 1;
        common_sq[bin] += m.squaredNorm(), ++common_n[bin];
        for (int c = 0; c < 4; ++c) rest_sq[bin] += (e[c] - m).squaredNorm() / 4;
        {
          const Eigen::Vector2d du = ((w[1] + w[2]) - (w[0] + w[3])).normalized(), dv = ((w[3] + w[2]) - (w[0] + w[1])).normalized();
          const double l03 = (w[3] - w[0]).norm(), l12 = (w[2] - w[1]).norm(), l01 = (w[1] - w[0]).norm(), l32 = (w[2] - w[3]).norm();
          const Eigen::Vector2d pg = (l12 - l03) / (l12 + l03) * du + (l32 - l01) / (l32 + l01) * dv;
          const int pb = static_cast<int>(std::upper_bound(std::begin(persp_edges), std::end(persp_edges), pg.norm()) - std::begin(persp_edges)) - 1;
          if (pg.norm() > 0) {
            const double along = m.dot(pg.normalized());
            persp_sum[pb] += along, persp_sq[pb] += along * along, ++persp_n[pb];
          }
        }
        const Eigen::Vector2d u = (w[1] - w[0]).normalized(), v = (w[3] - w[0]).normalized();
        const Eigen::Vector2d local(m.dot(u), m.dot(v));
        auto& id = by_id.try_emplace(key.second, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()).first->second;
        id.first += local, id.second += local.cwiseProduct(local), ++by_id_n[key.second];
        auto& im = per_image.try_emplace(key.first, Eigen::Vector2d::Zero(), 0).first->second;
        im.first += m, ++im.second;
        per_image_sq[key.first] += m.squaredNorm();
      }
      const Eigen::Vector2d centre = (w[0] + w[1] + w[2] + w[3]) / 4;
      const double size = ((w[0] - w[1]).norm() + (w[1] - w[2]).norm() + (w[2] - w[3]).norm() + (w[3] - w[0]).norm()) / 4;
      for (int q = 0; q < 4; ++q) {
        const Eigen::Vector2d a = w[q], b = w[(q + 1) % 4], dir = (b - a).normalized();
        Eigen::Vector2d nrm(-dir.y(), dir.x());
        if (nrm.dot(0.5 * (a + b) - centre) < 0) nrm = -nrm;
        const double across = (0.5 * (a + b) - 0.5 * (w[(q + 2) % 4] + w[(q + 3) % 4])).dot(nrm) / cells;
        const double off = 0.5 * (e[q] + e[(q + 1) % 4]).dot(nrm);
        const int bin = static_cast<int>(std::upper_bound(std::begin(cell_edges), std::end(cell_edges), across) - std::begin(cell_edges)) - 1;
        edge_sum[bin] += off, edge_sq[bin] += off * off, ++edge_n[bin];
      }
      for (int c = 0; c < 4; ++c) {
        auto& in = inward[static_cast<int>(size / 10)];
        in.first += e[c].dot((centre - w[c]).normalized()), ++in.second;
        var += e[c].squaredNorm();
        adj += e[c].dot(e[(c + 1) % 4]), ++nadj;
        if (c < 2) diag += e[c].dot(e[c + 2]), ++ndiag;
      }
      // The tag to the right on the board (same row), same corner.
      const auto right = err.find({key.first, key.second + 1});
      if (right != err.end() && (key.second - t.first_id) % t.cols != t.cols - 1)
        for (int c = 0; c < 4; ++c) neigh += e[c].dot(right->second[c]), ++nneigh;
    }
    for (const auto& [frame, im] : per_image) {
      const int nt = im.second;
      image_mean_sq += (im.first / nt).squaredNorm();
      image_mean_expected += per_image_sq[frame] / nt / nt;  // E|mean|² if the tag means were independent, zero-mean
    }
  }
  mean /= n;
  std::printf("[ diagnosis ] %s, %d seeds x %d views, %d corners: mean detected - true (%+.4f, %+.4f) px, RMS %.4f px\n",
              what, seeds, views, n, mean.x(), mean.y(), std::sqrt(sq / n));
  std::printf("  the tail: %d corners above 0.15 px, %d above 0.2 px, %d above 0.3 px; largest %.3f px\n", tail[0], tail[1], tail[2], largest_error);
  if (refine) std::printf("  refinement failed (tag dropped, as avs detect does) on %d of %d tags\n", unrefined, tags + unrefined);
  Diagnosis out;
  double& worst_radial = out.worst_radial;
  for (int b = 0; b < nbins; ++b)
    if (radial_n[b] >= 100) worst_radial = std::max(worst_radial, std::abs(radial[b] / radial_n[b]));
  for (int b = 0; b < nbins; ++b)
    if (radial_n[b])
      std::printf("  radius %3.0f-%3.0f px: %5d corners, mean radial error %+.4f px, RMS %.4f px\n", b * rmax / nbins,
                  (b + 1) * rmax / nbins, radial_n[b], radial[b] / radial_n[b], std::sqrt(radial_sq[b] / radial_n[b]));
  if (!t.is_apriltag()) return out;
  for (const auto& [bin, sc] : inward)
    std::printf("  tags %3d-%3d px: %5d corners, mean shift towards the tag centre %+.4f px\n", 10 * bin, 10 * bin + 10,
                sc.second, sc.first / sc.second);
  const double v = var / nadj;
  std::printf("  correlation of corner errors (e_i . e_j / E|e|^2): adjacent corners of a tag %+.2f, diagonal %+.2f, "
              "same corner of neighbouring tags %+.2f\n",
              adj / nadj / v, diag / ndiag / v, neigh / nneigh / v);
  for (int b = 0; b < 5; ++b)
    if (common_n[b])
      std::printf("  tags %2.0f-%2.0f px from the image border: %5d tags, RMS of the tag's mean error %.4f px, of the rest %.4f px\n",
                  border_edges[b], std::min(border_edges[b + 1], 99.0), common_n[b], std::sqrt(common_sq[b] / common_n[b]),
                  std::sqrt(rest_sq[b] / common_n[b]));
  std::printf("  mean of the tag means in an image: RMS %.4f px (%.4f px if the tag means were independent)\n",
              std::sqrt(image_mean_sq / (seeds * views)), std::sqrt(image_mean_expected / (seeds * views)));
  {
    // The spread of the per-id means against what independent tag errors would give (chi² / dof).
    Eigen::Vector2d chi2 = Eigen::Vector2d::Zero(), spread = Eigen::Vector2d::Zero();
    int ids = 0;
    for (const auto& [id, sums] : by_id) {
      const int n = by_id_n[id];
      if (n < 10) continue;
      const Eigen::Vector2d mean = sums.first / n, var = sums.second / n - mean.cwiseProduct(mean);
      chi2 += mean.cwiseProduct(mean).cwiseQuotient(var / n), spread += mean.cwiseProduct(mean), ++ids;
    }
    if (ids > 0)
      std::printf("  per tag id (%d ids), the tag's mean error in its own axes u, v: RMS over ids of the id's mean "
                  "%.4f, %.4f px; chi2/dof against independent errors %.2f, %.2f\n",
                  ids, std::sqrt(spread.x() / ids), std::sqrt(spread.y() / ids), chi2.x() / ids, chi2.y() / ids);
  }
  for (int b = 0; b < 4; ++b)
    if (persp_n[b] > 1)
      std::printf("  perspective gradient %.2f-%.2f: %5d tags, mean error towards the tag's nearer side %+.4f px (± %.4f)\n",
                  persp_edges[b], std::min(persp_edges[b + 1], 9.0), persp_n[b], persp_sum[b] / persp_n[b],
                  std::sqrt((persp_sq[b] / persp_n[b] - std::pow(persp_sum[b] / persp_n[b], 2)) / persp_n[b]));
  double small = 0;
  int nsmall = 0;
  for (int b = 0; b < 7; ++b) {
    if (edge_n[b])
      std::printf("  cells %.1f-%.1f px across the edge: %5d edges, mean outward offset %+.4f px, RMS %.4f px\n",
                  cell_edges[b], std::min(cell_edges[b + 1], 99.0), edge_n[b], edge_sum[b] / edge_n[b],
                  std::sqrt(edge_sq[b] / edge_n[b]));
    if (b >= 1 && b <= 3) small += edge_sum[b], nsmall += edge_n[b];
  }
  out.small_cell_edges = small / std::max(1, nsmall);
  return out;
}

// The refinement on its own: a tag of about 150 px near the image corner, through the barrel
// lens, where libapriltag's straight edges miss the curved ones by tenths of a px.
TEST(CalibrateRender, RefinedCornersFollowCurvedEdges) {
  Target t;
  t.rows = t.cols = 1, t.tag_size_mm = 100, t.spacing_mm = 25;
  const BoardTexture board(t);
  AprilTagSettings raw_settings, refined_settings;
  raw_settings.quad_decimate = refined_settings.quad_decimate = 1;
  refined_settings.refine_corners = true;
  const AprilTagDetector raw(t.family, raw_settings), refined(t.family, refined_settings);
  for (bool distortion : {false, true}) {
    const CameraIntrinsics k = TrueLens(distortion);
    double worst_raw = 0, worst_refined = 0;
    for (int view = 0; view < 4; ++view) {
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear() = Eigen::AngleAxisd(0.3 + 0.4 * view, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                      Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitY()).toRotationMatrix();
      const Eigen::Vector3d at((view % 2 ? 1 : -1) * 65.0, (view / 2 ? 1 : -1) * 40.0, 310);
      pose.translation() = at - pose.linear() * Eigen::Vector3d(50, 50, 0);
      const cv::Mat img = RenderView(board, k, pose, RenderOptions{}, RenderKey{7, static_cast<uint64_t>(view), 0});
      const std::vector<RawTagDetection> a = raw.Detect(img), b = refined.Detect(img);
      ASSERT_EQ(a.size(), 1u);
      ASSERT_EQ(b.size(), 1u);
      for (int c = 0; c < 4; ++c) {
        const Eigen::Vector2d truth = Project(k, pose * *FeaturePoint(t, 0, c));
        worst_raw = std::max(worst_raw, (a[0].corners[c] - truth).norm());
        worst_refined = std::max(worst_refined, (b[0].corners[c] - truth).norm());
      }
    }
    std::printf("%s: largest corner error libapriltag %.3f px, refined %.3f px\n", distortion ? "barrel lens" : "pinhole",
                worst_raw, worst_refined);
    EXPECT_LT(worst_refined, 0.05);
    if (distortion) {
      EXPECT_GT(worst_raw, 0.2);  // what the refinement is for
    }
  }
}

// The bar fit's Φ and φ (calib/tag_corners.h TabulatedNormal) against the C library's erfc and
// exp, on a grid finer than the table's and beyond its range; the bar profile's Jacobian against
// central finite differences of the profile itself.
TEST(CalibrateRender, TabulatedNormalAndBarProfile) {
  double worst_cdf = 0, worst_pdf = 0;
  for (double z = -10; z <= 10; z += 1.0 / 1024 + 1e-7) {
    double pdf = -1;
    const double cdf = TabulatedNormal(z, &pdf);
    worst_cdf = std::max(worst_cdf, std::abs(cdf - 0.5 * std::erfc(-z / std::sqrt(2.0))));
    worst_pdf = std::max(worst_pdf, std::abs(pdf - std::exp(-0.5 * z * z) / std::sqrt(2 * M_PI)));
    EXPECT_EQ(TabulatedNormal(z, nullptr), cdf);
  }
  std::printf("tabulated normal: largest error of the distribution %.2g, of the density %.2g\n", worst_cdf, worst_pdf);
  EXPECT_LT(worst_cdf, 3e-10);
  EXPECT_LT(worst_pdf, 3e-10);
  EXPECT_TRUE(std::isnan(TabulatedNormal(std::numeric_limits<double>::quiet_NaN(), nullptr)));
  // a, b, c, w, σ, m: a black bar on white, an inner edge of partial contrast.
  const std::array<double, 6> x = {230, 190, 1.3, 3.1, 0.85, 0.7};
  for (double tau = -4.5; tau <= 3.5; tau += 0.25) {
    std::array<double, 6> jac;
    const double v = BarProfile(x, tau, &jac);
    EXPECT_EQ(v, BarProfile(x, tau, nullptr));
    for (int i = 0; i < 6; ++i) {
      const double h = 1e-5;
      std::array<double, 6> lo = x, hi = x;
      lo[i] -= h, hi[i] += h;
      const double fd = (BarProfile(hi, tau, nullptr) - BarProfile(lo, tau, nullptr)) / (2 * h);
      EXPECT_NEAR(jac[i], fd, 1e-4 * (1 + std::abs(fd))) << "parameter " << i << " at tau " << tau;
    }
  }
}

// Edge points on their own (calib/tag_corners.h EdgePoint) against the true edges of a rendered
// board through a pinhole lens (straight edges: the true edge is the line through the true
// corners), sampled along the tag's grid lines as RefineTagCorners does. By the cell across the
// edge and by what lies one cell inside: the border's colour (one edge) or the outside's (a bar
// one cell wide, whose inner edge biased the plain gradient centroid outwards: +0.064 px at
// 2.5-3 px cells, +0.027 px at 3-3.5 px) and near a corner (within 1.5 cells: +0.023 px at cells
// below 4 px when sampled along the normal).
// The grey level of the pixel nearest p (false outside the image).
bool Grey(const cv::Mat& img, const Eigen::Vector2d& p, double* v) {
  const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
  if (x < 0 || y < 0 || x >= img.cols || y >= img.rows) return false;
  *v = img.at<uint8_t>(y, x);
  return true;
}

TEST(CalibrateRender, EdgePointsUnbiasedOnSmallTiltedTags) {
  const CameraIntrinsics k = TrueLens(false);
  const Target t = AprilBoard();
  const BoardTexture board(t);
  const int cells = FindTagFamily(t.family)->width_at_border;
  std::mt19937_64 rng(1000);
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Vector3d centre(t.width_mm() / 2, t.height_mm() / 2, 0);
  // (small cells < 4 px, bar inside, within 1.5 cells of a corner) -> sum, n
  std::map<std::array<int, 3>, std::pair<double, int>> bins;
  for (int view = 0; view < 8; ++view) {
    const double z = 345 + 55 * u(rng);
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(DegToRad(40) * u(rng), Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(DegToRad(40) * u(rng), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(DegToRad(25) * u(rng), Eigen::Vector3d::UnitZ()))
                                  .toRotationMatrix();
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = r;
    pose.translation() = Eigen::Vector3d(0.22 * z * u(rng), 0.15 * z * u(rng), z) - r * centre;
    const cv::Mat img = RenderView(board, k, pose, RenderOptions{}, RenderKey{1000, static_cast<uint64_t>(view), 0});
    for (int id : t.FeatureIds()) {
      std::array<Eigen::Vector2d, 4> w;
      bool in = true;
      for (int c = 0; c < 4; ++c) {
        w[c] = Project(k, pose * *FeaturePoint(t, id, c));
        in = in && Inside(k, w[c], 5);
      }
      if (!in) continue;
      const Eigen::Vector2d ctr = (w[0] + w[1] + w[2] + w[3]) / 4;
      for (int q = 0; q < 4; ++q) {
        const Eigen::Vector2d a = w[q], b = w[(q + 1) % 4];
        const double len = (b - a).norm();
        const Eigen::Vector2d dir = (b - a) / len;
        Eigen::Vector2d n(-dir.y(), dir.x());
        if (n.dot(0.5 * (a + b) - ctr) < 0) n = -n;
        const double cell = (0.5 * (a + b) - 0.5 * (w[(q + 2) % 4] + w[(q + 3) % 4])).dot(n) / cells;
        const double h = std::min(0.4 * cell, 3.0), margin = std::max(2.0, 0.6 * cell);
        if (h < 1.0) continue;
        const Eigen::Vector2d qa = (w[q] - w[(q + 3) % 4]).normalized(), qb = (w[(q + 1) % 4] - w[(q + 2) % 4]).normalized();
        for (double s = margin; s <= len - margin; s += 1.0) {
          const Eigen::Vector2d p = a + s * dir, dq = ((1 - s / len) * qa + (s / len) * qb).normalized();
          double vin = 0, vout = 0, inner = 0;
          if (!Grey(img, p - h * n, &vin) || !Grey(img, p + h * n, &vout) || !Grey(img, p - 1.5 * cell * n, &inner)) continue;
          Eigen::Vector2d x;
          if (!EdgePoint(img, p, dir, n, dq, cell, h, 1.0, 0.5 * (vin + vout), vin, &x)) continue;
          const double offset = (x - a).dot(n);  // the true edge is the line through a and b
          auto& bin = bins[{cell < 4, inner > 0.5 * (vin + vout), std::min(s, len - s) < 1.5 * len / cells}];
          bin.first += offset, ++bin.second;
        }
      }
    }
  }
  for (const auto& [key, sum] : bins) {
    const double mean = sum.first / sum.second;
    std::printf("cells %s 4 px, %s inside, %s: %5d points, mean offset %+.4f px\n", key[0] ? "below" : "above",
                key[1] ? "a bar" : "one edge", key[2] ? "near a corner" : "mid-edge", sum.second, mean);
    if (sum.second >= 100) {
      EXPECT_LT(std::abs(mean), 0.01);
    }
  }
}

// ClusterRobustCovariance on corners with known noise (the true projections of a rendered
// capture plus Gaussian noise, 20 noise seeds): with independent noise it agrees with the model's
// σ; with a shift common to the four corners of each tag (correlation 0.86) the model's σ are
// too small (they assume independent corners) and the sandwich's cover the truth.
TEST(CalibrateRender, ClusterRobustSigmaCoverWithinTagCorrelation) {
  const CameraIntrinsics k = TrueLens(true);
  const RenderedCapture cap = RenderCapture(AprilBoard(), k, 8, 77, true);
  const auto t = k.ToArray();
  for (bool common : {false, true}) {
    double lo = 1e9, hi = 0, sum_model = 0, sum_cluster = 0, worst = 0;
    const int seeds = 20;
    for (int seed = 0; seed < seeds; ++seed) {
      std::mt19937_64 rng(5 + seed);
      std::normal_distribution<double> n(0, 1);
      RenderedCapture noisy = cap;
      std::map<std::pair<int, int>, Eigen::Vector2d> shift;
      for (Corner& c : noisy.corners) {
        auto it = shift.find({c.frame, c.feature});
        if (it == shift.end()) it = shift.emplace(std::make_pair(c.frame, c.feature), Eigen::Vector2d(n(rng), n(rng))).first;
        const Eigen::Vector2d e(n(rng), n(rng));
        c.detected = c.truth + (common ? Eigen::Vector2d(0.05 * it->second + 0.02 * e) : Eigen::Vector2d(0.05 * e));
      }
      auto data = CalibrationData(noisy, StartLens(k));
      IdentifyOptions o;
      o.estimate_intrinsics = true;
      o.loss = LossKind::kNone;
      const IdentificationResult model = IdentifyHead(data->data, o);
      o.cluster_robust_covariance = true;
      const IdentificationResult cluster = IdentifyHead(data->data, o);
      ASSERT_TRUE(model.converged && cluster.converged);
      for (int i = 0; i < kIntrinsicsSize; ++i) {
        const int p = model.layout.IntrinsicsOffset(0) + i;
        EXPECT_NEAR(model.estimate[p], cluster.estimate[p], 1e-6 * model.sigma[p]);  // the covariance only
        const double ratio = cluster.sigma[p] / model.sigma[p];
        lo = std::min(lo, ratio), hi = std::max(hi, ratio);
        const double zm = (model.estimate[p] - t[i]) / model.sigma[p], zc = (cluster.estimate[p] - t[i]) / cluster.sigma[p];
        sum_model += zm * zm, sum_cluster += zc * zc, worst = std::max(worst, std::abs(zc));
      }
      if (!common) break;  // independent noise: the ratio of one capture says it
    }
    const double rms_model = std::sqrt(sum_model / (kIntrinsicsSize * (common ? seeds : 1)));
    const double rms_cluster = std::sqrt(sum_cluster / (kIntrinsicsSize * (common ? seeds : 1)));
    std::printf("%s: cluster-robust / model sigma %.2f-%.2f; normalised-error RMS model %.2f, cluster-robust %.2f "
                "(largest %.2f)\n",
                common ? "shift common to each tag" : "independent noise", lo, hi, rms_model, rms_cluster, worst);
    if (common) {
      EXPECT_GT(rms_model, 1.15);  // the model's σ do not cover
      EXPECT_GT(rms_cluster, 0.75);
      EXPECT_LT(rms_cluster, 1.3);
      EXPECT_LT(worst, 3.5);
    } else {
      EXPECT_GT(lo, 0.8);
      EXPECT_LT(hi, 1.25);
    }
  }
}

// The refined corners' error split into the part the view fixes and the rest (issue 13: what fails
// the AprilTag coverage). Each capture's poses are rendered `renders` times with different render
// keys (other area-sampling jitter, sensor noise and lighting gradient; the same poses, lens and
// vignette) and detected; a corner's BIAS is its mean error over the renders (corners of the tags
// found, refined, in every render), its NOISE the first render's error less the bias. Calibrating
// on the true corners plus one part at a time (the same corners, normalised by the first render's
// cluster-robust σ) says what each part does to the intrinsics; the calibration is linear in
// errors this small, so z(actual) = z(bias) + z(noise). The bias still carries 1/renders of the
// noise: its floor is the same calibration on half the difference of two halves of the renders
// (noise of the bias's variance, no bias). Each part is also calibrated with its sign flipped per
// image: what that changes is the part's relation ACROSS images (the thing the flip tests showed
// the σ miss). And every render is calibrated on its own (its own σ): other noise realisations of
// the same poses. Last, the goal's own spread: the same corners' true projections plus
// independent Gaussian noise of the first render's per-axis RMS, `gaussian` draws of the 20
// seeds, each with its own cluster-robust σ (a σ model that is right by construction).
struct TagClass {
  const char* name;
  std::function<bool(const std::array<Eigen::Vector2d, 4>&)> in;  // the tag's true corners
};
struct SplitCoverage {
  Coverage actual, bias, floor, noise;          // the first render's σ
  Coverage actual_flip, bias_flip, noise_flip;  // the same, times a random sign per image
  std::vector<Coverage> renders;                // each render on its own (its own σ)
  Coverage pooled;                              // every render's z, pooled
  std::vector<Coverage> gaussian;               // independent Gaussian noise, per draw
};
SplitCoverage CoverBiasAndNoise(const Target& t, const CameraIntrinsics& k, int seeds, int views, int renders,
                                int gaussian, const std::vector<TagClass>& classes) {
  SplitCoverage out;
  out.renders.resize(renders), out.gaussian.resize(gaussian);
  std::vector<double> class_bias_sq(classes.size(), 0), class_floor_sq(classes.size(), 0);
  std::vector<size_t> class_n(classes.size(), 0);
  const BoardTexture board(t);
  const std::unique_ptr<AprilTagDetector> det = Detector(t);
  const RenderOptions o;
  const auto ta = k.ToArray();
  double bias_sq = 0, floor_sq = 0, noise_sq = 0;
  size_t corners = 0;
  for (int s = 0; s < seeds; ++s) {
    const uint64_t seed = 1000 + s;
    const RenderedCapture first = RenderCapture(t, k, views, seed, true, o);  // the coverage test's capture
    using Key = std::array<int, 3>;                                          // frame, feature, corner
    std::map<Key, std::vector<Eigen::Vector2d>> errors;
    std::map<Key, Corner> corner;
    for (const Corner& c : first.corners) {
      errors[{c.frame, c.feature, c.corner}].push_back(c.detected - c.truth);
      corner[{c.frame, c.feature, c.corner}] = c;
    }
    for (int r = 1; r < renders; ++r)
      for (int f = 0; f < static_cast<int>(first.poses.size()); ++f) {
        std::vector<Corner> found;
        int tags = 0, unrefined = 0;
        DetectView(t, k, board, det.get(), first.poses[f], f, o, RenderKey{seed + 1000000ull * r, static_cast<uint64_t>(f), 0},
                   true, true, &found, &tags, &unrefined);
        for (const Corner& c : found) {
          auto it = errors.find({c.frame, c.feature, c.corner});
          if (it != errors.end() && static_cast<int>(it->second.size()) == r) it->second.push_back(c.detected - c.truth);
        }
      }
    std::map<std::pair<int, int>, int> complete;  // (frame, tag) -> corners found in every render
    for (const auto& [key, e] : errors) complete[{key[0], key[1]}] += static_cast<int>(e.size()) == renders;
    std::map<std::pair<int, int>, std::array<Eigen::Vector2d, 4>> tag_truth;
    for (const auto& [key, e] : errors)
      if (complete[{key[0], key[1]}] == 4) tag_truth[{key[0], key[1]}][key[2]] = corner[key].truth;
    RenderedCapture actual, bias, floor, noise;
    actual.poses = bias.poses = floor.poses = noise.poses = first.poses;
    for (const auto& [key, e] : errors) {
      if (complete[{key[0], key[1]}] != 4) continue;
      Eigen::Vector2d mean = Eigen::Vector2d::Zero(), half = Eigen::Vector2d::Zero();
      for (int r = 0; r < renders; ++r) mean += e[r] / renders, half += (r < renders / 2 ? 1.0 : -1.0) * e[r] / renders;
      Corner c = corner[key];
      actual.corners.push_back(c);
      c.detected = c.truth + mean, bias.corners.push_back(c);
      c.detected = c.truth + half, floor.corners.push_back(c);
      c.detected = c.truth + e[0] - mean, noise.corners.push_back(c);
      bias_sq += mean.squaredNorm(), floor_sq += half.squaredNorm(), noise_sq += (e[0] - mean).squaredNorm(), ++corners;
      for (size_t i = 0; i < classes.size(); ++i)
        if (classes[i].in(tag_truth[{key[0], key[1]}]))
          class_bias_sq[i] += mean.squaredNorm(), class_floor_sq[i] += half.squaredNorm(), ++class_n[i];
    }
    const auto own = [&](const RenderedCapture& cap) {
      const auto [x, sigma] = Identified(cap, k);
      std::array<double, kIntrinsicsSize> z{};
      for (int i = 0; i < kIntrinsicsSize; ++i) z[i] = (x[i] - ta[i]) / sigma[i];
      return z;
    };
    const std::array<double, kIntrinsicsSize> sigma = Identified(actual, k).second;
    const auto z = [&](const RenderedCapture& cap) {
      const auto x = Identified(cap, k).first;
      std::array<double, kIntrinsicsSize> out{};
      for (int i = 0; i < kIntrinsicsSize; ++i) out[i] = (x[i] - ta[i]) / sigma[i];
      return out;
    };
    std::mt19937_64 rng(77 + s);
    std::vector<double> sign(first.poses.size());
    for (double& x : sign) x = (rng() & 1) ? 1.0 : -1.0;
    const auto flipped = [&](RenderedCapture cap) {
      for (Corner& c : cap.corners) c.detected = c.truth + sign[c.frame] * (c.detected - c.truth);
      return cap;
    };
    out.actual.Add(z(actual)), out.bias.Add(z(bias)), out.floor.Add(z(floor)), out.noise.Add(z(noise));
    out.actual_flip.Add(z(flipped(actual))), out.bias_flip.Add(z(flipped(bias))), out.noise_flip.Add(z(flipped(noise)));
    for (int r = 0; r < renders; ++r) {
      RenderedCapture cap = actual;
      for (Corner& c : cap.corners) c.detected = c.truth + errors[{c.frame, c.feature, c.corner}][r];
      const auto zr = own(cap);
      out.renders[r].Add(zr), out.pooled.Add(zr);
    }
    double sq = 0;
    for (const Corner& c : actual.corners) sq += (c.detected - c.truth).squaredNorm();
    std::normal_distribution<double> gauss(0, std::sqrt(sq / (2 * actual.corners.size())));
    for (int g = 0; g < gaussian; ++g) {
      std::mt19937_64 noise_rng(5000 + 100 * s + g);
      RenderedCapture cap = actual;
      for (Corner& c : cap.corners) c.detected = c.truth + Eigen::Vector2d(gauss(noise_rng), gauss(noise_rng));
      out.gaussian[g].Add(own(cap));
    }
  }
  for (Coverage* c : {&out.actual, &out.bias, &out.floor, &out.noise, &out.actual_flip, &out.bias_flip, &out.noise_flip})
    c->Finish(seeds);
  for (Coverage& c : out.renders) c.Finish(seeds);
  for (Coverage& c : out.gaussian) c.Finish(seeds);
  out.pooled.Finish(seeds * renders);
  std::printf("[ split ] %d seeds x %d views, %d renders each, %zu corners: RMS per corner of the bias %.4f px "
              "(its noise floor %.4f px), of the noise %.4f px\n",
              seeds, views, renders, corners, std::sqrt(bias_sq / corners), std::sqrt(floor_sq / corners),
              std::sqrt(noise_sq / corners));
  for (size_t i = 0; i < classes.size(); ++i)
    std::printf("[ split ] %s: %zu corners, RMS of the bias %.4f px (noise floor %.4f px)\n", classes[i].name, class_n[i],
                std::sqrt(class_bias_sq[i] / std::max<size_t>(1, class_n[i])),
                std::sqrt(class_floor_sq[i] / std::max<size_t>(1, class_n[i])));
  out.actual.Print("actual errors (render 0)", "cluster-robust");
  out.bias.Print("bias (mean over renders)", "render 0's");
  out.floor.Print("bias's noise floor", "render 0's");
  out.noise.Print("noise (render 0 less bias)", "render 0's");
  out.actual_flip.Print("actual errors, sign flipped per image", "render 0's");
  out.bias_flip.Print("bias, sign flipped per image", "render 0's");
  out.noise_flip.Print("noise, sign flipped per image", "render 0's");
  for (int r = 0; r < renders; ++r) out.renders[r].Print(("render " + std::to_string(r) + " on its own").c_str(), "cluster-robust");
  out.pooled.Print("every render, pooled", "cluster-robust");
  int met = 0;
  for (int g = 0; g < gaussian; ++g) {
    const Coverage& c = out.gaussian[g];
    met += c.rms_all >= 0.8 && c.rms_all <= 1.25 && c.worst_all <= 3.0;
    std::printf("[ split ] independent Gaussian noise, draw %d: normalised-error RMS %.2f, largest %.2f\n", g, c.rms_all, c.worst_all);
  }
  std::printf("[ split ] independent Gaussian noise: %d of %d draws meet the goal (RMS 0.8-1.25, all within 3 sigma)\n", met, gaussian);
  return out;
}

// The smallest cell across any edge of a tag (px, normal distance; the tag's true corners).
double SmallestCell(const std::array<Eigen::Vector2d, 4>& w, int cells) {
  const Eigen::Vector2d centre = (w[0] + w[1] + w[2] + w[3]) / 4;
  double smallest = 1e9;
  for (int q = 0; q < 4; ++q) {
    const Eigen::Vector2d a = w[q], b = w[(q + 1) % 4], dir = (b - a).normalized();
    Eigen::Vector2d n(-dir.y(), dir.x());
    if (n.dot(0.5 * (a + b) - centre) < 0) n = -n;
    smallest = std::min(smallest, (0.5 * (a + b) - 0.5 * (w[(q + 2) % 4] + w[(q + 3) % 4])).dot(n) / cells);
  }
  return smallest;
}

// Measured (2026-12-25; docs/arrangements.md quotes it): the bias is 0.033 px RMS per corner
// (0.080 px on tags with cells below 3 px, 0.053 px on tags with an edge within 2° of an image
// axis), yet the other three renders of the same poses meet the goal's RMS on their own (1.01,
// 1.01, 1.03; render 0, the coverage test's: 1.25): the coverage test's failure is mostly its
// noise realisation, and a correct σ model meets the goal in only some draws (the Gaussian line).
TEST(CalibrateRenderSlow, BiasAndNoise) {
  const Target t = AprilBoard();
  const CameraIntrinsics k = TrueLens(true);
  const int cells = FindTagFamily(t.family)->width_at_border;
  // The edge nearest an image axis (deg): near 0 its sub-pixel phase is the same all along it.
  const auto axis_angle = [](const std::array<Eigen::Vector2d, 4>& w) {
    double smallest = 90;
    for (int q = 0; q < 4; ++q) {
      const Eigen::Vector2d d = w[(q + 1) % 4] - w[q];
      const double a = std::atan2(std::abs(d.y()), std::abs(d.x())) * 180 / M_PI;
      smallest = std::min({smallest, a, 90 - a});
    }
    return smallest;
  };
  const std::vector<TagClass> classes = {
      {"tags with cells < 3 px", [&](const auto& w) { return SmallestCell(w, cells) < 3; }},
      {"tags with cells 3-4 px", [&](const auto& w) { const double c = SmallestCell(w, cells); return c >= 3 && c < 4; }},
      {"tags with cells 4-5 px", [&](const auto& w) { const double c = SmallestCell(w, cells); return c >= 4 && c < 5; }},
      {"tags with cells >= 5 px", [&](const auto& w) { return SmallestCell(w, cells) >= 5; }},
      {"tags with an edge within 2 deg of an image axis", [&](const auto& w) { return axis_angle(w) < 2; }},
      {"tags with every edge 2+ deg off the axes", [&](const auto& w) { return axis_angle(w) >= 2; }},
  };
  const SplitCoverage c = CoverBiasAndNoise(t, k, 20, 16, 4, 8, classes);
  // The σ cover other noise realisations of the same poses (measured 1.01, 1.01, 1.03).
  for (int r = 1; r < 4; ++r) {
    EXPECT_GE(c.renders[r].rms_all, 0.8);
    EXPECT_LE(c.renders[r].rms_all, 1.15);
  }
  EXPECT_LE(c.pooled.rms_all, 1.15);  // measured 1.08
  // The bias calibrated on its own moves the intrinsics by less than their σ (measured RMS 0.74,
  // floor 0.50).
  EXPECT_LE(c.bias.rms_all, 0.85);
}

TEST(CalibrateRenderSlow, Diagnosis) {
  // libapriltag's corners drift outwards with the radius (measured: up to +0.08 px in the bins
  // of 100+ corners); refined corners must not (measured: below 0.002 px).
  EXPECT_GT(Diagnose(AprilBoard(), TrueLens(true), 4, 16, false, "AprilTag 5x7, barrel lens, libapriltag").worst_radial, 0.05);
  const Diagnosis refined = Diagnose(AprilBoard(), TrueLens(true), 4, 16, true, "AprilTag 5x7, barrel lens, refined");
  EXPECT_LT(refined.worst_radial, 0.01);
  // Edges 2.5-4 cells across pushed outwards by the inner data cell's edge and by sampling along
  // the normal near sheared corners (before the bar fit and the grid-line sampling: +0.013 px).
  EXPECT_LT(std::abs(refined.small_cell_edges), 0.006);
}

// NOT YET MET (docs/arrangements.md, "avs calibrate"): with refined corners the radial bias is
// gone, the cluster-robust σ model the within-tag correlation and the focal-length bias of small
// tilted tags is fixed (fx 1.15, fy 1.12), but with the tags whose refinement fails dropped the
// normalised-error RMS is 1.25 (cy 1.49, p2 1.43, k1-k3 1.29-1.32, largest 3.77, p2 of seed 1000)
// over 20 seeds. BiasAndNoise (above) splits its corners' errors by re-rendering the same poses
// with other render keys: the part the view fixes (a bias of 0.033 px RMS per corner) moves the
// intrinsics mostly as noise would (its part that repeats across images: 0.11 of the 0.60 in z²
// by which this capture exceeds its sign-flipped self); the other three renders of the same
// poses give RMS 1.01, 1.01, 1.03 (largest 3.66, 2.61, 2.83), pooled 1.08, and independent
// Gaussian noise with a σ right by construction meets the goal in 5 of 8 draws. So this capture's
// excess is chiefly its own noise realisation. Disabled until it passes (better corners, not a
// larger σ, nor another seed); run it with --gtest_also_run_disabled_tests.
TEST(CalibrateRenderSlow, DISABLED_AprilTagCoverage) {
  Cover(AprilBoard(), TrueLens(true), 20, 16, false, "AprilTag 5x7, barrel lens, libapriltag");
  const Coverage c = Cover(AprilBoard(), TrueLens(true), 20, 16, true, "AprilTag 5x7, barrel lens, refined").second;
  EXPECT_LE(c.worst_all, 3.0);
  EXPECT_GE(c.rms_all, 0.8);
  EXPECT_LE(c.rms_all, 1.25);
}

// The coverage test's procedure on 20 other seeds (2000-2019): a second draw of the same goal,
// not a replacement for it (choosing the seeds that pass would be no test).
TEST(CalibrateRenderSlow, DISABLED_AprilTagCoverageOtherSeeds) {
  const Coverage c = Cover(AprilBoard(), TrueLens(true), 20, 16, true, "AprilTag 5x7, barrel lens, refined, seeds 2000-2019",
                           RenderOptions{}, Flip::kNone, 2000).second;
  EXPECT_LE(c.worst_all, 3.0);
  EXPECT_GE(c.rms_all, 0.8);
  EXPECT_LE(c.rms_all, 1.25);
}

// The σ model on the detected errors themselves: the captures of DISABLED_AprilTagCoverage with
// each tag's error (then each image's) times a random sign meet the target (measured: RMS 0.99,
// largest 2.81; per image 0.98, 2.30), while the unflipped ones do not (1.25, 3.77): the
// cluster-robust σ cover errors of these sizes and within-tag structure; what they miss is an
// error that repeats across views (a bias of the corners, docs/arrangements.md).
TEST(CalibrateRenderSlow, AprilTagCoverageOfSignFlippedErrors) {
  for (Flip f : {Flip::kPerTag, Flip::kPerImage}) {
    const Coverage c = Cover(AprilBoard(), TrueLens(true), 20, 16, true,
                             f == Flip::kPerTag ? "refined, sign flipped per tag" : "refined, sign flipped per image", RenderOptions{}, f)
                           .second;
    EXPECT_LE(c.worst_all, 3.0);
    EXPECT_GE(c.rms_all, 0.8);
    EXPECT_LE(c.rms_all, 1.25);
  }
}

TEST(CalibrateRenderSlow, ChessboardCoverage) {
  const Coverage c = Cover(Chessboard(), TrueLens(true), 20, 16, false, "chessboard 7x10, barrel lens").first;
  EXPECT_LE(c.worst_all, 3.0);
  EXPECT_GE(c.rms_all, 0.8);
  EXPECT_LE(c.rms_all, 1.25);
}



}  // namespace
}  // namespace avs::calib
