#include "model/cost_tolerance.h"

#include <cmath>

namespace avs {

const std::vector<CostModel>& Table2CostModels() {
  static const std::vector<CostModel> models = [] {
    auto row = [](const char* name, double A, double k, double d0, double g0) {
      CostModel m;
      m.name = name;
      m.kind = CostModel::Kind::kExponential;
      m.A = A;
      m.k = k;
      m.delta0 = d0;
      m.g0 = g0;
      m.delta_a = 0.0038;
      m.delta_b = 0.203;
      return m;
    };
    std::vector<CostModel> v = {
        row("ext_rotational_surface", 3.96, -22.05, 0.0, 0.79),
        row("hole", 1.8, -20.08, -0.025, 1.55),
        row("plane", 1.73, -12.99, -0.025, 0.79),
        row("location", 0.68, -12.20, 0.0, 1.25),
    };
    CostModel avg = row("average", 0, 0, 0, 0);
    avg.delta_a = avg.delta_b = 0;
    for (const CostModel& m : v) {
      avg.A += m.A / 4;
      avg.k += m.k / 4;
      avg.delta0 += m.delta0 / 4;
      avg.g0 += m.g0 / 4;
      avg.delta_a += m.delta_a / 4;
      avg.delta_b += m.delta_b / 4;
    }
    v.push_back(avg);
    return v;
  }();
  return models;
}

const CostModel* FindTable2CostModel(const std::string& name) {
  for (const CostModel& m : Table2CostModels())
    if (m.name == name) return &m;
  return nullptr;
}

const char* CostRegionName(CostRegion r) {
  switch (r) {
    case CostRegion::kEconomic:
      return "economic";
    case CostRegion::kRough:
      return "rough";
    case CostRegion::kTooTight:
      return "too-tight";
  }
  return "?";
}

namespace {
double Formula(const CostModel& m, double d) {
  switch (m.kind) {
    case CostModel::Kind::kExponential:
      return m.A * std::exp(m.k * (d - m.delta0)) + m.g0;
    case CostModel::Kind::kReciprocal:
      return m.a + m.b / d;
    case CostModel::Kind::kReciprocalSquare:
      return m.a + m.b / (d * d);
  }
  return 0;
}
}  // namespace

FeatureCost EvaluateCost(const CostModel& m, double d) {
  FeatureCost out;
  if (d >= m.delta_b) {
    out.region = CostRegion::kRough;
    out.cost = 0;
    return out;
  }
  out.region = d < m.delta_a ? CostRegion::kTooTight : CostRegion::kEconomic;
  out.cost = Formula(m, d);
  return out;
}

double CostSlope(const CostModel& m, double d) {
  if (d >= m.delta_b) return 0;
  switch (m.kind) {
    case CostModel::Kind::kExponential:
      return m.A * m.k * std::exp(m.k * (d - m.delta0));
    case CostModel::Kind::kReciprocal:
      return -m.b / (d * d);
    case CostModel::Kind::kReciprocalSquare:
      return -2 * m.b / (d * d * d);
  }
  return 0;
}

}  // namespace avs
