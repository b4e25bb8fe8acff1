#pragma once
// Shared by the libFuzzer targets (tests/fuzz/README.md). A loader may refuse an input only with
// avs's own errors (io::InputError, io::IoError); any other exception escapes and libFuzzer
// reports it, as it reports a crash, a sanitizer finding, a leak or a timeout.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "model/io/input_error.h"

// ASan settings for throughput (measured on fuzz_head: 290 -> 870 exec/s; tests/fuzz/README.md).
// yaml-cpp allocates a shared node per scalar, and under the default settings each allocation
// is filled (0xbe, up to 4 KB), records a 30-frame stack, and is held in a 256 MB quarantine,
// so fresh pages are faulted in all the time. An 8 MB quarantine still catches a use after free
// within one input (every input is far smaller); a finding is reproduced with full stacks by
// ASAN_OPTIONS=malloc_context_size=30. ASAN_OPTIONS in the environment overrides these.
extern "C" const char* __asan_default_options() {
  return "quarantine_size_mb=8:max_malloc_fill_size=0:malloc_context_size=2";
}

namespace avs::fuzz {

// A private folder for the run (in /dev/shm when it exists: the file loaders read a path).
inline const std::string& WorkDir() {
  static const std::string dir = [] {
    const std::string base = std::filesystem::exists("/dev/shm") ? "/dev/shm" : "/tmp";
    const std::string d = base + "/avs-fuzz-" + std::to_string(::getpid());
    std::filesystem::remove_all(d);  // a folder left by an earlier process with the same pid
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline std::string WriteWorkFile(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = WorkDir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) {  // a full /dev/shm would otherwise look like a loader's finding
    std::fprintf(stderr, "fuzz harness: cannot write %s\n", path.c_str());
    std::exit(2);
  }
  return path;
}

inline void CopyIntoWorkDir(const std::string& from, const std::string& name) {
  std::filesystem::copy_file(from, WorkDir() + "/" + name, std::filesystem::copy_options::overwrite_existing);
}

// Runs a loader; avs's own rejections are fine. AVS_FUZZ_PRINT=1 prints each rejection (to
// check that a seed loads, or to read the messages a corpus produces).
template <class F>
void Load(F&& f) {
  static const bool print = std::getenv("AVS_FUZZ_PRINT") != nullptr;
  try {
    f();
    if (print) std::fprintf(stderr, "accepted\n");
  } catch (const io::InputError& e) {
    if (print) std::fprintf(stderr, "refused: %s\n", e.what());
  } catch (const io::IoError& e) {
    if (print) std::fprintf(stderr, "refused (io): %s\n", e.what());
  }
}

}  // namespace avs::fuzz
