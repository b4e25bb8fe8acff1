// The identification's Levenberg-Marquardt solve (calib/identify.cc SchurSolves, exposed as
// SolveIdentifyProblem) against independent computations: its gradient against central
// differences of its cost, and the whole solve against Ceres 2.1 solving the same problem built
// here from the corner cost functions (DENSE_SCHUR, the frames' joint offsets eliminated, the same
// tolerances): it claims Ceres' algorithm step for step, so the iteration count must be the same
// and the solution equal to rounding. On random camera heads (tests/model/random_head.h: skew
// vergence axes, a prismatic slide with cameras on different links, a parallel rig), with
// outliers under the Huber loss, the Cauchy loss, and intrinsics estimated.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "calib/identify.h"
#include "calib/identify_cost.h"
#include "calib/random_capture.h"
#include "model/units.h"
#include "random_head.h"

namespace avs {
namespace {

struct Case {
  explicit Case(Head h) : head(std::move(h)) {}
  std::string name;
  Head head;
  testing::RandomCapture capture;
  IdentifyOptions options;
  NoiseModel noise;
};

// Each case owns its head (the capture points to it): held by pointer so that it stays put.
std::vector<std::unique_ptr<Case>> Cases() {
  std::vector<std::unique_ptr<Case>> cases;
  uint64_t seed = 31;
  for (testing::HeadFamily family : testing::kHeadFamilies) {
    for (int variant = 0; variant < 3; ++variant) {
      std::mt19937_64 rng(seed);
      auto owned = std::make_unique<Case>(testing::RandomCameraHead(family, &rng));
      Case& c = *owned;
      c.name = std::string(testing::HeadFamilyName(family)) + "/" + std::to_string(variant);
      testing::RandomCaptureOptions co;
      co.seed = seed++;
      co.frames = 12;
      co.outlier_fraction = variant == 0 ? 0.03 : 0.0;
      co.intrinsics_start_error = variant == 2 ? 0.01 : 0.0;
      c.capture = testing::MakeRandomCapture(c.head, testing::RandomErrors(c.head, &rng, DegToRad(0.3), 0.3), co);
      c.options.loss = variant == 1 ? LossKind::kCauchy : LossKind::kHuber;
      c.options.estimate_intrinsics = variant == 2;
      c.noise.pixel_sigma = co.pixel_noise;
      c.noise.joint_sigma = testing::EncoderSigma(c.head, co);
      cases.push_back(std::move(owned));
    }
  }
  return cases;
}

// The gauge IdentifyHead holds (one parameter per null direction at the start).
std::vector<int> Held(const Case& c) {
  IdentifyOptions o = c.options;
  o.compute_covariance = false;
  o.max_iterations = 1;
  return IdentifyHead(c.capture.data, o).before.resolved;
}

// r = w ⊙ δq: the joint-reading prior of one frame, as the identification whitens it.
class Prior : public ceres::CostFunction {
 public:
  explicit Prior(const Eigen::VectorXd& w) : w_(w) {
    set_num_residuals(static_cast<int>(w.size()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(w.size()));
  }
  bool Evaluate(double const* const* p, double* r, double** j) const override {
    const int n = static_cast<int>(w_.size());
    for (int k = 0; k < n; ++k) r[k] = w_[k] * p[0][k];
    if (j && j[0])
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) j[0][a * n + b] = a == b ? w_[a] : 0.0;
    return true;
  }

