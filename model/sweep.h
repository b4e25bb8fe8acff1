#pragma once
// Sweeps of the depth-estimation error E = P − P^N (eq. 39) over a joint domain (Section 4,
// steps 1-12), in several error modes at once:
//
//   fixed        E for one given signed error vector: the paper's mode (every tolerance applied
//                with a + sign), or a built head's identified errors.
//   worst        per configuration, the sign combination of the tolerances that maximises |E|.
//                First-order model: exact maximum of the linear model (model/worst_case.h), not a
//                bound. Exact / eq20 models: the first-order worst signs evaluated with that model
//                (a good estimate, not a certified bound).
//   rss          root-sum-square stack: sqrt(Σ_k |g_k|² t_k²), g_k = ∂P/∂e_k (first order).
//   monte_carlo  |E| for random errors (uniform in ±t, or normal with σ = t/3), seeded; per
//                configuration the mean, a percentile and the maximum over the samples.
//   covariance   for errors with a covariance Σ (an identified head): rms |E| = sqrt(tr(G Σ Gᵀ)).
//
// The relative error is |E| / |P^N| (P^N from the base-frame origin). Configurations whose
// triangulation is degenerate or whose point is behind a camera are counted and left out.
// Results are written per configuration, by index, so they do not depend on the thread count.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "model/depth_error.h"
#include "model/head.h"
#include "model/progress.h"
#include "model/sweep_domain.h"

namespace avs {

struct SweepInput {
  Eigen::VectorXd fixed_errors;  // signed link errors for the fixed mode (empty: skip)
  // Alternatively, for the fixed mode: the real head (e.g. as built, mounts included), whose
  // exact point P is compared with P^N of the nominal head. Same joints, links and cameras.
  const Head* true_head = nullptr;
  Eigen::VectorXd tolerances;    // half-widths for worst / rss / monte_carlo (empty: skip)
  // Covariance for the covariance mode (empty: skip): of the link errors, or of the link errors
  // followed by each camera's pose correction (6 per camera: translation mm, rotation rad,
  // right-multiplied in the camera frame), e.g. an identified head's mounts.
  Eigen::MatrixXd covariance;
};

struct MonteCarloOptions {
  enum class Distribution { kUniform, kNormal };
  Distribution distribution = Distribution::kUniform;
  int samples = 0;        // per configuration; 0: no Monte Carlo
  uint64_t seed = 1;
  double percentile = 95;  // reported per configuration, in percent
};

struct SweepOptions {
  ErrorModel model = ErrorModel::kFirstOrder;
  bool worst = true;
  MonteCarloOptions monte_carlo;
  int threads = 0;  // 0: all cores
  ProgressFn progress;
};

struct ConfigurationRecord {
  uint32_t configuration = 0;  // index into the domain
  uint32_t image_point = 0;    // index into domain.image_points
  TriangulationStatus status = TriangulationStatus::kOk;
  Eigen::Vector3d nominal_point = Eigen::Vector3d::Zero();  // P^N, mm
  Eigen::Vector3d fixed_error = Eigen::Vector3d::Zero();    // E of the fixed mode, mm
  double worst = 0;        // mm
  double rss = 0;          // mm
  double mc_mean = 0, mc_percentile = 0, mc_max = 0;  // mm
  double covariance_rms = 0;  // mm
  double Range() const { return nominal_point.norm(); }
};

// Statistics of one mode over the valid configurations.
struct ModeSummary {
  bool present = false;
  double max_abs = 0, max_rel = 0;         // mm, fraction
  size_t argmax_abs = 0, argmax_rel = 0;   // record indices
  double mean_abs = 0, mean_rel = 0;
  // Percentiles 50, 90, 95, 99 of the absolute (mm) and relative (fraction) errors.
  double p_abs[4] = {0, 0, 0, 0}, p_rel[4] = {0, 0, 0, 0};
};
inline constexpr double kSummaryPercentiles[4] = {50, 90, 95, 99};

struct SweepResult {
  ErrorModel model = ErrorModel::kFirstOrder;
  std::vector<ConfigurationRecord> records;  // configuration-major, then image point
  size_t valid = 0, behind = 0, degenerate = 0;
  ModeSummary fixed, worst, rss, monte_carlo, covariance;
};

// Runs the sweep. Throws std::invalid_argument for vectors of the wrong size.
SweepResult RunSweep(const Head& head, const SweepDomain& domain, const SweepInput& input,
                     const SweepOptions& options);

// Summary statistics of a per-record quantity (for callers with quantities of their own).
ModeSummary Summarise(const SweepResult& result, double (*value)(const ConfigurationRecord&));

}  // namespace avs
