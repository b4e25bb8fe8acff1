#pragma once
// Runs the avs executable from tests and captures its output and exit status.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "temp_dir.h"

namespace avs::testing {

struct CliResult {
  int status = -1;
  std::string output;  // stdout and stderr
};

// Runs a shell command line; output is stdout and stderr together.
inline CliResult RunCommand(const std::string& command) {
  CliResult r;
  // A memory budget (issue 16): a regression in resource bounds fails the test instead of taking
  // the machine down. Address-space limit 8 GiB; not under ASan, which reserves terabytes.
#if defined(__SANITIZE_ADDRESS__)
  const std::string cmd = command + " 2>&1";
#else
  const std::string cmd = "ulimit -v 8388608; " + command + " 2>&1";
#endif
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

inline CliResult RunAvs(const std::string& args) { return RunCommand(std::string(AVS_BINARY) + " " + args); }

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A new, empty, uniquely named folder (tests/temp_dir.h).
inline std::string TempDir(const std::string& name) { return UniqueTempDir("test-" + name); }

}  // namespace avs::testing
