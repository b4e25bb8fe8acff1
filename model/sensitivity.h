#pragma once
// Which tolerances matter (the paper's "key factors", Section 6.1), from the first-order model
// with every tolerance at its + sign (the paper's mode). For each feature f of a plan (a part's
// dθ, dd, dr or dα, applied to every link of the part), with g_f = Σ_links ∂P/∂e · t_f:
//
//   share    its component along E at the configuration where the relative error peaks:
//            (g_f · Ê)/|P^N|. The shares add up to the maximum relative error exactly, so they
//            say how the peak is made up.
//   alone    max over the domain of |g_f| / |P^N|: the error it causes by itself.
//   without  max over the domain of |E − g_f| / |P^N|: the peak if this feature were perfect.
//
// Features are ranked by share. Only features with a non-zero tolerance are listed.
#include <memory>
#include <vector>

#include "model/head.h"
#include "model/progress.h"
#include "model/sweep.h"
#include "model/sweep_domain.h"
#include "model/tolerance_plan.h"

namespace avs {

struct FeatureSensitivity {
  int part = 0;
  int parameter = 0;         // model/dh.h index
  double tolerance = 0;      // rad or mm
  double share = 0;          // fraction of |P^N|
  double alone = 0;          // fraction
  double without = 0;        // fraction
};

struct SensitivityResult {
  double max_relative = 0;     // the peak of |E|/|P^N| (first order, + signs)
  size_t argmax_configuration = 0, argmax_point = 0;  // configuration, study point
  std::vector<FeatureSensitivity> ranking;  // by share, descending
};

SensitivityResult RankSensitivity(const Head& head, const SweepDomain& domain,
                                  const TolerancePlan& plan, int threads,
                                  const ProgressFn& progress = {});

// The ranking accumulated from gradients a caller computes anyway (StudyPlans: one pass of the
// domain for every plan's sweep and ranking). Add is called from worker `thread` for every
// evaluated record; Finish merges the threads (independently of their number) and forms the
// shares at the peak. RankSensitivity is this with a pass of its own.
class SensitivityRanking {
 public:
  SensitivityRanking(const TolerancePlan& plan, int threads);
  void Add(int thread, size_t index, const Eigen::Matrix3Xd& gradient, double range);
  SensitivityResult Finish(const Head& head, const SweepDomain& domain) const;

 private:
  struct alignas(64) Partial {  // one per thread, on cache lines of its own
    double peak = -1;
    size_t argmax = 0;
    double *alone = nullptr, *without = nullptr;  // per feature, in maxima_
    Eigen::Matrix3Xd generators;  // buffer
  };
  struct FreeAligned {
    void operator()(double* p) const;
  };
  const TolerancePlan* plan_;
  std::vector<int> part_, parameter_;
  std::vector<double> tolerance_;
  std::vector<Partial> partial_;
  // Every thread's alone and without maxima, each thread's on cache lines no other thread writes
  // (as separate vectors made on the calling thread, two threads' arrays shared the lines at
  // their ends).
  std::unique_ptr<double[], FreeAligned> maxima_;
};

// avs design's study: every plan's sweep (tolerances = fixed errors = the plan's, as
// RunSweep) and its ranking, with P^N and G computed once per configuration for all of them.
struct PlanStudy {
  SweepResult sweep;
  SensitivityResult sensitivity;
};
std::vector<PlanStudy> StudyPlans(const Head& head, const SweepDomain& domain,
                                  const std::vector<const TolerancePlan*>& plans, const SweepOptions& options);

}  // namespace avs
