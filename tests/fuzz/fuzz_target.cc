// AprilTag target files (calib/target.h). A target that loads is written back and must read back.
#include <cstdlib>

#include "calib/target.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace avs;
  fuzz::Load([&] {
    const calib::Target t = calib::ParseTargetFile(std::string(reinterpret_cast<const char*>(data), size), "target.yaml");
    const calib::Target back = calib::ParseTargetFile(calib::FormatTargetFile(t), "written.yaml");
    if (back.rows != t.rows || back.cols != t.cols || back.first_id != t.first_id || back.tag_size_mm != t.tag_size_mm)
      std::abort();
  });
  return 0;
}
