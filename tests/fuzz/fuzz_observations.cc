// Observation files (calib/identify_input.h), naming head.yaml beside them.
#include "calib/identify_input.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace avs;
  static const bool ready = [] {
    fuzz::CopyIntoWorkDir(AVS_SOURCE_DIR "/tests/fuzz/seeds/small/head.yaml", "head.yaml");
    return true;
  }();
  (void)ready;
  // An observations file has no 'format' key (that would make it a dataset manifest, fuzzed
  // by fuzz_dataset, and would start image detection here).
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (text.find("format") != std::string::npos) return 0;
  const std::string path = fuzz::WriteWorkFile("observations.yaml", data, size);
  fuzz::Load([&] { LoadCaptureForIdentification(path, calib::DetectOptions{}); });
  return 0;
}
