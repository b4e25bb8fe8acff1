// Joint logs of `avs dataset import` (calib/dataset_import.h): every input is read as a CSV log
// and as a YAML log, against a two-joint head and a folder with one frame's images.
#include "calib/dataset_import.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace avs;
  static const bool ready = [] {
    // The two-joint head keeps the per-input cost (ImportDataset reads the head each time) small.
    fuzz::CopyIntoWorkDir(AVS_SOURCE_DIR "/tests/fuzz/seeds/small/tiny-head.yaml", "head.yaml");
    std::filesystem::create_directories(fuzz::WorkDir() + "/images");
    fuzz::CopyIntoWorkDir(AVS_SOURCE_DIR "/datasets/triclops-sim/images/f000-left.png", "images/f000-left.png");
    fuzz::CopyIntoWorkDir(AVS_SOURCE_DIR "/datasets/triclops-sim/images/f000-right.png", "images/f000-right.png");
    return true;
  }();
  (void)ready;
  for (const char* name : {"joints.csv", "joints.yaml"}) {
    calib::DatasetImportOptions o;
    o.images_dir = fuzz::WorkDir() + "/images";
    o.joints_path = fuzz::WriteWorkFile(name, data, size);
    o.head_path = fuzz::WorkDir() + "/head.yaml";
    o.target_path = fuzz::WorkDir() + "/target.yaml";
    o.manifest_path = fuzz::WorkDir() + "/manifest.yaml";
    o.max_time_offset = 0.5;
    fuzz::Load([&] { calib::ImportDataset(o); });
  }
  return 0;
}
