#pragma once
// Terminal helpers for commands: a progress bar on stderr (only on a terminal unless forced,
// and only for work longer than a second).
//
// One bar, one line: every redraw starts with "\r" and erases the rest of the line, and the bar
// erases itself when its work is done (Finish) or before a command prints a row (Clear), so
// tables on stdout never land on the end of a bar. Work done in several passes (a sweep, then a
// sensitivity ranking) is one bar with one phase per pass, each with its label
// ("plan 1: sweep", "plan 1: sensitivity"), instead of a bar that runs 0 -> 100 % twice under
// one label: Callback("sweep") starts a phase; a callback whose count falls back to zero
// without a new phase name is shown as the next numbered pass ("pass 2").
#include <chrono>
#include <stdexcept>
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
        start_(std::chrono::steady_clock::now()) {
    if (mode != "auto" && mode != "always" && mode != "never")  // an enumerated flag is validated
      throw std::runtime_error("--progress: expected auto, always or never, got '" + mode + "'");
  }
  ~ProgressBar() { Finish(); }
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  // A callback for one phase of the work; `phase` names it on the bar ("" for single-phase work).
  ProgressFn Callback(std::string phase = "") {
    const int id = ++phases_;
    return [this, id, phase = std::move(phase)](size_t done, size_t total) {
      if (id != current_phase_) StartPhase(id, phase);
      Update(done, total);
    };
  }
  void Update(size_t done, size_t total) {
    if (!enabled_ || total == 0) return;
    if (done < last_done_ && phase_name_.empty()) StartPhase(current_phase_, "pass " + std::to_string(++passes_));
    last_done_ = done;
    const double elapsed = Seconds();
    if (elapsed < 1.0 && done < total) return;  // short work shows nothing
    const double phase_elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - phase_start_).count();
    const double f = static_cast<double>(done) / total;
    const int width = 30, filled = static_cast<int>(f * width);
    const double eta = f > 0 ? phase_elapsed * (1 - f) / f : 0;
    const std::string label = phase_name_.empty() ? label_ : label_ + ": " + phase_name_;
    if (!shown_) std::fflush(stdout);  // what the command printed before comes before the bar
    std::fprintf(stderr, "\r%s [%s%s] %5.1f%% %zu/%zu  %.0fs left\033[K", label.c_str(),
                 std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), 100 * f, done, total,
                 eta);
    std::fflush(stderr);
    shown_ = true;
  }
  // Erases the bar's line (the next Update draws it again): call before printing to the terminal.
  void Clear() {
    if (!shown_) return;
    std::fflush(stdout);
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
    shown_ = false;
  }
  // The work is done: the bar disappears (the command's own output says what was done).
  void Finish() { Clear(); }
  double Seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  void StartPhase(int id, const std::string& name) {
    current_phase_ = id;
    phase_name_ = name.empty() && phases_ > 1 ? "pass " + std::to_string(id) : name;
    phase_start_ = std::chrono::steady_clock::now();
    last_done_ = 0;
  }

  std::string label_;
  bool enabled_;
  bool shown_ = false;
  int phases_ = 0, current_phase_ = 0, passes_ = 1;
  size_t last_done_ = 0;
  std::string phase_name_;
  std::chrono::steady_clock::time_point start_, phase_start_ = std::chrono::steady_clock::now();
};

}  // namespace avs::app
