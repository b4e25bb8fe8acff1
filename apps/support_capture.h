#pragma once
// Loading the capture of --dataset for the commands that identify or evaluate: tags detected
// (from the cache where images have not changed) with --threads and a progress bar, and the
// detection summary printed.
#include <iostream>
#include <memory>

#include "apps/flags.h"
#include "apps/terminal.h"
#include "calib/identify_input.h"

namespace avs::app {

inline std::unique_ptr<IdentificationInput> LoadDatasetCapture() {
  calib::DetectOptions detect;
  detect.threads = FLAGS_threads;
  ProgressBar bar("detecting", FLAGS_progress);
  detect.progress = bar.Callback();
  // The true corners of a synthetic dataset (most of its manifest) are not read: identify and
  // evaluate compare the truth by its link errors and mounts.
  auto input = LoadCaptureForIdentification(FLAGS_dataset, detect, calib::TrueCornerLoad::kSkip);
  bar.Finish();
  if (input->detection) std::cout << "detection: " << input->detection->BriefReport() << "\n";
  return input;
}

}  // namespace avs::app
