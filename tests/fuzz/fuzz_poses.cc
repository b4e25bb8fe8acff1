// Pose-measurement files (calib/pose_measurements.h) against TRICLOPS. The input is the YAML
// file; a line "--- rows.csv ---" splits off the rest as rows.csv beside it, so the CSV reader
// (frames_csv: rows.csv) is fuzzed too. What loads must also yield start poses or a clear error,
// hold only values the residual accepts, and be written (FormatPoseMeasurements) to a file that
// reads back to the same number of frames.
#include "calib/pose_measurements.h"
#include "fuzz_common.h"
#include "model/io/head_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace avs;
  static const io::HeadFile head = io::LoadHeadFile(AVS_SOURCE_DIR "/datasets/heads/triclops.yaml");
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string marker = "\n--- rows.csv ---\n";
  const size_t split = text.find(marker);
  const std::string yaml = text.substr(0, split);
  const std::string csv = split == std::string::npos ? "" : text.substr(split + marker.size());
  fuzz::WriteWorkFile("rows.csv", reinterpret_cast<const uint8_t*>(csv.data()), csv.size());
  const std::string path = fuzz::WriteWorkFile("poses.yaml", reinterpret_cast<const uint8_t*>(yaml.data()), yaml.size());
  fuzz::Load([&] {
    const PoseMeasurementSet set = LoadPoseMeasurements(path, head.head);
    const PoseStartPoses start = StartPoses(head.head, set);
    for (int i = 0; i < set.num_measurements(); ++i) {
      const PoseResidualData d = PoseResidualFor(head.head, set, start, i);
      if (!(d.sigma_position > 0 && d.sigma_angle > 0 && d.joints.allFinite() && d.device_from_tool.matrix().allFinite()))
        __builtin_trap();  // the loader let a value through that the residual refuses
    }
    const std::string again = FormatPoseMeasurements(set, head.head);
    const std::string path2 =
        fuzz::WriteWorkFile("again.yaml", reinterpret_cast<const uint8_t*>(again.data()), again.size());
    try {
      if (LoadPoseMeasurements(path2, head.head).num_measurements() != set.num_measurements()) __builtin_trap();
    } catch (const io::InputError& e) {
      std::fprintf(stderr, "written file refused: %s\n", e.what());
      __builtin_trap();  // what avs writes, avs must read
    }
  });
  return 0;
}
