#include "calib/render.h"

#include <algorithm>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <opencv2/imgproc.hpp>

#include "calib/apriltag_adapter.h"
#include "calib/lens.h"
#include "model/random.h"

namespace avs::calib {

std::string ValidateRenderOptions(const RenderOptions& o) {
  if (o.supersample < 1 || o.supersample > 16) return "supersample must be 1 to 16";
  if (!(o.blur_sigma_px >= 0 && o.blur_sigma_px <= 20)) return "blur_sigma_px must be 0 to 20";
  if (!(o.noise_sigma >= 0 && o.noise_sigma <= 50)) return "noise_sigma must be 0 to 50";
  if (!(o.lighting >= 0 && o.lighting <= 0.8)) return "lighting must be 0 to 0.8";
  for (double g : {o.black, o.white, o.background})
    if (!(g >= 0 && g <= 255)) return "grey levels must be 0 to 255";
  if (!(o.white > o.black)) return "white must be above black";
  return "";
}

BoardTexture::BoardTexture(const Target& target, double margin_mm) : target_(target) {
  if (target.is_apriltag()) {
    const auto fam = FindTagFamily(target.family);
    if (!fam) throw std::invalid_argument("unknown tag family " + target.family);
    total_width_ = fam->total_width;
    cell_ = target.tag_size_mm / fam->width_at_border;
    quiet_ = cell_ * (fam->total_width - fam->width_at_border) / 2;
    margin_ = margin_mm >= 0 ? margin_mm : std::max(target.spacing_mm, 2 * cell_ + quiet_);
    for (int id : target.TagIds()) bitmaps_.push_back(TagBitmap(target.family, id));
    return;
  }
  const std::string why = ValidateTarget(target);
  if (!why.empty()) throw std::invalid_argument(why);
  margin_ = margin_mm >= 0 ? margin_mm : target.square_mm / 2;
  squares_.resize(static_cast<size_t>(target.rows) * target.cols);
  const double s = target.square_mm;
  for (const InkRect& r : TargetInk(target)) {
    const int row = std::clamp(static_cast<int>(std::floor((r.y0 + r.y1) / 2 / s)), 0, target.rows - 1);
    const int col = std::clamp(static_cast<int>(std::floor((r.x0 + r.x1) / 2 / s)), 0, target.cols - 1);
    squares_[static_cast<size_t>(row) * target.cols + col].push_back(r);
  }
}

double BoardTexture::At(double x, double y) const {
  if (!(x >= -margin_ && y >= -margin_ && x <= target_.width_mm() + margin_ && y <= target_.height_mm() + margin_))
    return -1;
  if (!target_.is_apriltag()) {
    const double s = target_.square_mm;
    const double fx = std::floor(x / s), fy = std::floor(y / s);
    if (fx < 0 || fy < 0 || fx >= target_.cols || fy >= target_.rows) return 1;
    for (const InkRect& r : squares_[static_cast<size_t>(fy) * target_.cols + static_cast<size_t>(fx)])
      if (x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1) return 0;
    return 1;
  }
  const double p = target_.pitch_mm(), s = target_.tag_size_mm;
  const int col = std::clamp(static_cast<int>(std::floor((x - s / 2) / p + 0.5)), 0, target_.cols - 1);
  const int row = std::clamp(static_cast<int>(std::floor((y - s / 2) / p + 0.5)), 0, target_.rows - 1);
  const double bx = col * p - quiet_, by = row * p - quiet_;
  const double fx = std::floor((x - bx) / cell_), fy = std::floor((y - by) / cell_);
  if (fx < 0 || fy < 0 || fx >= total_width_ || fy >= total_width_) return 1;
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
  return bitmaps_[row * target_.cols + col][iy * total_width_ + ix] ? 1.0 : 0.0;
}

cv::Mat RenderView(const BoardTexture& board, const CameraIntrinsics& k, const Eigen::Isometry3d& camera_from_target,
                   const RenderOptions& o, const RenderKey& key) {
  return RenderView(std::vector<const BoardTexture*>{&board}, k, std::vector<Eigen::Isometry3d>{camera_from_target}, o, key);
}

cv::Mat RenderView(const std::vector<const BoardTexture*>& boards, const CameraIntrinsics& k,
                   const std::vector<Eigen::Isometry3d>& camera_from_targets, const RenderOptions& o, const RenderKey& key) {
  if (boards.size() != camera_from_targets.size()) throw std::invalid_argument("RenderView: one pose per board");
  const int w = k.width, h = k.height, s = o.supersample;
  const size_t nb = boards.size();
  std::vector<Eigen::Matrix3d> rots(nb);
  std::vector<Eigen::Vector3d> origins(nb);
  for (size_t b = 0; b < nb; ++b) {
    const Eigen::Isometry3d target_from_camera = camera_from_targets[b].inverse();
    rots[b] = target_from_camera.linear();
    origins[b] = target_from_camera.translation();
  }
  const auto grey = [&](double reflectance) {
    return reflectance < 0 ? o.background : o.black + (o.white - o.black) * reflectance;
  };
  // Lighting: a random linear gradient plus a vignette, per frame and camera.
  const double gx = 2 * CounterUniform(key.seed, {kStreamLighting, key.frame, key.camera, 0}) - 1;
  const double gy = 2 * CounterUniform(key.seed, {kStreamLighting, key.frame, key.camera, 1}) - 1;
  cv::Mat radiance(h, w, CV_64FC1);
  for (int v = 0; v < h; ++v) {
    double* row = radiance.ptr<double>(v);
    for (int u = 0; u < w; ++u) {
      const uint64_t pixel = static_cast<uint64_t>(v) * w + u;
      // Inverse distortion at the pixel centre, and its local linear map for the sub-pixel
      // offsets (the map's curvature over half a pixel moves a sample by < 1e-4 px).
      Eigen::Vector2d n0;
      double sum = 0;
      if (!Undistort(k, Eigen::Vector2d(u, v), &n0)) {
        sum = o.background * s * s;
      } else {
        const Eigen::Matrix2d jinv = DistortJacobian(k, n0.x(), n0.y()).inverse();
        const uint64_t pixel_hash = CounterHash(key.seed, {kStreamJitter, key.frame, key.camera, pixel});
        for (int i = 0; i < s; ++i) {
          for (int j = 0; j < s; ++j) {
            const uint64_t hsh = MixBits64(pixel_hash ^ (static_cast<uint64_t>(i * s + j + 1) * 0xD1B54A32D192ED03ull));
            // Stratified jitter: one sample uniformly inside each of the s×s sub-cells of the
            // pixel [u-0.5, u+0.5] x [v-0.5, v+0.5].
            const double du = (i + ToUnit(hsh)) / s - 0.5, dv = (j + ToUnit(MixBits64(hsh))) / s - 0.5;
            const Eigen::Vector2d n = n0 + jinv * Eigen::Vector2d(du, dv);
            // The nearest board the ray meets (lambda: depth along the camera's z).
            double nearest = std::numeric_limits<double>::infinity(), reflectance = -1;
            for (size_t b = 0; b < nb; ++b) {
              const Eigen::Vector3d dir = rots[b] * Eigen::Vector3d(n.x(), n.y(), 1.0);
              const double lambda = -origins[b].z() / dir.z();
              if (!(lambda > 0) || !std::isfinite(lambda) || !(lambda < nearest)) continue;
              const double r = boards[b]->At(origins[b].x() + lambda * dir.x(), origins[b].y() + lambda * dir.y());
              if (r < 0) continue;
              nearest = lambda, reflectance = r;
            }
            sum += grey(reflectance);
          }
        }
      }
      const double un = (u - 0.5 * (w - 1)) / (0.5 * w), vn = (v - 0.5 * (h - 1)) / (0.5 * h);
      const double light = std::max(0.2, 1 + 0.5 * o.lighting * (gx * un + gy * vn) - 0.5 * o.lighting * (un * un + vn * vn) / 2);
      row[u] = light * sum / (s * s);
    }
  }
  if (o.blur_sigma_px > 0) cv::GaussianBlur(radiance, radiance, cv::Size(0, 0), o.blur_sigma_px, o.blur_sigma_px, cv::BORDER_REFLECT);
  cv::Mat out(h, w, CV_8UC1);
  for (int v = 0; v < h; ++v) {
    const double* in = radiance.ptr<double>(v);
    uint8_t* dst = out.ptr<uint8_t>(v);
    for (int u = 0; u < w; ++u) {
      const uint64_t pixel = static_cast<uint64_t>(v) * w + u;
      const double noise = o.noise_sigma > 0 ? o.noise_sigma * CounterGaussian(key.seed, {kStreamNoise, key.frame, key.camera, pixel}) : 0;
      dst[u] = static_cast<uint8_t>(std::clamp(std::lround(in[u] + noise), 0l, 255l));
    }
  }
  return out;
}

}  // namespace avs::calib
