#pragma once
// A fresh, uniquely named temporary folder per call (mkdtemp), so tests running at the same time
// (ctest -j, two checkouts on one machine) never share or delete each other's files.
#include <stdlib.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace avs::testing {

// $TMPDIR (or /tmp)/avs-<name>-XXXXXX, created empty.
inline std::string UniqueTempDir(const std::string& name) {
  const char* tmp = std::getenv("TMPDIR");
  std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/avs-" + name + "-XXXXXX";
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  if (!mkdtemp(buf.data())) throw std::runtime_error("mkdtemp failed for " + pattern);
  return std::string(buf.data());
}

}  // namespace avs::testing
