#pragma once
// Shared by the libFuzzer targets (tests/fuzz/README.md). A loader may refuse an input only with
// avs's own errors (io::InputError, io::IoError); any other exception escapes and libFuzzer
// reports it, as it reports a crash, a sanitizer finding, a leak or a timeout.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "model/io/input_error.h"

namespace avs::fuzz {

// A private folder for the run (in /dev/shm when it exists: the file loaders read a path).
inline const std::string& WorkDir() {
  static const std::string dir = [] {
    const std::string base = std::filesystem::exists("/dev/shm") ? "/dev/shm" : "/tmp";
    const std::string d = base + "/avs-fuzz-" + std::to_string(::getpid());
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline std::string WriteWorkFile(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = WorkDir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

inline void CopyIntoWorkDir(const std::string& from, const std::string& name) {
  std::filesystem::copy_file(from, WorkDir() + "/" + name, std::filesystem::copy_options::overwrite_existing);
}

// Runs a loader; avs's own rejections are fine.
template <class F>
void Load(F&& f) {
  try {
    f();
  } catch (const io::InputError&) {
  } catch (const io::IoError&) {
  }
}

}  // namespace avs::fuzz
