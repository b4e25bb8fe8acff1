#pragma once
// Cost-tolerance models (paper Section 6.2, after Dong & Soom 1990): the relative cost of
// machining a feature to a tolerance δ, in a process's economic range [δa, δb].
//
//   exponential        g(δ) = A·e^(k·(δ − δ0)) + g0     eq. 40 in its working form: Table 2
//                                                      lists k < 0 (ERRATA), so g falls with δ
//   reciprocal         g(δ) = a + b/δ
//   reciprocal_square  g(δ) = a + b/δ²
//
// δ in mm. Outside the economic range the value is flagged: at or above δb the tolerance is
// reachable by rough machining (forging, casting) and costs nothing here; below δa it is not
// economically achievable (the formula is extrapolated, and flagged).
#include <string>
#include <vector>

namespace avs {

struct CostModel {
  enum class Kind { kExponential, kReciprocal, kReciprocalSquare };
  std::string name;
  Kind kind = Kind::kExponential;
  // exponential: A, k (1/mm), delta0 (mm), g0.   reciprocal(_square): a, b.
  double A = 0, k = 0, delta0 = 0, g0 = 0;
  double a = 0, b = 0;
  double delta_a = 0;  // mm, lower end of the economic range
  double delta_b = 0;  // mm, upper end: at or above, rough machining, no fine-machining cost
};

// Table 2 rows ("ext_rotational_surface", "hole", "plane", "location") and "average", the
// parameter-wise mean of the four (what the paper uses; ERRATA: averaging the curves instead does
// not reproduce the paper's figures).
const std::vector<CostModel>& Table2CostModels();
// nullptr when no built-in model has that name.
const CostModel* FindTable2CostModel(const std::string& name);

enum class CostRegion { kEconomic, kRough, kTooTight };
const char* CostRegionName(CostRegion r);  // "economic", "rough", "too-tight"

struct FeatureCost {
  double cost = 0;
  CostRegion region = CostRegion::kEconomic;
};

// g(δ) with the range rules above. delta_mm must be > 0.
FeatureCost EvaluateCost(const CostModel& model, double delta_mm);
// dg/dδ inside the economic range (0 in the rough region), for optimisers.
double CostSlope(const CostModel& model, double delta_mm);

// How angular tolerances are priced (Section 6.2): the angle (rad) times a reference length
// becomes a length tolerance, and its cost is multiplied by a factor (footnote 3: angles are
// harder to machine, control and measure).
struct CostConversion {
  double angle_reference_length_mm = 1.0;
  double angular_cost_factor = 1.5;
};

}  // namespace avs
