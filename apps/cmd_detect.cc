// avs detect: every target (AprilTag grids, chessboards, ChArUco boards) in every image of a
// dataset (calib/detection.h).
#include <iostream>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/terminal.h"
#include "calib/detection.h"
#include "calib/overlay.h"
#include "model/io/atomic_file.h"

DEFINE_double(detect_decimate, 1.0,
              "libapriltag quad_decimate (1: full resolution; 2, the library default, misses tags near 20 px)");
DEFINE_bool(detect_cache, true, "reuse detections.yaml for unchanged images (false: detect every image again)");
DEFINE_string(overlay, "", "detect: also write each image with its detected corners and tag ids to this folder (PNG)");
DEFINE_int32(detect_max_problems, 20, "problems (skipped images, dropped tags) listed in full; the rest are counted");

namespace avs::app {
namespace {

int RunDetect() {
  if (FLAGS_dataset.empty()) {
    std::cerr << "avs detect: --dataset is required (a dataset folder or its manifest.yaml)\n";
    return kExitBadInput;
  }
  if (!(FLAGS_detect_decimate >= 1 && FLAGS_detect_decimate <= 8)) {
    std::cerr << "avs detect: --detect_decimate must be 1 to 8\n";
    return kExitBadInput;
  }
  const calib::Dataset dataset = calib::LoadDataset(FLAGS_dataset);
  calib::DetectOptions options;
  options.detector.quad_decimate = FLAGS_detect_decimate;
  options.threads = FLAGS_threads;
  options.read_cache = FLAGS_detect_cache;
  ProgressBar bar("detecting", FLAGS_progress);
  options.progress = bar.Callback();
  const calib::DatasetDetections r = calib::DetectDataset(dataset, options);
  bar.Finish();
  const calib::DetectionSummary& s = r.summary;
  int shown = 0;
  for (const std::string& p : s.problems) {
    if (shown++ < FLAGS_detect_max_problems) std::cerr << "avs detect: " << p << "\n";
  }
  if (shown > FLAGS_detect_max_problems)
    std::cerr << "avs detect: ... and " << shown - FLAGS_detect_max_problems << " more problems\n";
  std::cout << "avs detect: " << s.BriefReport() << "; " << r.cache_path << " (" << s.seconds << " s)\n";
  if (!FLAGS_overlay.empty()) {
    io::OutputSet outputs;
    const std::vector<std::string> staged = calib::StageDetectionOverlays(dataset, r, FLAGS_overlay, &outputs);
    outputs.Commit();
    std::cout << "avs detect: " << staged.size() << " overlays in " << FLAGS_overlay << "\n";
  }
  return s.images_ok > 0 ? kExitOk : kExitFailure;
}

AVS_COMMAND("detect",
            "detect the targets (AprilTag, chessboard, ChArUco) in a dataset's images (bad images and boards not found listed; exit 1 only if none was read)",
            "avs detect --dataset=datasets/triclops-sim --threads=2",
            {"dataset", "threads", "progress", "detect_decimate", "detect_cache", "detect_max_problems", "overlay"}, RunDetect);

}  // namespace
}  // namespace avs::app
