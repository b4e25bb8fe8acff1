// avs export urdf NOMINAL.urdf --head AS_BUILT.yaml --base LINK --cameras ... --out calibrated.urdf:
// the robot description with the as-built head's joint origins and camera frames
// (urdf/urdf_head.h, docs/formats.md).
#include <iostream>
#include <stdexcept>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/support_joints.h"
#include "apps/support_urdf.h"
#include "calib/camera_files.h"
#include "model/kinematics.h"
#include "model/io/atomic_file.h"
#include "model/io/head_file.h"
#include "model/io/parse_number.h"

DEFINE_string(base, "", "URDF: the link that is the head's base frame (import urdf, export urdf)");
DEFINE_string(cameras, "",
              "URDF: the camera frames (links), comma-separated, e.g. left_camera_optical_frame,right_camera_optical_frame; "
              "a frame not ending in _optical_frame is read as a ROS body frame (x forward)");
DEFINE_string(camera_names, "", "URDF: the head's names for those cameras (default: the frame names less _optical_frame)");
DEFINE_double(focal_length_mm, 0, "URDF import: the cameras' focal length, mm (a URDF does not carry it)");
DEFINE_string(format, "opencv", "export cameras: opencv (FileStorage YAML), opencv-xml, ros (camera_info) or kalibr (camchain)");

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

// The identified intrinsics, and each camera's pose from the previous one at --joints (the
// as-built head's forward kinematics), in --format; one file per camera in --out (a folder), or
// one camchain.yaml for Kalibr.
int ExportCameras() {
  if (FLAGS_head.empty()) throw std::invalid_argument("--head (the as-built head file `avs identify` wrote) is required");
  if (FLAGS_out.empty()) throw std::invalid_argument("--out (the folder to write the camera files to) is required");
  const auto format = calib::ParseCameraFileFormat(FLAGS_format);
  if (!format) throw std::invalid_argument("--format: expected opencv, opencv-xml, ros or kalibr, got '" + FLAGS_format + "'");
  const io::HeadFile hf = io::LoadHeadFile(FLAGS_head);
  if (!hf.as_built || hf.as_built->intrinsics.empty())
    throw std::invalid_argument(FLAGS_head + ": no as_built.intrinsics: export cameras needs the head file `avs identify` "
                                "wrote (it records the intrinsics it used or estimated)");
  std::cerr << "avs export: " << hf.ModelDescription() << "\n";
  const Head head = hf.ModelForUse();
  const Eigen::VectorXd q = ParseJointsFlag(hf);
  KinematicsData data(head);
  ForwardKinematics(head, q, nullptr, &data);
  std::string config;
  for (int j = 0; j < head.num_joints(); ++j) {
    const bool ang = head.joints()[j].type == JointType::kRevolute;
    config += (j ? "," : "") + head.joints()[j].name + "=" +
              io::ExactNumber(q[j] / (ang ? hf.units.angle.radians : hf.units.length.millimetres));
  }
  std::vector<calib::CameraFileEntry> entries;
  for (int c = 0; c < head.num_cameras(); ++c) {
    const io::AsBuiltIntrinsics& k = hf.as_built->intrinsics[c];
    calib::CameraFileEntry e;
    e.name = head.cameras()[c].name;
    e.intrinsics = CameraIntrinsics::FromArray(k.values.data(), k.width, k.height);
    if (c > 0) e.this_from_previous = BaseFromCamera(head, data, c).inverse() * BaseFromCamera(head, data, c - 1);
    entries.push_back(e);
  }
  io::OutputSet outputs({FLAGS_head});
  std::vector<std::string> written;
  if (*format == calib::CameraFileFormat::kKalibr) {
    written.push_back(FLAGS_out + "/camchain.yaml");
    outputs.Stage(written.back(), calib::FormatCameraFile(*format, entries));
  } else {
    for (const calib::CameraFileEntry& e : entries) {
      calib::CameraFileEntry one = e;
      if (*format == calib::CameraFileFormat::kRosCameraInfo) one.this_from_previous.reset();  // ROS: poses via TF
      written.push_back(FLAGS_out + "/" + e.name + (*format == calib::CameraFileFormat::kOpenCvXml ? ".xml" : ".yaml"));
      outputs.Stage(written.back(), calib::FormatCameraFile(*format, {one}));
    }
  }
  outputs.Commit();
  for (const std::string& w : written) std::cout << "wrote " << w << "\n";
  std::cout << "camera poses at " << config << " (" << hf.units.angle.name << ", " << hf.units.length.name << ")\n";
  return kExitOk;
}

int Run() {
  const std::vector<std::string>& words = PositionalArguments();
  if (!words.empty() && words[0] == "urdf") return ExportUrdf(words);
  if (!words.empty() && words[0] == "cameras") return ExportCameras();
  throw std::invalid_argument("expected what to export: `avs export urdf ROBOT.urdf --head AS_BUILT.yaml ...` or "
                              "`avs export cameras --head AS_BUILT.yaml --joints ... --format opencv|ros|kalibr --out DIR`");
}

}  // namespace

AVS_COMMAND("export", "the as-built head for robots: a calibrated URDF, or camera files (OpenCV, ROS, Kalibr)",
            "avs export urdf robot.urdf --head as-built.yaml --base base_link --cameras "
            "left_camera_optical_frame,right_camera_optical_frame --out robot-calibrated.urdf",
            {"head", "base", "cameras", "camera_names", "focal_length_mm", "out", "joints", "format"}, Run, 2);

}  // namespace avs::app