 private:
  Eigen::VectorXd w_;
};

// Ceres' solve of the problem the identification builds: each used corner's analytic cost
// (MakeCornerCost) on its blocks in x, the frame's δq and the held intrinsics, under
// ρ(s)/σ², plus the priors; the frames' δq in Schur group 0.
ceres::Solver::Summary CeresSolve(const IdentifyProblem& p, const Case& c, const std::vector<int>& held, Eigen::VectorXd* x,
                                  std::vector<Eigen::VectorXd>* dq) {
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  std::unique_ptr<ceres::LossFunction> robust;
  if (c.options.loss == LossKind::kHuber) robust = std::make_unique<ceres::HuberLoss>(c.options.loss_scale);
  if (c.options.loss == LossKind::kCauchy) robust = std::make_unique<ceres::CauchyLoss>(c.options.loss_scale);
  ceres::ScaledLoss loss(robust.get(), 1.0 / (c.noise.pixel_sigma * c.noise.pixel_sigma), ceres::DO_NOT_TAKE_OWNERSHIP);
  std::vector<std::array<double, kIntrinsicsSize>> fixed = p.fixed_intrinsics;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  std::map<double*, int> block_size;
  for (size_t i = 0; i < p.corners.size(); ++i) {
    if (!p.use[i]) continue;
    const int f = p.data->observations[i].frame;
    std::vector<double*> blocks;
    for (const BlockRef& r : CornerBlockRefs(p, static_cast<int>(i))) {
      switch (r.where) {
        case BlockRef::Where::kGlobal: blocks.push_back(x->data() + r.offset), block_size[blocks.back()] = r.size; break;
        case BlockRef::Where::kLocal: blocks.push_back((*dq)[f].data() + r.offset); break;
        case BlockRef::Where::kConstant: blocks.push_back(fixed[p.data->observations[i].camera].data()); break;
      }
    }
    problem.AddResidualBlock(MakeCornerCost(JacobianKind::kAnalytic, p.corners[i]).release(), &loss, blocks);
    if (!p.layout.intrinsics) problem.SetParameterBlockConstant(blocks[blocks.size() - 2]);
  }
  for (int f = 0; f < p.data->num_frames(); ++f) {
    if (!problem.HasParameterBlock((*dq)[f].data())) continue;
    problem.AddResidualBlock(new Prior(c.noise.joint_sigma.cwiseInverse()), nullptr, (*dq)[f].data());
    ordering->AddElementToGroup((*dq)[f].data(), 0);
  }
  for (const auto& [b, size] : block_size) ordering->AddElementToGroup(b, 1);
  std::vector<int> hold = held;
  hold.insert(hold.end(), p.reference.begin(), p.reference.end());
  std::map<double*, std::vector<int>> subset;
  for (int i : hold) {
    double* b = x->data() + p.layout.BlockStart(i);
    if (block_size.count(b)) subset[b].push_back(static_cast<int>(x->data() + i - b));
  }
  for (auto& [b, idx] : subset) {
    std::sort(idx.begin(), idx.end());
    idx.erase(std::unique(idx.begin(), idx.end()), idx.end());
    if (static_cast<int>(idx.size()) == block_size[b]) problem.SetParameterBlockConstant(b);
    else problem.SetManifold(b, new ceres::SubsetManifold(block_size[b], idx));
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.linear_solver_ordering = ordering;
  so.max_num_iterations = c.options.max_iterations;
  so.num_threads = 1;
  so.function_tolerance = so.gradient_tolerance = so.parameter_tolerance = 1e-12;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  return summary;
}

TEST(IdentifySolve, TakesCeresStepsToTheSameSolution) {
  for (const auto& owned : Cases()) {
    const Case& c = *owned;
    SCOPED_TRACE(c.name);
    const IdentifyProblem p = BuildIdentifyProblem(c.capture.data, c.options);
    const std::vector<int> held = Held(c);
    Eigen::VectorXd x_ours = p.start, x_ceres = p.start;
    std::vector<Eigen::VectorXd> dq_ours = p.ZeroLocal(), dq_ceres = p.ZeroLocal();
    IdentifyOptions o = c.options;
    o.num_threads = 2;
    const SolverSummary ours = SolveIdentifyProblem(p, o, held, c.noise, &x_ours, &dq_ours);
    const ceres::Solver::Summary ceres = CeresSolve(p, c, held, &x_ceres, &dq_ceres);
    ASSERT_TRUE(ours.converged) << ours.termination;
    ASSERT_EQ(ceres.termination_type, ceres::CONVERGENCE) << ceres.message;
    EXPECT_EQ(ours.iterations, static_cast<int>(ceres.iterations.size()) - 1) << ours.termination << " / " << ceres.message;
    EXPECT_NEAR(ours.initial_cost, ceres.initial_cost, 1e-12 * ceres.initial_cost);
    EXPECT_NEAR(ours.final_cost, ceres.final_cost, 1e-12 * ceres.final_cost);
    // Both stop within the tolerances of the same minimum: far below any digit avs prints.
    for (int i = 0; i < x_ours.size(); ++i)
      EXPECT_NEAR(x_ours[i], x_ceres[i], 1e-9 * std::max(1.0, std::abs(x_ceres[i]))) << p.layout.labels[i];
    for (size_t f = 0; f < dq_ours.size(); ++f)
      for (int j = 0; j < dq_ours[f].size(); ++j) EXPECT_NEAR(dq_ours[f][j], dq_ceres[f][j], 1e-9) << "frame " << f;
  }
}

TEST(IdentifySolve, GradientIsTheDerivativeOfTheCost) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01;
  for (const auto& owned : Cases()) {
    const Case& c = *owned;
    SCOPED_TRACE(c.name);
    const IdentifyProblem p = BuildIdentifyProblem(c.capture.data, c.options);
    const std::vector<int> held = Held(c);
    // Away from the start: link errors, mounts, target and joint offsets all nonzero.
    Eigen::VectorXd x = p.start;
    for (int i = 0; i < x.size(); ++i) x[i] += (p.layout.IsLinkError(i) ? 1e-3 : 1e-2) * n01(rng);
    std::vector<Eigen::VectorXd> dq = p.ZeroLocal();
    for (Eigen::VectorXd& v : dq)
      for (int j = 0; j < c.noise.joint_sigma.size(); ++j) v[j] = 2 * c.noise.joint_sigma[j] * n01(rng);
    Eigen::VectorXd gx;
    std::vector<Eigen::VectorXd> gdq;
    const double cost = IdentifySolveCost(p, c.options, held, c.noise, x, dq, &gx, &gdq);
    ASSERT_TRUE(std::isfinite(cost));
    std::vector<bool> is_held(x.size(), false);
    for (int i : held) is_held[i] = true;
    for (int i : p.reference) is_held[i] = true;
    auto check = [&](double g, double* value, const std::string& what) {
      const double h = 1e-6 * std::max(1.0, std::abs(*value)), v0 = *value;
      *value = v0 + h;
      const double cp = IdentifySolveCost(p, c.options, held, c.noise, x, dq);
      *value = v0 - h;
      const double cm = IdentifySolveCost(p, c.options, held, c.noise, x, dq);
      *value = v0;
      const double fd = (cp - cm) / (2 * h);
      EXPECT_NEAR(g, fd, 1e-5 * std::max({1.0, std::abs(fd), 1e-7 * cost})) << what;
    };
    for (int i = 0; i < x.size(); ++i) {
      if (is_held[i]) EXPECT_EQ(gx[i], 0.0) << p.layout.labels[i];
      else check(gx[i], &x[i], p.layout.labels[i]);
    }
    for (size_t f = 0; f < dq.size(); f += 3)
      for (int j = 0; j < dq[f].size(); ++j) check(gdq[f][j], &dq[f][j], "dq[" + std::to_string(f) + "]");
  }
}

}  // namespace
}  // namespace avs
