#include "model/budget.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace avs {

namespace {

std::string Figure(double v) {
  char buf[32];
  if (!std::isfinite(v)) return "unbounded";
  std::snprintf(buf, sizeof buf, v < 1e6 ? "%.0f" : "%.3g", v);
  return buf;
}

std::string Bytes(double b) {
  char buf[32];
  if (!std::isfinite(b)) return "unbounded";
  if (b >= 1e9) std::snprintf(buf, sizeof buf, "%.3g GB", b / 1e9);
  else if (b >= 1e6) std::snprintf(buf, sizeof buf, "%.3g MB", b / 1e6);
  else std::snprintf(buf, sizeof buf, "%.3g kB", b / 1e3);
  return buf;
}

}  // namespace

BudgetLimits DefaultBudgetLimits() {
  BudgetLimits l;
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && page > 0) l.max_memory_bytes = std::min(l.max_memory_bytes, 0.25 * double(pages) * double(page));
  return l;
}

void CheckBudget(const WorkEstimate& e, bool allow_large, const BudgetLimits& limits) {
  const bool finite = std::isfinite(e.work) && std::isfinite(e.memory_bytes);
  // Beyond 1e18 evaluations or bytes, no machine can do it and size_t counts would overflow.
  const bool possible = finite && e.work < 1e18 && e.memory_bytes < 1e18;
  const bool over = e.work > limits.max_work || e.memory_bytes > limits.max_memory_bytes;
  if (possible && (!over || allow_large)) return;
  std::string msg = e.what + " needs about " + Figure(e.work) + " evaluations and " + Bytes(e.memory_bytes) +
                    " of memory" + (e.detail.empty() ? "" : " (" + e.detail + ")") + "; the limits are " +
                    Figure(limits.max_work) + " evaluations and " + Bytes(limits.max_memory_bytes) + " (docs/limits.md). ";
  msg += possible ? "Make it smaller (coarser steps, fewer samples or points), or pass --allow_large to run it anyway."
                  : "That is beyond any machine: check the steps and sizes (--allow_large does not lift this).";
  throw BudgetError(msg);
}

double StudyConfigurations(const SweepDomain& d) {
  if (d.kind == SweepDomain::Kind::kPath) return std::max(1, d.path_steps);
  double n = 1;
  for (const SweepAxis& a : d.axes) {
    if (!(a.step > 0) || a.upper < a.lower) continue;  // one value
    // As SweepDomain::AxisValues: floor(range / step) + 1 values, plus the upper end.
    const double k = std::floor((a.upper - a.lower) / a.step + 1e-9) + 2;
    n *= std::isfinite(k) ? k : INFINITY;
  }
  return n;
}

WorkEstimate EstimateSweep(const SweepDomain& d, size_t plans, int mc_samples, const std::string& what) {
  const double configurations = StudyConfigurations(d);
  const double points = std::max<double>(1, d.NumPoints());
  const double n_plans = double(std::max<size_t>(1, plans));
  const double records = configurations * points * n_plans;
  const bool mc = mc_samples > 0;
  WorkEstimate e;
  e.what = what;
  e.work = records * (1.0 + std::max(0, mc_samples) + 8.0);
  // Bytes, fitted to the growth of avs design's peak RSS between two grid sizes (TRICLOPS, 6 plans,
  // 8 366 and 131 669 configurations; docs/limits.md): 227 per configuration x point without
  // Monte Carlo, 369 with it (with --csv too: it is streamed to its file). Shared by the plans:
  // the status and nominal point (25). Per plan: the rss, worst-case and fixed-error columns and
  // the summaries' sorted copies (34), the Monte Carlo mean, percentile and max (24).
  const double per_plan = 34.0 + (mc ? 24.0 : 0.0);
  e.memory_bytes = configurations * points * (25.0 + n_plans * per_plan);
  e.detail = Figure(configurations) + " configurations x " + Figure(points) + " study point(s) x " +
             Figure(std::max<size_t>(1, plans)) + " plan(s), " + std::to_string(std::max(0, mc_samples)) +
             " Monte Carlo samples each";
  return e;
}

WorkEstimate EstimateRendering(long width, long height, long supersample, long frames, long cameras, long candidates,
                               const std::string& what) {
  const double images = double(frames) * double(cameras);
  const double px = double(width) * double(height);
  const double ss = double(supersample) * double(supersample);
  WorkEstimate e;
  e.what = what;
  // Each image: px x ss samples rendered (a sample costs a quarter of an evaluation: ~0.25 µs);
  // each candidate pose: every tag corner projected (~200 evaluations). The shipped simulation
  // (90 images of 640x480, 4x4, 200000 candidates) is ~2e8.
  e.work = images * px * ss * 0.25 + double(candidates) * double(cameras) * 200.0;
  // Held at once: the encoded images (~1 byte per pixel for PNG at worst), plus one float
  // supersampled buffer and one 8-bit image per worker (2 workers assumed).
  e.memory_bytes = images * px * 1.0 + 2.0 * (px * ss * 4.0 + px);
  e.detail = Figure(images) + " images of " + std::to_string(width) + "x" + std::to_string(height) + " px, supersampled " +
             std::to_string(supersample) + "x" + std::to_string(supersample);
  return e;
}

void RequireStereoHead(int num_cameras, const std::string& file, const std::string& command) {
  if (num_cameras < 2)
    throw std::invalid_argument(file + ": avs " + command + " triangulates from at least 2 cameras; the head has " +
                                std::to_string(num_cameras));
}

}  // namespace avs
