// avs import urdf ROBOT.urdf --base LINK --cameras LEFT,RIGHT --focal_length_mm F --out head.yaml:
// a head file from a robot description (urdf/urdf_head.h, docs/formats.md).
#include <iostream>
#include <stdexcept>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/support_urdf.h"
#include "model/io/atomic_file.h"

namespace avs::app {
namespace {

int Run() {
#if !AVS_HAVE_URDF
  throw std::invalid_argument(kNoUrdf);
#else
  const std::vector<std::string>& words = PositionalArguments();
  if (words.empty() || words[0] != "urdf")
    throw std::invalid_argument("expected what to import: `avs import urdf ROBOT.urdf --base LINK --cameras FRAME,...`");
  if (words.size() < 2) throw std::invalid_argument("expected the URDF file: `avs import urdf ROBOT.urdf ...`");
  if (FLAGS_out.empty()) throw std::invalid_argument("--out (the head file to write) is required");
  const std::string& path = words[1];
  const urdfio::ImportOptions o = UrdfOptionsFromFlags();
  io::CheckOutputsAreNotInputs({FLAGS_out}, {path});
  const urdfio::ImportedHead imported = urdfio::ImportUrdf(path, o);
  for (const std::string& n : imported.notes) std::cerr << "avs import: note: " << n << "\n";
  io::WriteFileAtomically(FLAGS_out, urdfio::FormatImportedHead(imported, path, o), {path});
  const Head& h = imported.head;
  int fixed = 0;
  for (const Link& l : h.links()) fixed += l.joint < 0;
  std::cout << "wrote " << FLAGS_out << ": " << h.num_joints() << " joints, " << h.num_links() << " DH links ("
            << fixed << " fixed), " << h.num_cameras() << " cameras, from " << path << "\n";
  return kExitOk;
#endif
}

}  // namespace

AVS_COMMAND("import", "a head file from a URDF: the joint chain from a base link to each camera frame as DH links",
            "avs import urdf robot.urdf --base base_link --cameras left_camera_optical_frame,right_camera_optical_frame "
            "--focal_length_mm 8 --out head.yaml",
            {"base", "cameras", "camera_names", "focal_length_mm", "out"}, Run, 2);

}  // namespace avs::app
