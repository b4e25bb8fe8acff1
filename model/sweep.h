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
// The relative error is |E| / |P^N| (P^N from the base-frame origin). Study points (sweep_domain.h)
// that are degenerate, behind a camera, outside the field of view or outside the depth range are
// counted by reason and left out; CheckCoverage says when that leaves a study meaningless.
// Results are written per configuration, by index, so they do not depend on the thread count.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "model/depth_error.h"
#include "model/head.h"
#include "model/progress.h"
#include "model/sweep_domain.h"

namespace avs {

// How a study states its headline error, one name everywhere (design's and optimize's --mode, the
// optimiser's requirement): paper (every tolerance at + sign, the `fixed` mode below), worst
// (the worst signs per configuration), statistical (RSS / Monte Carlo).
enum class StudyMode { kPaper, kWorst, kStatistical };
const char* StudyModeName(StudyMode m);  // "paper", "worst", "statistical"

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
  uint32_t point = 0;          // index of the study point (SweepDomain::NumPoints)
  PointStatus status = PointStatus::kOk;
  Eigen::Vector3d nominal_point = Eigen::Vector3d::Zero();  // P^N, mm
  Eigen::Vector3d fixed_error = Eigen::Vector3d::Zero();    // E of the fixed mode, mm
  double worst = 0;        // mm
  double rss = 0;          // mm
  double mc_mean = 0, mc_percentile = 0, mc_max = 0;  // mm
  double covariance_rms = 0;  // mm
  double Range() const { return nominal_point.norm(); }
};

// A sweep's records, stored by column (issue 15): the plan-independent columns (status, P^N) once
// for all the inputs of one RunSweeps, and of the per-input columns only the modes that input
// computes. A record of 6 plans in paper mode costs 25 + 6 × 32 bytes instead of 6 × 112, and
// nothing is zeroed before the sweep (profiled: allocating and zeroing 6 × 112 bytes per
// configuration, with its page faults, was 45 % of `avs design --mode paper`). Read-only:
// `records[i]` and iteration give ConfigurationRecord values (absent modes read as 0, as before).
class RecordTable {
 public:
  size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  ConfigurationRecord operator[](size_t i) const {
    ConfigurationRecord r;
    r.configuration = static_cast<uint32_t>(i / n_points_);
    r.point = static_cast<uint32_t>(i % n_points_);
    r.status = status(i);
    r.nominal_point = point_[i];
    if (fixed_) r.fixed_error = fixed_[i];
    if (worst_) r.worst = worst_[i];
    if (rss_) r.rss = rss_[i];
    if (mc_mean_) r.mc_mean = mc_mean_[i], r.mc_percentile = mc_percentile_[i], r.mc_max = mc_max_[i];
    if (covariance_) r.covariance_rms = covariance_[i];
    return r;
  }
  PointStatus status(size_t i) const { return status_[i]; }
  double Range(size_t i) const { return point_[i].norm(); }
  // One column's value of record i (the column must be present: the input computed that mode),
  // the same number as operator[](i)'s field, without reading the other columns.
  const Eigen::Vector3d& fixed_error(size_t i) const { return fixed_[i]; }
  double worst(size_t i) const { return worst_[i]; }
  double rss(size_t i) const { return rss_[i]; }
  double mc_percentile(size_t i) const { return mc_percentile_[i]; }
  double covariance_rms(size_t i) const { return covariance_[i]; }

  class const_iterator {
   public:
    using value_type = ConfigurationRecord;
    using difference_type = std::ptrdiff_t;
    using reference = ConfigurationRecord;
    using pointer = void;
    using iterator_category = std::input_iterator_tag;
    const_iterator(const RecordTable* t, size_t i) : t_(t), i_(i) {}
    ConfigurationRecord operator*() const { return (*t_)[i_]; }
    const_iterator& operator++() { return ++i_, *this; }
    bool operator==(const const_iterator& o) const { return i_ == o.i_; }
    bool operator!=(const const_iterator& o) const { return i_ != o.i_; }

