// avs dataset import --images DIR --joints LOG --head H --target T --out capture/manifest.yaml:
// a capture manifest from a real capture's images and joint log (calib/dataset_import.h).
#include <iostream>
#include <stdexcept>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/support_joints.h"
#include "apps/support_urdf.h"
#include "calib/dataset.h"
#include "calib/dataset_import.h"
#include "model/io/atomic_file.h"

DEFINE_string(images, "", "dataset import: the folder of images (camera name in each file's folder or name)");
DEFINE_string(intrinsics, "",
              "dataset import: camera=file,... calibration files (OpenCV, ROS camera_info, Kalibr camchain: file:cam1)");
DEFINE_double(max_time_offset, 0, "dataset import, pairing by time: the largest image-to-reading offset, in the log's time unit");

namespace avs::app {
namespace {

int Run() {
  const std::vector<std::string>& words = PositionalArguments();
  if (words.empty() || words[0] != "import")
    throw std::invalid_argument("expected `avs dataset import --images DIR --joints LOG --head H --target T --out manifest.yaml`");
  if (FLAGS_images.empty() || FLAGS_joints.empty() || FLAGS_head.empty() || FLAGS_target.empty() || FLAGS_out.empty())
    throw std::invalid_argument("--images, --joints (the joint log), --head, --target and --out (the manifest) are required");
  calib::DatasetImportOptions o;
  o.images_dir = FLAGS_images;
  o.joints_path = FLAGS_joints;
  o.head_path = FLAGS_head;
  o.target_path = FLAGS_target;
  o.manifest_path = FLAGS_out;
  o.max_time_offset = FLAGS_max_time_offset;
  for (const FlagItem& item : ParseKeyValueFlag("intrinsics", FLAGS_intrinsics, "camera=file"))
    o.intrinsics_files[item.key] = item.value;
  io::CheckOutputsAreNotInputs({FLAGS_out}, {FLAGS_joints, FLAGS_head, FLAGS_target});
  const calib::DatasetImportResult r = calib::ImportDataset(o);
  for (const std::string& p : r.problems) std::cerr << "avs dataset import: left out: " << p << "\n";
  io::WriteFileAtomically(FLAGS_out, r.manifest, {FLAGS_joints, FLAGS_head, FLAGS_target});
  calib::LoadDataset(FLAGS_out);  // what we wrote is a manifest avs reads
  std::cout << "wrote " << FLAGS_out << ": " << r.frames << " frames" << (r.problems.empty() ? "" : ", ")
            << (r.problems.empty() ? std::string() : std::to_string(r.problems.size()) + " files or readings left out (listed above)")
            << "\n";
  return kExitOk;
}

}  // namespace

AVS_COMMAND("dataset", "a capture manifest from a folder of images and a joint log (avs dataset import)",
            "avs dataset import --images capture/images --joints capture/joints.csv --head head.yaml --target target.yaml "
            "--intrinsics left=calib/left.yaml,right=calib/right.yaml --out capture/manifest.yaml",
            {"images", "joints", "head", "target", "intrinsics", "max_time_offset", "out"}, Run, 1);

}  // namespace avs::app
