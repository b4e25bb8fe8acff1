// Detection caches (calib/detection.h LoadDetections) against the TRICLOPS simulation dataset.
#include "calib/dataset.h"
#include "calib/detection.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace avs;
  static const calib::Dataset dataset = calib::LoadDataset(AVS_SOURCE_DIR "/datasets/triclops-sim");
  const std::string path = fuzz::WriteWorkFile("detections.yaml", data, size);
  fuzz::Load([&] { calib::LoadDetections(path, dataset); });
  return 0;
}
