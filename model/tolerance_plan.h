#pragma once
// A tolerance plan: for every link and each of dθ, dd, dr, dα a tolerance (the half-width of
// the allowed error), grouped into parts. A part is one designed piece: its tolerances apply to
// each link it lists (the two branches of a symmetric head share one part, Section 4 step 9),
// and its manufacturing cost is counted `quantity` times (the paper counts each design once).
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "model/cost_tolerance.h"
#include "model/head.h"

namespace avs {

struct Feature {
  double tolerance = 0;        // rad (dθ, dα) or mm (dd, dr); >= 0
  std::string cost_model;      // name of a CostModel; empty: no cost
  bool manufacturing = false;  // counts in the manufacturing cost
  // For optimisers (avs optimize): may the tolerance change? Tied features share one value.
  bool free = false;
  std::string tie;             // features with the same non-empty tie share one value
  // For optimisers: the loosest tolerance rough machining holds (rad or mm; no fine-machining
  // cost; the plan file's `rough:`). 0: none given (the optimiser's upper bound is then the cost
  // model's δb).
  double rough_tolerance = 0;
};

struct PlanPart {
  std::string name;
  std::vector<int> links;           // head link indices
  std::array<Feature, 4> features;  // dθ, dd, dr, dα (model/dh.h order)
  int quantity = 1;
};

struct TolerancePlan {
  std::string name;
  std::string description;
  std::vector<PlanPart> parts;
  std::vector<CostModel> cost_models;  // built-in Table 2 rows plus the file's own
  CostConversion conversion;

  // The tolerance of every link error, in a link-error vector (model/head.h order).
  Eigen::VectorXd ToleranceVector(const Head& head) const;
  const CostModel* FindCostModel(const std::string& name) const;
};

struct FeatureCostLine {
  int part = 0;
  int parameter = 0;        // dh index
  double length_mm = 0;     // the tolerance as a length (angles converted)
  FeatureCost cost;         // per piece, angular factor included
  double total = 0;         // cost × quantity
};

struct PlanCost {
  double total = 0;
  std::vector<FeatureCostLine> lines;  // manufacturing features only
  int rough_features = 0, too_tight = 0;  // counts: features at or above δb (rough machining), below δa
};

// Throws std::invalid_argument when a feature names a cost model the plan does not have.
PlanCost ComputePlanCost(const TolerancePlan& plan);

// The cost of one feature at tolerance t (rad or mm by parameter), per piece.
FeatureCost FeatureCostAt(const TolerancePlan& plan, const Feature& f, int parameter, double t,
                          double* length_mm = nullptr);

}  // namespace avs
