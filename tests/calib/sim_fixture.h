#pragma once
// A small simulation (4 frames of 320x240 px, a 2x3 board) written into a temporary folder, for
// tests that need a dataset on disk but not the full shipped one.
#include <filesystem>
#include <fstream>
#include <string>

#include "temp_dir.h"

namespace avs::calib::testing_support {

// A new, empty, uniquely named folder (tests/temp_dir.h).
inline std::string MakeTempDir(const std::string& name) { return avs::testing::UniqueTempDir(name); }

// Writes small.yaml (simulation) and board.yaml (target) into dir; returns the config path.
inline std::string WriteSmallConfig(const std::string& dir, int frames = 4) {
  std::ofstream(dir + "/board.yaml") << "family: tag36h11\nrows: 2\ncols: 3\nunits: {length: mm}\ntag_size: 60\nspacing: 20\n";
  std::ofstream(dir + "/small.yaml")
      << "units: {length: mm, angle: deg}\n"
      << "head: " << AVS_SOURCE_DIR << "/datasets/heads/triclops.yaml\n"
      << "target: board.yaml\n"
      << "as_built: {plan_file: " << AVS_SOURCE_DIR << "/datasets/plans/triclops-table1.yaml, plan: \"1\", mount_rotation: 0.3, mount_translation: 0.5}\n"
      << "base_from_target: {rotation: {matrix: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]}, translation: [700, 110, 70]}\n"
      << "cameras:\n"
      << "  - {name: left, image_size: [320, 240], intrinsics: {fx: 450, fy: 451, cx: 160.5, cy: 119.5, k1: -0.15, k2: 0.05, p1: 0, p2: 0, k3: 0}}\n"
      << "  - {name: right, image_size: [320, 240], intrinsics: {fx: 452, fy: 450, cx: 159.5, cy: 120.5, k1: -0.12, k2: 0.04, p1: 0, p2: 0, k3: 0}}\n"
      << "frames: " << frames << "\n"
      << "selection: {candidates: 20000, min_tags: 5, min_tag_px: 20, max_tilt: 60}\n"
      << "encoder_noise_sigma: 0.01\n"
      << "render: {supersample: 2, blur_sigma_px: 0.7, noise_sigma: 0.4, lighting: 0.2}\n";
  return dir + "/small.yaml";
}

}  // namespace avs::calib::testing_support
