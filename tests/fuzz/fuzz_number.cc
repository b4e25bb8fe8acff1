// The strict number parser (model/io/parse_number.h): never crashes, accepts only finite numbers,
// and ExactNumber round-trips every value it accepts.
#include <cmath>
#include <cstdlib>

#include "fuzz_common.h"
#include "model/io/parse_number.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace avs;
  const std::string s(reinterpret_cast<const char*>(data), size);
  if (const auto v = io::ParseDouble(s)) {
    if (!std::isfinite(*v)) std::abort();
    const auto back = io::ParseDouble(io::ExactNumber(*v));
    if (!back || *back != *v) std::abort();
    for (char c : s)
      if (c == ' ' || c == 'x' || c == 'X' || c == 'n' || c == 'i') std::abort();
  }
  if (const auto i = io::ParseInteger(s)) {
    if (io::ParseInteger(std::to_string(*i)) != i) std::abort();
  }
  return 0;
}
