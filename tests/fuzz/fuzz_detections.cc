// Detection caches (calib/detection.h LoadDetections) against a small dataset: the manifest seed
// (two frames of triclops-sim) beside the small head and target copies.
#include "calib/dataset.h"
#include "calib/detection.h"
#include "fuzz_common.h"

namespace {

// Loaded once, before the first input (so its cost is not counted against the per-input
// timeout). The full triclops-sim manifest (664 KB of ground truth) took over 10 s under ASan on a
// busy machine and was reported as a timeout of the first, empty input.
const avs::calib::Dataset* g_dataset = nullptr;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  using namespace avs;
  const std::string dir = fuzz::WorkDir() + "/dataset";
  std::filesystem::create_directories(dir);
  fuzz::CopyIntoWorkDir(AVS_SOURCE_DIR "/tests/fuzz/seeds/small/head.yaml", "dataset/head.yaml");
  fuzz::CopyIntoWorkDir(AVS_SOURCE_DIR "/tests/fuzz/seeds/small/target.yaml", "dataset/target.yaml");
  fuzz::CopyIntoWorkDir(AVS_SOURCE_DIR "/tests/fuzz/seeds/small/manifest.yaml", "dataset/manifest.yaml");
  g_dataset = new calib::Dataset(calib::LoadDataset(dir));
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace avs;
  const std::string path = fuzz::WriteWorkFile("detections.yaml", data, size);
  fuzz::Load([&] { calib::LoadDetections(path, *g_dataset); });
  return 0;
}
