#include "model/sweep.h"

#include <gtest/gtest.h>

#include "model/io/head_file.h"
#include "model/io/plan_file.h"
#include "model/units.h"

namespace avs {
namespace {

struct Study {
  io::HeadFile hf = io::LoadHeadFile("datasets/heads/triclops.yaml");
  io::PlanFile plans = io::LoadPlanFile("datasets/plans/triclops-table1.yaml", hf.head);
  SweepDomain Coarse() const {
    SweepDomain d = *hf.study;
    d.axes[0].step = DegToRad(4);
    d.axes[1].step = DegToRad(4);
    return d;
  }
};

TEST(SweepDomain, GridIncludesBothEndsAndCountsConfigurations) {
  SweepAxis a;
  a.lower = -1;
  a.upper = 1.05;
  a.step = 0.5;
  const std::vector<double> v = SweepDomain::AxisValues(a);
  ASSERT_EQ(v.size(), 6u);  // -1, -0.5, 0, 0.5, 1, 1.05
  EXPECT_DOUBLE_EQ(v.back(), 1.05);
  Study s;
  const SweepDomain& d = *s.hf.study;
  // tilt −65.3..27.5 step 0.5: 186 steps + the end = 187; vergence −44..44 step 0.5: 177.
  EXPECT_EQ(d.NumConfigurations(), 187u * 177u);
}

TEST(SweepDomain, PathMovesEveryAxisTogether) {
  Study s;
  SweepDomain d = *s.hf.study;
  d.kind = SweepDomain::Kind::kPath;
  d.path_steps = 11;
  Eigen::VectorXd axis, q;
  d.Configuration(0, &axis, &q);
  EXPECT_NEAR(axis[0], d.axes[0].lower, 1e-15);
  d.Configuration(10, &axis, &q);
  EXPECT_NEAR(axis[1], d.axes[1].upper, 1e-15);
  const int vl = s.hf.head.FindJoint("verge_left"), vr = s.hf.head.FindJoint("verge_right");
  EXPECT_NEAR(q[vl], -axis[1], 1e-15);  // the coupling of the study's vergence axis
  EXPECT_NEAR(q[vr], axis[1], 1e-15);
}

// The same bytes on 1 and 2 threads, Monte Carlo included.
TEST(Sweep, ResultsDoNotDependOnThreads) {
  Study s;
  const SweepDomain d = s.Coarse();
  SweepInput in;
  in.fixed_errors = s.plans.plans[0].ToleranceVector(s.hf.head);
  in.tolerances = in.fixed_errors;
  SweepOptions o;
  o.monte_carlo.samples = 20;
  o.monte_carlo.seed = 5;
  o.threads = 1;
  const SweepResult one = RunSweep(s.hf.head, d, in, o);
  o.threads = 2;
  const SweepResult two = RunSweep(s.hf.head, d, in, o);
  ASSERT_EQ(one.records.size(), two.records.size());
  for (size_t i = 0; i < one.records.size(); ++i) {
    EXPECT_EQ(one.records[i].fixed_error, two.records[i].fixed_error);
    EXPECT_EQ(one.records[i].worst, two.records[i].worst);
    EXPECT_EQ(one.records[i].mc_percentile, two.records[i].mc_percentile);
  }
  EXPECT_EQ(one.monte_carlo.max_rel, two.monte_carlo.max_rel);
}

// Mode relations that must hold at every configuration: |E_paper| ≤ worst ≤ Σ|g_k t_k|, and a
// Monte Carlo sample can never beat the exact worst case of the linear model.
TEST(Sweep, ModesAreOrdered) {
  Study s;
  const SweepDomain d = s.Coarse();
  SweepInput in;
  in.fixed_errors = s.plans.plans[3].ToleranceVector(s.hf.head);
  in.tolerances = in.fixed_errors;
  SweepOptions o;
  o.monte_carlo.samples = 50;
  const SweepResult r = RunSweep(s.hf.head, d, in, o);
  ASSERT_GT(r.valid, 50u);
  for (const ConfigurationRecord& rec : r.records) {
    if (rec.status != TriangulationStatus::kOk) continue;
    EXPECT_LE(rec.fixed_error.norm(), rec.worst * (1 + 1e-12));
    EXPECT_LE(rec.mc_max, rec.worst * (1 + 1e-12));
    EXPECT_LE(rec.rss, rec.worst * std::sqrt(static_cast<double>(in.tolerances.size())) + 1e-12);
  }
}

// First-order minus exact shrinks as O(tol²) over the whole TRICLOPS sweep: half the
// tolerances, a quarter of the largest difference.
TEST(Sweep, FirstOrderMinusExactIsSecondOrder) {
  Study s;
  const SweepDomain d = s.Coarse();
  auto largest_gap = [&](double scale) {
    SweepInput in;
    in.fixed_errors = scale * s.plans.plans[0].ToleranceVector(s.hf.head);
    SweepOptions o;
    o.worst = false;
    o.model = ErrorModel::kFirstOrder;
    const SweepResult lin = RunSweep(s.hf.head, d, in, o);
    o.model = ErrorModel::kExact;
    const SweepResult ex = RunSweep(s.hf.head, d, in, o);
    double gap = 0;
    for (size_t i = 0; i < lin.records.size(); ++i)
      if (lin.records[i].status == TriangulationStatus::kOk)
        gap = std::max(gap, (lin.records[i].fixed_error - ex.records[i].fixed_error).norm());
    return gap;
  };
  const double g1 = largest_gap(0.5), g2 = largest_gap(0.25);
  EXPECT_NEAR(g1 / g2, 4.0, 0.3);
}

// The real-head path (as-built feedback) equals the link-error path when the mounts are nominal.
TEST(Sweep, TrueHeadEqualsExactErrors) {
  Study s;
  const SweepDomain d = s.Coarse();
  const Eigen::VectorXd e = s.plans.plans[0].ToleranceVector(s.hf.head);
  const Head built = s.hf.head.WithErrors(e);
  SweepInput a, b;
  a.fixed_errors = e;
  b.true_head = &built;
  SweepOptions o;
  o.model = ErrorModel::kExact;
  o.worst = false;
  const SweepResult ra = RunSweep(s.hf.head, d, a, o), rb = RunSweep(s.hf.head, d, b, o);
  for (size_t i = 0; i < ra.records.size(); ++i)
    if (ra.records[i].status == TriangulationStatus::kOk) {
      EXPECT_LT((ra.records[i].fixed_error - rb.records[i].fixed_error).norm(), 1e-9);
    }
}

}  // namespace
}  // namespace avs
