#pragma once
// One work and memory estimate before long work (issue 16). A typo (`--steps tilt=1e-5`, a 10^9
// point study, a 20000 px image) must not take a shared machine down: every command that decides
// on a large amount of work estimates it first, from the sizes alone (nothing is allocated), and
// refuses with the estimate and the limit unless the user passes --allow_large. The limits and
// how to raise them: docs/limits.md.
#include <cstddef>
#include <stdexcept>
#include <string>

#include "model/sweep_domain.h"

namespace avs {

// Refusal of work beyond the budget (a problem with the request, not a bug: exit status 2).
class BudgetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct BudgetLimits {
  double max_work = 2e9;          // elementary evaluations (one first-order error of one point ~ 1 µs)
  double max_memory_bytes = 4e9;  // held at once; at most a quarter of the machine's memory
};
// The defaults above, the memory limit lowered to a quarter of the physical memory when that is
// smaller.
BudgetLimits DefaultBudgetLimits();

struct WorkEstimate {
  std::string what;        // "avs design: the study", for messages
  double work = 0;         // elementary evaluations
  double memory_bytes = 0; // peak memory of what the work holds
  std::string detail;      // how the figures arise ("35 721 configurations x 1 point x 3 plans x 201")
};

// Throws BudgetError with the estimate and the limit when the estimate exceeds `limits`, unless
// allow_large. Non-finite estimates (a step of 1e-300) are always refused: no flag makes them
// possible.
void CheckBudget(const WorkEstimate& estimate, bool allow_large, const BudgetLimits& limits = DefaultBudgetLimits());

// The number of configurations of a study, as a double, without building any axis (the count
// SweepDomain::NumConfigurations would give; +inf when an axis is unbounded).
double StudyConfigurations(const SweepDomain& domain);

// A design sweep: configurations x image points x plans, each point costing 1 + the Monte Carlo
// samples + the worst-case search (~8 evaluations). Memory is what the sweep's columnar
// RecordTable holds (model/sweep.h: per configuration x point, its status and nominal point; per
// plan, its error columns, 3 more with Monte Carlo); design's --csv is streamed to its file and
// adds nothing. The constants are fitted to avs design's peak RSS (docs/limits.md;
// tests/apps/hostile_input_test.cc checks them against a measured run).
WorkEstimate EstimateSweep(const SweepDomain& domain, size_t plans, int mc_samples, const std::string& what);

// Rendering `frames` x `cameras` images of width x height px, supersampled s x s, and holding
// them encoded until the dataset is committed.
WorkEstimate EstimateRendering(long width, long height, long supersample, long frames, long cameras, long candidates,
                               const std::string& what);

// A design study triangulates one point from every camera (eq. 27-38): a head with fewer than 2
// cameras cannot be studied (it printed "0 evaluated" and exit 0). Throws
// std::invalid_argument, naming the file.
void RequireStereoHead(int num_cameras, const std::string& file, const std::string& command);

}  // namespace avs
