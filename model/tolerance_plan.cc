#include "model/tolerance_plan.h"

#include <stdexcept>

namespace avs {

Eigen::VectorXd TolerancePlan::ToleranceVector(const Head& head) const {
  Eigen::VectorXd t = Eigen::VectorXd::Zero(head.num_errors());
  for (const PlanPart& part : parts)
    for (int link : part.links)
      for (int p = 0; p < 4; ++p) t[4 * link + p] = part.features[p].tolerance;
  return t;
}

const CostModel* TolerancePlan::FindCostModel(const std::string& name) const {
  for (const CostModel& m : cost_models)
    if (m.name == name) return &m;
  return nullptr;
}

FeatureCost FeatureCostAt(const TolerancePlan& plan, const Feature& f, int parameter, double t,
                          double* length_mm) {
  const CostModel* model = plan.FindCostModel(f.cost_model);
  if (!model) throw std::invalid_argument("unknown cost model '" + f.cost_model + "'");
  const bool angular = DhIsAngular(parameter);
  const double length = angular ? t * plan.conversion.angle_reference_length_mm : t;
  if (length_mm) *length_mm = length;
  FeatureCost c = EvaluateCost(*model, length);
  if (angular) c.cost *= plan.conversion.angular_cost_factor;
  return c;
}

PlanCost ComputePlanCost(const TolerancePlan& plan) {
  PlanCost out;
  for (size_t i = 0; i < plan.parts.size(); ++i) {
    const PlanPart& part = plan.parts[i];
    for (int p = 0; p < 4; ++p) {
      const Feature& f = part.features[p];
      if (!f.manufacturing || f.cost_model.empty()) continue;
      FeatureCostLine line;
      line.part = static_cast<int>(i);
      line.parameter = p;
      line.cost = FeatureCostAt(plan, f, p, f.tolerance, &line.length_mm);
      line.total = line.cost.cost * part.quantity;
      out.total += line.total;
      if (line.cost.region == CostRegion::kRough) ++out.rough_features;
      if (line.cost.region == CostRegion::kTooTight) ++out.too_tight;
      out.lines.push_back(line);
    }
  }
  return out;
}

}  // namespace avs
