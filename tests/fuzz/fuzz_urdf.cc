// URDF import (urdf/urdf_head.h ImportUrdf, urdfdom's parser underneath) with the options of the
// shipped example (datasets/urdf/stereo-head.urdf). A head that imports is formatted as a head
// file (what `avs import urdf` writes), which must load.
#include <cstdlib>

#include "fuzz_common.h"
#include "model/io/head_file.h"
#include "urdf/urdf_head.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace avs;
  const std::string path = fuzz::WriteWorkFile("head.urdf", data, size);
  urdfio::ImportOptions o;
  o.base = "base_link";
  o.camera_frames = {"left_camera_optical_frame", "right_camera_optical_frame"};
  o.focal_length_mm = 15;
  fuzz::Load([&] {
    const urdfio::ImportedHead imported = urdfio::ImportUrdf(path, o);
    const std::string text = urdfio::FormatImportedHead(imported, path, o);
    try {
      io::ParseHeadFile(io::YamlNode::LoadString(text, "imported.yaml"));
    } catch (const io::InputError& e) {
      std::fprintf(stderr, "an imported head does not load: %s\n%s\n", e.what(), text.c_str());
      std::abort();
    }
  });
  return 0;
}
