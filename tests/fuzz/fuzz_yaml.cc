// The YAML layer's fast path for literal blocks (model/io/yaml_node.cc, BlankLiteralBlocks): every
// input must read exactly as yaml-cpp alone reads it, tree, text, keys, lines and error message
// (io::detail::CompareWithYamlCpp); a difference aborts with where it is.
#include <cstdio>
#include <cstdlib>

#include "fuzz_common.h"
#include "model/io/yaml_node.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string why = avs::io::detail::CompareWithYamlCpp(text);
  if (!why.empty()) {
    std::fprintf(stderr, "fast path and yaml-cpp differ: %s\n", why.c_str());
    std::abort();
  }
  return 0;
}
