#pragma once
// Renders what a camera sees of a printed AprilTag target: supersampled area sampling through the
// true lens distortion (every sample's pixel position is inverse-mapped through the distortion to
// a ray, the ray cut with the board plane, the tag bitmap looked up), then optical blur, uneven
// lighting and sensor noise. Deterministic: all randomness comes from model/random.h keyed by
// (seed, frame, camera, pixel, sample), so threads cannot change a byte.
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "calib/camera_model.h"
#include "calib/target.h"

namespace avs::calib {

struct RenderOptions {
  int supersample = 4;          // s×s stratified, jittered samples per pixel (1..16)
  double blur_sigma_px = 0.7;   // optical blur, Gaussian σ in px (0: none)
  double noise_sigma = 0.3;     // sensor noise σ, grey levels (0..255 scale)
  double lighting = 0.25;       // amplitude of the lighting gradient and vignette (0: even light)
  double black = 25;            // grey level of the ink under full light
  double white = 230;           // grey level of the paper under full light
  double background = 90;       // grey level of what lies beyond the board
  double board_margin_mm = -1;  // paper beyond the outermost squares (< 0: max(spacing, 2 cells))
};
// "" when valid, else the reason.
std::string ValidateRenderOptions(const RenderOptions& o);

// Stream ids of the simulator's counter-based draws (model/random.h), so that draws for
// different purposes (here and in calib/simulate.cc) never share a key.
enum RandomStream : uint64_t {
  kStreamLinkErrors = 1,
  kStreamMounts = 2,
  kStreamCandidates = 3,
  kStreamEncoder = 4,
  kStreamJitter = 5,
  kStreamNoise = 6,
  kStreamLighting = 7,
  // calib/simulate.cc: the as-built mount offset of a target on a link, and the pose candidates
  // of a target moved by hand.
  kStreamTargetMounts = 101,
  kStreamMovingTargets = 102,
  kStreamPoseMeasurements = 103,  // calib/simulate.cc: the noise of simulated pose measurements
};

struct RenderKey {
  uint64_t seed = 1;
  uint64_t frame = 0;
  uint64_t camera = 0;
};

// The printed board's reflectance, built once per target, for every kind (calib/target.h). An
// AprilTag board is looked up in its tags' bitmaps; a chessboard or ChArUco board in its ink
// (TargetInk), bucketed by square.
class BoardTexture {
 public:
  // margin_mm: paper beyond the pattern (< 0: AprilTag max(spacing, 2 cells + quiet zone);
  // chessboard and ChArUco half a square).
  explicit BoardTexture(const Target& target, double margin_mm = -1);
  // Reflectance at a target-frame point (mm, z = 0): 0 ink, 1 paper, -1 beyond the board.
  double At(double x_mm, double y_mm) const;
  double margin_mm() const { return margin_; }

 private:
  Target target_;
  int total_width_ = 0;
  double cell_ = 0, quiet_ = 0, margin_ = 0;
  std::vector<std::vector<uint8_t>> bitmaps_;  // AprilTag: per tag, row-major, 255 white
  std::vector<std::vector<InkRect>> squares_;  // chessboard, ChArUco: the ink in each square, row-major
};

// An 8-bit grey image (intrinsics.width × intrinsics.height) of the board seen from
// camera_from_target (target frame → camera frame, mm).
cv::Mat RenderView(const BoardTexture& board, const CameraIntrinsics& intrinsics,
                   const Eigen::Isometry3d& camera_from_target, const RenderOptions& options,
                   const RenderKey& key);
// Several boards in one view: each sample sees the nearest board its ray meets (boards may hide
// one another). boards[i] is seen from camera_from_targets[i]. With one board, the same image as
// above, byte for byte.
cv::Mat RenderView(const std::vector<const BoardTexture*>& boards, const CameraIntrinsics& intrinsics,
                   const std::vector<Eigen::Isometry3d>& camera_from_targets, const RenderOptions& options,
                   const RenderKey& key);

}  // namespace avs::calib
