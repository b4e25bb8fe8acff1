#pragma once
// The flags `avs import urdf` and `avs export urdf` share (defined in cmd_export.cc): the same
// --base, --cameras and --camera_names must be given to both, so that the export finds the head
// the import made (urdf/urdf_head.h).
#include <gflags/gflags.h>

#include <sstream>
#include <string>
#include <vector>

#if AVS_HAVE_URDF
#include "urdf/urdf_head.h"
#endif

DECLARE_string(base);
DECLARE_string(cameras);
DECLARE_string(camera_names);
DECLARE_double(focal_length_mm);

namespace avs::app {

inline std::vector<std::string> SplitCommas(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

// For a build without the URDF layer (AVS_BUILD_URDF=OFF).
inline const char* kNoUrdf = "this avs was built without URDF support (AVS_BUILD_URDF=OFF: install liburdfdom-dev and rebuild)";

#if AVS_HAVE_URDF
inline urdfio::ImportOptions UrdfOptionsFromFlags() {
  urdfio::ImportOptions o;
  o.base = FLAGS_base;
  o.camera_frames = SplitCommas(FLAGS_cameras);
  o.camera_names = SplitCommas(FLAGS_camera_names);
  o.focal_length_mm = FLAGS_focal_length_mm;
  return o;
}
#endif

}  // namespace avs::app
