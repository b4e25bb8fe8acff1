// Dataset manifests (calib/dataset.h), beside the TRICLOPS simulation's head and target. A
// manifest that loads is written back (FormatManifest) and must read back.
#include <cstdlib>

#include "calib/dataset.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace avs;
  static const bool ready = [] {
    fuzz::CopyIntoWorkDir(AVS_SOURCE_DIR "/tests/fuzz/seeds/small/head.yaml", "head.yaml");
    fuzz::CopyIntoWorkDir(AVS_SOURCE_DIR "/tests/fuzz/seeds/small/target.yaml", "target.yaml");
    return true;
  }();
  (void)ready;
  const std::string path = fuzz::WriteWorkFile("manifest.yaml", data, size);
  fuzz::Load([&] {
    const calib::Dataset d = calib::LoadDataset(path);
    const std::string text = calib::FormatManifest(d, "head.yaml", "target.yaml", "# fuzz\n");
    const std::string again = fuzz::WorkDir() + "/written.yaml";
    {
      std::ofstream out(again, std::ios::trunc);
      out << text;
    }
    try {
      calib::LoadDataset(again);
    } catch (const io::InputError& e) {
      std::fprintf(stderr, "a written manifest does not read back: %s\n", e.what());
      std::abort();
    }
  });
  return 0;
}
