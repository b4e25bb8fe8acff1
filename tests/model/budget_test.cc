// The work and memory estimate before long work (model/budget.h).
#include "model/budget.h"

#include <gtest/gtest.h>

#include <cmath>

namespace avs {
namespace {

SweepDomain TwoAxes(double step) {
  SweepDomain d;
  d.axes = {SweepAxis{}, SweepAxis{}};
  d.axes[0].name = "tilt", d.axes[0].lower = -1, d.axes[0].upper = 0.5, d.axes[0].step = step;
  d.axes[1].name = "vergence", d.axes[1].lower = -0.7, d.axes[1].upper = 0.7, d.axes[1].step = 0.01;
  d.image_points = {Eigen::Vector2d(0, 0)};
  return d;
}

TEST(Budget, CountMatchesTheGridWithoutBuildingIt) {
  for (double step : {0.01, 0.037, 0.5, 2.0}) {
    const SweepDomain d = TwoAxes(step);
    // StudyConfigurations may count the upper end once more than AxisValues keeps it.
    const double n = StudyConfigurations(d);
    EXPECT_GE(n, double(d.NumConfigurations()));
    EXPECT_LE(n, double(SweepDomain::AxisValues(d.axes[0]).size() + 1) * (SweepDomain::AxisValues(d.axes[1]).size() + 1));
  }
}

TEST(Budget, RefusesTooLargeAndNamesTheLimit) {
  const WorkEstimate e = EstimateSweep(TwoAxes(1e-7), 3, 200, "the study");
  try {
    CheckBudget(e, false);
    FAIL();
  } catch (const BudgetError& err) {
    EXPECT_NE(std::string(err.what()).find("--allow_large"), std::string::npos) << err.what();
    EXPECT_NE(std::string(err.what()).find("limits are"), std::string::npos) << err.what();
  }
  EXPECT_NO_THROW(CheckBudget(EstimateSweep(TwoAxes(0.01), 3, 200, "the study"), false));
}

TEST(Budget, TinyStepIsRefusedEvenWithAllowLarge) {
  EXPECT_THROW(CheckBudget(EstimateSweep(TwoAxes(1e-300), 1, 0, "the study"), true), BudgetError);
  // And the grid itself no longer reads before an empty axis (UBSan: offset 18446744073709551608).
  EXPECT_THROW(SweepDomain::AxisValues(TwoAxes(1e-300).axes[0]), std::invalid_argument);
}

TEST(Budget, RenderingOfHugeImagesIsRefused) {
  EXPECT_NO_THROW(CheckBudget(EstimateRendering(640, 480, 4, 45, 2, 200000, "rendering"), false));
  EXPECT_THROW(CheckBudget(EstimateRendering(20000, 20000, 4, 45, 2, 200000, "rendering"), false), BudgetError);
}

TEST(Budget, DesignNeedsTwoCameras) {
  EXPECT_THROW(RequireStereoHead(1, "one.yaml", "design"), std::invalid_argument);
  EXPECT_NO_THROW(RequireStereoHead(2, "two.yaml", "design"));
}

}  // namespace
}  // namespace avs
