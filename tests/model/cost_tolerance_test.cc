#include "model/cost_tolerance.h"

#include <gtest/gtest.h>

#include <cmath>

#include "model/units.h"

namespace avs {
namespace {

// Table 2's rows typed in from the paper, and the averages worked by hand:
// A = (3.96 + 1.8 + 1.73 + 0.68)/4 = 2.0425, k = (−22.05 − 20.08 − 12.99 − 12.20)/4 = −16.83,
// δ0 = (0 − 0.025 − 0.025 + 0)/4 = −0.0125, g0 = (0.79 + 1.55 + 0.79 + 1.25)/4 = 1.095.
TEST(CostTolerance, AverageOfTable2) {
  const CostModel* avg = FindTable2CostModel("average");
  ASSERT_NE(avg, nullptr);
  EXPECT_NEAR(avg->A, 2.0425, 1e-12);
  EXPECT_NEAR(avg->k, -16.83, 1e-12);
  EXPECT_NEAR(avg->delta0, -0.0125, 1e-12);
  EXPECT_NEAR(avg->g0, 1.095, 1e-12);
  EXPECT_NEAR(avg->delta_a, 0.0038, 1e-12);
  EXPECT_NEAR(avg->delta_b, 0.203, 1e-12);
}

// Values worked by hand (a calculator, not avs), A·e^(k(δ − δ0)) + g0 with Table 2's rows:
//   average, 0.005 in = 0.127 mm:  2.0425·e^(−16.83·0.1395) + 1.095           = 1.2902234552
//   average, 0.8° = 0.0139626340 rad, costed as a length: δ − δ0 = 0.0264626340,
//            2.0425·e^(−16.83·0.0264626340) + 1.095                         = 2.4034044493
//   hole, 0.05 mm:  1.8·e^(−20.08·(0.05 + 0.025)) + 1.55 = 1.8·e^(−1.506) + 1.55 = 1.9492316975
// (Plan 1's total, 14.7 in the paper, is checked against Section 6.2 in triclops_test.cc.)
TEST(CostTolerance, ExponentialHandComputed) {
  const CostModel& avg = *FindTable2CostModel("average");
  EXPECT_NEAR(EvaluateCost(avg, 0.127).cost, 1.2902234552, 1e-9);
  EXPECT_NEAR(EvaluateCost(avg, DegToRad(0.8)).cost, 2.4034044493, 1e-9);
  const CostModel& hole = *FindTable2CostModel("hole");
  EXPECT_NEAR(EvaluateCost(hole, 0.05).cost, 1.9492316975, 1e-9);
}

TEST(CostTolerance, EconomicRangeIsFlagged) {
  const CostModel& avg = *FindTable2CostModel("average");
  EXPECT_EQ(EvaluateCost(avg, 0.1).region, CostRegion::kEconomic);
  EXPECT_EQ(EvaluateCost(avg, 0.203).region, CostRegion::kRough);  // at δb: rough machining
  EXPECT_EQ(EvaluateCost(avg, 1.27).cost, 0.0);
  EXPECT_EQ(EvaluateCost(avg, 0.001).region, CostRegion::kTooTight);
  EXPECT_GT(EvaluateCost(avg, 0.001).cost, EvaluateCost(avg, 0.0038).cost);
}

TEST(CostTolerance, ReciprocalModels) {
  CostModel r;
  r.kind = CostModel::Kind::kReciprocal;
  r.a = 0.5;
  r.b = 0.02;
  r.delta_a = 0.01;
  r.delta_b = 0.5;
  EXPECT_NEAR(EvaluateCost(r, 0.1).cost, 0.5 + 0.2, 1e-12);
  r.kind = CostModel::Kind::kReciprocalSquare;
  EXPECT_NEAR(EvaluateCost(r, 0.1).cost, 0.5 + 2.0, 1e-12);
}

TEST(CostTolerance, SlopeMatchesFiniteDifferences) {
  for (const CostModel& m : Table2CostModels()) {
    for (double d : {0.005, 0.05, 0.15}) {
      const double h = 1e-7;
      const double fd = (EvaluateCost(m, d + h).cost - EvaluateCost(m, d - h).cost) / (2 * h);
      EXPECT_NEAR(CostSlope(m, d), fd, 1e-6 * std::max(1.0, std::abs(fd))) << m.name;
    }
  }
}

}  // namespace
}  // namespace avs
