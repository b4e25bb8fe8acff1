// Head files, with their study and as_built blocks (model/io/head_file.h). The as-built write /
// read round trip is fuzz_as_built's.
#include "fuzz_common.h"
#include "model/io/head_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace avs;
  fuzz::Load([&] {
    io::ParseHeadFile(io::YamlNode::LoadString(std::string(reinterpret_cast<const char*>(data), size), "head.yaml"));
  });
  return 0;
}
