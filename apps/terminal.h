#pragma once
// Terminal helpers for commands: a progress bar on stderr (only on a terminal unless forced,
// and only for work longer than a second), and the one-line summary every command ends with.
#include <chrono>
#include <cstdio>
#include <string>
#include <unistd.h>

#include "model/progress.h"

namespace avs::app {

class ProgressBar {
 public:
  // mode: "auto" (stderr is a terminal), "always", "never".
  ProgressBar(std::string label, const std::string& mode)
      : label_(std::move(label)),
        enabled_(mode == "always" || (mode == "auto" && isatty(STDERR_FILENO))),
        start_(std::chrono::steady_clock::now()) {}
  ~ProgressBar() { Finish(); }

  ProgressFn Callback() {
    return [this](size_t done, size_t total) { Update(done, total); };
  }
  void Update(size_t done, size_t total) {
    if (!enabled_ || total == 0) return;
    const double elapsed = Seconds();
    if (elapsed < 1.0 && done < total) return;  // short work shows nothing
    const double f = static_cast<double>(done) / total;
    const int width = 30, filled = static_cast<int>(f * width);
    const double eta = f > 0 ? elapsed * (1 - f) / f : 0;
    std::fprintf(stderr, "\r%s [%s%s] %5.1f%% %zu/%zu  %.0fs left ", label_.c_str(),
                 std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), 100 * f,
                 done, total, eta);
    shown_ = true;
  }
  void Finish() {
    if (shown_) std::fprintf(stderr, "\n");
    shown_ = false;
  }
  double Seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::string label_;
  bool enabled_;
  bool shown_ = false;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace avs::app
