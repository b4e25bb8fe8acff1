// avs export urdf NOMINAL.urdf --head AS_BUILT.yaml --base LINK --cameras ... --out calibrated.urdf:
// the robot description with the as-built head's joint origins and camera frames
// (urdf/urdf_head.h, docs/formats.md).
#include <iostream>
#include <stdexcept>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/support_urdf.h"
#include "model/io/atomic_file.h"
#include "model/io/head_file.h"

DEFINE_string(base, "", "URDF: the link that is the head's base frame (import urdf, export urdf)");
DEFINE_string(cameras, "",
              "URDF: the camera frames (links), comma-separated, e.g. left_camera_optical_frame,right_camera_optical_frame; "
              "a frame not ending in _optical_frame is read as a ROS body frame (x forward)");
DEFINE_string(camera_names, "", "URDF: the head's names for those cameras (default: the frame names less _optical_frame)");
DEFINE_double(focal_length_mm, 0, "URDF import: the cameras' focal length, mm (a URDF does not carry it)");

namespace avs::app {
namespace {

int ExportUrdf(const std::vector<std::string>& words) {
#if !AVS_HAVE_URDF
  (void)words;
  throw std::invalid_argument(kNoUrdf);
#else
  if (words.size() < 2) throw std::invalid_argument("expected the nominal URDF: `avs export urdf ROBOT.urdf --head ...`");
  if (FLAGS_head.empty()) throw std::invalid_argument("--head (the as-built head file `avs identify` wrote) is required");
  if (FLAGS_out.empty()) throw std::invalid_argument("--out (the calibrated URDF to write) is required");
  const std::string& urdf_path = words[1];
  io::CheckOutputsAreNotInputs({FLAGS_out}, {urdf_path, FLAGS_head});
  const io::HeadFile hf = io::LoadHeadFile(FLAGS_head);
  std::cerr << "avs export: " << hf.ModelDescription() << "\n";
  urdfio::ImportOptions o = UrdfOptionsFromFlags();
  if (!(o.focal_length_mm > 0)) o.focal_length_mm = hf.head.cameras().empty() ? 1 : hf.head.cameras()[0].focal_length;
  io::WriteFileAtomically(FLAGS_out, urdfio::ExportUrdf(urdf_path, o, hf), {urdf_path, FLAGS_head});
  std::cout << "wrote " << FLAGS_out << " (" << urdf_path << " with the as-built joint origins and camera frames)\n";
  return kExitOk;
#endif
}

int Run() {
  const std::vector<std::string>& words = PositionalArguments();
  if (!words.empty() && words[0] == "urdf") return ExportUrdf(words);
  throw std::invalid_argument("expected what to export: `avs export urdf ROBOT.urdf --head AS_BUILT.yaml ...`");
}

}  // namespace

AVS_COMMAND("export", "the as-built head into the formats robots use: URDF with calibrated joint origins",
            "avs export urdf robot.urdf --head as-built.yaml --base base_link --cameras "
            "left_camera_optical_frame,right_camera_optical_frame --out robot-calibrated.urdf",
            {"head", "base", "cameras", "camera_names", "focal_length_mm", "out"}, Run, 2);

}  // namespace avs::app
