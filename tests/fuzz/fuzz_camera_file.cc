// Camera calibration files (calib/camera_files.h LoadCameraFile): OpenCV FileStorage YAML and
// XML, ROS camera_info, Kalibr camchains. A file that loads is written again in a format that
// holds its cameras and must read back to the same intrinsics (the writers print 17 digits).
#include <cstdlib>

#include "calib/camera_files.h"
#include "fuzz_common.h"

namespace {

bool SameIntrinsics(const avs::CameraIntrinsics& a, const avs::CameraIntrinsics& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy && a.cx == b.cx && a.cy == b.cy &&
         a.k1 == b.k1 && a.k2 == b.k2 && a.p1 == b.p1 && a.p2 == b.p2 && a.k3 == b.k3;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace avs;
  // The format is recognised from the contents; the name only has to look like a camera file.
  const std::string path = fuzz::WriteWorkFile("camera.yaml", data, size);
  fuzz::Load([&] {
    const std::vector<calib::CameraFileEntry> cams = calib::LoadCameraFile(path);
    if (cams.size() != 1) return;  // a Kalibr chain: its writer refuses k3 != 0, tested in camera_files_test
    // An OpenCV file may leave the image size out; ROS camera_info requires one (fuzz finding).
    if (cams[0].intrinsics.width == 0 || cams[0].intrinsics.height == 0) return;
    const std::string text = calib::FormatCameraFile(calib::CameraFileFormat::kRosCameraInfo, cams);
    const std::string again = fuzz::WriteWorkFile("written.yaml", reinterpret_cast<const uint8_t*>(text.data()), text.size());
    std::vector<calib::CameraFileEntry> back;
    try {
      back = calib::LoadCameraFile(again);
    } catch (const io::InputError& e) {
      std::fprintf(stderr, "a written camera file does not read back: %s\n%s\n", e.what(), text.c_str());
      std::abort();
    }
    if (back.size() != 1) std::abort();
    CameraIntrinsics k = cams[0].intrinsics;
    if (!SameIntrinsics(k, back[0].intrinsics)) {
      std::fprintf(stderr, "a written camera file reads back different intrinsics:\n%s\n", text.c_str());
      std::abort();
    }
  });
  return 0;
}
