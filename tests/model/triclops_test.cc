// The paper's TRICLOPS case study (Section 6) from the shipped files: the numbers checked here
// are the paper's own (Table 1 / Fig. 5 maxima, Section 6.2 costs), not outputs of this code.
#include <gtest/gtest.h>

#include "model/io/head_file.h"
#include "model/io/plan_file.h"
#include "model/sweep.h"
#include "model/tolerance_plan.h"
#include "model/worst_case.h"
#include "worst_case_reference.h"

namespace avs {
namespace {

struct Triclops : ::testing::Test {
  void SetUp() override {
    head_file = io::LoadHeadFile("datasets/heads/triclops.yaml");
    plans = io::LoadPlanFile("datasets/plans/triclops-table1.yaml", head_file.head);
    ASSERT_TRUE(head_file.study.has_value());
  }
  double MaxRelativePercent(const std::string& plan, ErrorModel model, SweepDomain domain) {
    const TolerancePlan* p = plans.Find(plan);
    EXPECT_NE(p, nullptr);
    SweepInput in;
    in.fixed_errors = p->ToleranceVector(head_file.head);
    SweepOptions o;
    o.model = model;
    o.worst = false;
    const SweepResult r = RunSweep(head_file.head, domain, in, o);
    EXPECT_GT(r.coverage.valid, 100u);
    return 100 * r.fixed.max_rel;
  }
  io::HeadFile head_file{"", Head("x", {}, {{"l", -1, -1, {}}}, {{"c", 0, Eigen::Isometry3d::Identity(), 1}}), {}, {}, {}};
  io::PlanFile plans;
};

// Section 6.2: relative costs 14.7, 14.9, 14.9, 14.5, 10.8, 10.8 (rounded to one decimal).
TEST_F(Triclops, RelativeCostsMatchThePaper) {
  const double expected[] = {14.7, 14.9, 14.9, 14.5, 10.8, 10.8};
  for (int i = 0; i < 6; ++i) {
    const PlanCost c = ComputePlanCost(plans.plans[i]);
    EXPECT_NEAR(c.total, expected[i], 0.05) << "plan " << plans.plans[i].name;
  }
  // Plans 5 and 6: their length tolerances are above δb (rough machining, flagged).
  EXPECT_EQ(ComputePlanCost(plans.plans[4]).rough_features, 3);
  EXPECT_EQ(ComputePlanCost(plans.plans[0]).rough_features, 0);
}

// Fig. 5 (a)-(c): maximum relative errors 6.5 %, 5.3 %, 5.8 %; the issue allows 0.3 points.
TEST_F(Triclops, MaximumRelativeErrorsMatchThePaper) {
  const SweepDomain& d = *head_file.study;
  const double expected[] = {6.5, 5.3, 5.8};
  for (ErrorModel m : {ErrorModel::kFirstOrder, ErrorModel::kEq20, ErrorModel::kExact}) {
    for (int i = 0; i < 3; ++i) {
      const double got = MaxRelativePercent(std::to_string(i + 1), m, d);
      EXPECT_NEAR(got, expected[i], 0.3) << "plan " << i + 1 << " " << ErrorModelName(m);
    }
  }
  // Plan 6 (lengths 0.5 in) is far beyond plan 1.
  EXPECT_GT(MaxRelativePercent("6", ErrorModel::kExact, d), 3 * 6.5);
}

// Pan does not change the relative error (the study holds it at 0): sweep pan too and compare.
TEST_F(Triclops, PanDoesNotChangeTheRelativeError) {
  SweepDomain d = *head_file.study;
  d.axes[0].step *= 8;
  d.axes[1].step *= 8;
  const double at_zero = MaxRelativePercent("1", ErrorModel::kExact, d);
  for (double pan : {-1.5, -0.4, 0.9, 1.6}) {
    SweepDomain moved = d;
    moved.base_joints[head_file.head.FindJoint("pan")] = pan;
    EXPECT_NEAR(MaxRelativePercent("1", ErrorModel::kExact, moved), at_zero, 1e-9) << pan;
  }
}


// The fast worst-sign search (model/worst_case.cc) against the pre-issue-15 search kept as a
// test-only reference, on the generators of every plan at every `stride`-th configuration of the
// paper's grid (TRICLOPS has many coplanar generators: three or more circles crossing, and a
// mirror symmetry: equal maxima at distinct sign patterns).
void ExpectWorstSearchMatchesReference(const Triclops& t, size_t stride) {
  const SweepDomain& d = *t.head_file.study;
  const Head& head = t.head_file.head;
  const auto grid = d.Grid();
  DepthErrorWorkspace ws(head);
  WorstSignsWorkspace wws;
  Eigen::VectorXd axis, q, s, s_ref;
  size_t compared = 0;
  double worst_rel = 0;
  for (size_t c = 0; c < d.NumConfigurations(); c += stride) {
    d.Configuration(c, grid, &axis, &q);
    Triangulation tri;
    if (NominalStudyPoint(head, d, 0, q, &ws, true, &tri) != PointStatus::kOk) continue;
    for (const TolerancePlan& plan : t.plans.plans) {
      const Eigen::Matrix3Xd g = ws.gradient * plan.ToleranceVector(head).asDiagonal();
      const double fast = MaxNormOverSigns(g, &s, &wws).norm;
      const double ref = testing::ReferenceMaxNormOverSigns(g, &s_ref).norm;
      ASSERT_NEAR(fast, ref, 1e-12 * ref) << "configuration " << c << " plan " << plan.name;
      // The same signs too (the exact and eq20 models evaluate them): E, not −E or a mirror vertex.
      ASSERT_EQ(s, s_ref) << "configuration " << c << " plan " << plan.name;
      worst_rel = std::max(worst_rel, std::abs(fast - ref) / ref);
      ++compared;
    }
  }
  EXPECT_GT(compared, d.NumConfigurations() / stride * 6 / 3);
  ::testing::Test::RecordProperty("max_relative_difference", std::to_string(worst_rel));
}

TEST_F(Triclops, FastWorstSignSearchMatchesTheReference) { ExpectWorstSearchMatchesReference(*this, 13); }
TEST_F(Triclops, FastWorstSignSearchMatchesTheReferenceEverywhereSlow) { ExpectWorstSearchMatchesReference(*this, 1); }

}  // namespace
}  // namespace avs
