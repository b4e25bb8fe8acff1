// Simulation files (calib/simulate.h LoadSimulationConfig), beside the TRICLOPS head, target and
// plans (laid out as in datasets/).
#include "calib/simulate.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace avs;
  static const bool ready = [] {
    // The layout of datasets/, so the shipped simulation.yaml (../heads/...) is a valid seed.
    for (const char* d : {"heads", "targets", "plans", "sim"}) std::filesystem::create_directories(fuzz::WorkDir() + "/" + d);
    fuzz::CopyIntoWorkDir(AVS_SOURCE_DIR "/tests/fuzz/seeds/small/head.yaml", "heads/triclops.yaml");
    fuzz::CopyIntoWorkDir(AVS_SOURCE_DIR "/tests/fuzz/seeds/small/target.yaml", "targets/triclops-6x8.yaml");
    fuzz::CopyIntoWorkDir(AVS_SOURCE_DIR "/tests/fuzz/seeds/small/plan.yaml", "plans/triclops-table1.yaml");
    return true;
  }();
  (void)ready;
  const std::string path = fuzz::WriteWorkFile("sim/simulation.yaml", data, size);
  fuzz::Load([&] { calib::LoadSimulationConfig(path); });
  return 0;
}