   private:
    const RecordTable* t_;
    size_t i_;
  };
  const_iterator begin() const { return {this, 0}; }
  const_iterator end() const { return {this, size_}; }

 private:
  friend class SweepWriter;
  // Columns point into one block (model/sweep.cc: mapped pre-faulted where the system allows),
  // written once, by index, by the sweep's workers, then shared read-only by copies of the table.
  // Absent columns are null.
  size_t size_ = 0, n_points_ = 1;
  std::shared_ptr<const void> storage_;
  const PointStatus* status_ = nullptr;        // the input's (a real head's rays may fail), or the shared one
  const Eigen::Vector3d* point_ = nullptr;     // P^N where the nominal point is evaluated, else 0 (shared)
  const Eigen::Vector3d* fixed_ = nullptr;
  const double *worst_ = nullptr, *rss_ = nullptr, *mc_mean_ = nullptr, *mc_percentile_ = nullptr,
               *mc_max_ = nullptr, *covariance_ = nullptr;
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

// How many study points were left out and why (per configuration × point).
struct Coverage {
  size_t total = 0, valid = 0, behind = 0, degenerate = 0, not_visible = 0, outside_depth = 0;
  void Count(PointStatus s);
  Coverage& operator+=(const Coverage& other);
};

struct SweepResult {
  ErrorModel model = ErrorModel::kFirstOrder;
  RecordTable records;  // configuration-major, then study point
  Coverage coverage;
  ModeSummary fixed, worst, rss, monte_carlo, covariance;
};

// A study that evaluates nothing is an error; one that leaves out a large share is a warning.
// Both name the reasons (counts of each) and, for an image-mode study on a head whose rays do
// not meet, the remedy (task-space points). `max_left_out` is the share above which to warn.
struct CoverageVerdict {
  bool error = false;    // nothing evaluated
  bool warning = false;  // more than max_left_out left out
  std::string message;   // empty when neither
};
CoverageVerdict CheckCoverage(const Coverage& coverage, const SweepDomain& domain, const Head& head,
                              double max_left_out = 0.25);

// The largest error against depth |P^N|: `bins` equal intervals between the smallest and the
// largest range of the evaluated points (empty bins have count 0).
struct DepthBin {
  double min_range = 0, max_range = 0;  // mm
  size_t count = 0;
  double max_abs = 0, max_rel = 0;      // mm, fraction of |P^N|
};
std::vector<DepthBin> DepthProfile(const SweepResult& result, double (*value)(const ConfigurationRecord&),
                                   int bins = 8);

// A summary's maximum in the study's metric (sweep_domain.h): a fraction of |P^N| (relative), mm
// (absolute) or a fraction of the working distance; and the record where it occurs.
double MetricMax(const ModeSummary& s, const SweepDomain& domain);
size_t MetricArgmax(const ModeSummary& s, const SweepDomain& domain);

// Runs the sweep. Throws std::invalid_argument for vectors of the wrong size or an empty study.
SweepResult RunSweep(const Head& head, const SweepDomain& domain, const SweepInput& input,
                     const SweepOptions& options);

// Called for every evaluated record (status kOk) with P^N and G (3 × num_errors), from worker
// `thread` (0 … threads−1); record index = configuration · NumPoints() + point.
using SweepVisitor = std::function<void(int thread, size_t index, const Triangulation& nominal,
                                        const Eigen::Matrix3Xd& gradient)>;

// Several inputs (e.g. the plans of a study) over one domain: P^N and G are computed once per
// configuration and shared by every input and the visitor (they do not depend on the errors).
// Each result is the one RunSweep gives for its input.
std::vector<SweepResult> RunSweeps(const Head& head, const SweepDomain& domain, const std::vector<SweepInput>& inputs,
                                   const SweepOptions& options, const SweepVisitor& visit = {});

// Summary statistics of a per-record quantity (for callers with quantities of their own).
ModeSummary Summarise(const SweepResult& result, double (*value)(const ConfigurationRecord&));

}  // namespace avs
