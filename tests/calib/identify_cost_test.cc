// The identification residual's three derivatives agree: analytic (M1..M4 chained with the
// projection), autodiff and numeric, on random heads, errors, mounts, target poses and per-frame
// joint-reading offsets (the errors-in-variables block: its analytic columns are the dθ / dd
// columns of the links each joint drives; the templated functor, which adds δq to the joint
// value inside the exact DH chain, is the oracle).
#include "calib/identify_cost.h"

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <random>

#include "model/kinematics.h"
#include "random_head.h"

namespace avs {
namespace {

double U(std::mt19937_64* rng, double s) { return std::uniform_real_distribution<double>(-s, s)(*rng); }

struct Case {
  Head head;
  CornerResidualData data;
  std::vector<std::vector<double>> blocks;
  Eigen::Isometry3d base_from_camera = Eigen::Isometry3d::Identity();  // at these parameters
  Eigen::Isometry3d target_correction = Eigen::Isometry3d::Identity();  // D(δ_t)
};

// A random residual whose corner lies in front of the camera, at the perturbed parameters.
Case RandomCase(std::mt19937_64* rng, bool stereo) {
  Head head = stereo ? testing::RandomStereoHead(rng) : testing::RandomHead(rng);
  const int camera = static_cast<int>(std::uniform_int_distribution<int>(0, head.num_cameras() - 1)(*rng));
  const Eigen::VectorXd q = testing::RandomJoints(head, rng);
  const Eigen::VectorXd errors = testing::RandomErrors(head, rng, 0.02, 0.5);
  Case c{head, {}, {}, {}, {}};
  const Head& h = c.head;
  const std::vector<int>& chain = h.chain(camera);
  for (int link : chain) c.blocks.push_back({errors[4 * link], errors[4 * link + 1], errors[4 * link + 2], errors[4 * link + 3]});
  std::vector<double> mount(6), target(6);
  for (int i = 0; i < 3; ++i) mount[i] = U(rng, 2), mount[3 + i] = U(rng, 0.05);
  for (int i = 0; i < 3; ++i) target[i] = U(rng, 50), target[3 + i] = U(rng, 0.3);
  c.blocks.push_back(mount);
  c.blocks.push_back(target);
  c.blocks.push_back({800 + U(rng, 50), 790 + U(rng, 50), 320 + U(rng, 10), 240 + U(rng, 10), U(rng, 0.2),
                      U(rng, 0.05), U(rng, 0.002), U(rng, 0.002), U(rng, 0.01)});
  std::vector<double> dq(h.num_joints());
  for (int j = 0; j < h.num_joints(); ++j) dq[j] = h.joints()[j].type == JointType::kRevolute ? U(rng, 0.01) : U(rng, 0.3);
  c.blocks.push_back(dq);
  // Camera pose at these parameters (true joints = readings + δq); a point ahead of it; back to
  // y = D(δ_t)⁻¹ · P.
  KinematicsData kin(h);
  const Eigen::VectorXd q_true = q + Eigen::Map<const Eigen::VectorXd>(dq.data(), h.num_joints());
  ForwardKinematics(h, q_true, &errors, &kin);
  const Eigen::Isometry3d base_from_camera =
      kin.base_from_link[h.cameras()[camera].link] * h.cameras()[camera].link_from_camera * PoseFromBlock(mount.data());
  const double depth = 300 + U(rng, 200);
  const Eigen::Vector3d pc(U(rng, 0.3) * depth, U(rng, 0.3) * depth, depth);
  const Eigen::Vector3d pb = base_from_camera * pc;
  c.data.head = &c.head;
  c.data.camera = camera;
  c.data.joints = q;
  c.data.start_base_point = PoseFromBlock(target.data()).inverse() * pb;
  c.base_from_camera = base_from_camera;
  c.target_correction = PoseFromBlock(target.data());
  c.data.pixel = Eigen::Vector2d(300 + U(rng, 5), 250 + U(rng, 5));
  return c;
}

struct Evaluated {
  Eigen::Vector2d residual;
  std::vector<Eigen::MatrixXd> jacobians;
};

Evaluated Evaluate(const ceres::CostFunction& cost, const std::vector<std::vector<double>>& blocks) {
  std::vector<const double*> params;
  for (const auto& b : blocks) params.push_back(b.data());
  Evaluated e;
  std::vector<std::vector<double>> storage;
  std::vector<double*> jac;
  for (const auto& b : blocks) storage.emplace_back(2 * b.size());
  for (auto& s : storage) jac.push_back(s.data());
  EXPECT_TRUE(cost.Evaluate(params.data(), e.residual.data(), jac.data()));
  for (size_t i = 0; i < blocks.size(); ++i) {
    Eigen::MatrixXd j(2, blocks[i].size());
    for (int r = 0; r < 2; ++r)
      for (size_t k = 0; k < blocks[i].size(); ++k) j(r, k) = storage[i][r * blocks[i].size() + k];
    e.jacobians.push_back(j);
  }
  return e;
}

// A corner evaluated in a view (EvaluateCornerInView), its blocks' Jacobians as Evaluate's.
Evaluated EvaluateInView(const CornerView& view, const CornerResidualData& data, const std::vector<std::vector<double>>& blocks) {
  Evaluated e;
  std::vector<std::vector<double>> storage;
  std::vector<double*> jac;
  for (const auto& b : blocks) storage.emplace_back(2 * b.size());
  for (auto& s : storage) jac.push_back(s.data());
  EXPECT_TRUE(EvaluateCornerInView(view, data, blocks[blocks.size() - 2].data(), e.residual.data(), jac.data()));
  for (size_t i = 0; i < blocks.size(); ++i)
    e.jacobians.push_back(Eigen::Map<const Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(storage[i].data(), 2, blocks[i].size()));
  return e;
}

double RelativeDifference(const Evaluated& a, const Evaluated& b) {
  double num = 0, den = 0;
  for (size_t i = 0; i < a.jacobians.size(); ++i) {
    num += (a.jacobians[i] - b.jacobians[i]).squaredNorm();
    den += b.jacobians[i].squaredNorm();
  }
  return std::sqrt(num / den);
}

TEST(IdentifyCost, AnalyticAutodiffNumericAgree) {
  std::mt19937_64 rng(11);
  double worst_auto = 0, worst_numeric = 0;
  for (int trial = 0; trial < 60; ++trial) {
    Case c = RandomCase(&rng, trial % 2 == 0);
    const auto analytic = MakeCornerCost(JacobianKind::kAnalytic, c.data);
    const auto autodiff = MakeCornerCost(JacobianKind::kAutodiff, c.data);
    const auto numeric = MakeCornerCost(JacobianKind::kNumeric, c.data);
    const Evaluated a = Evaluate(*analytic, c.blocks), d = Evaluate(*autodiff, c.blocks),
                    n = Evaluate(*numeric, c.blocks);
    EXPECT_NEAR((a.residual - d.residual).norm(), 0, 1e-9);
    EXPECT_NEAR((a.residual - n.residual).norm(), 0, 1e-9);
    // Per block, relative to the block's size (so a small block is not hidden by a big one).
    for (size_t i = 0; i < a.jacobians.size(); ++i) {
      const double scale = std::max(d.jacobians[i].norm(), 1e-6);
      const double ea = (a.jacobians[i] - d.jacobians[i]).norm() / scale;
      const double en = (n.jacobians[i] - d.jacobians[i]).norm() / scale;
      worst_auto = std::max(worst_auto, ea);
      worst_numeric = std::max(worst_numeric, en);
      EXPECT_LT(ea, 1e-8) << "trial " << trial << " block " << i;
      EXPECT_LT(en, 1e-6) << "trial " << trial << " block " << i;
    }
    EXPECT_LT(RelativeDifference(a, d), 1e-8);
    // Central differences (the --jacobian numeric path) are limited by their step; Ridders'
    // extrapolation in GradientCheckerPasses checks to 1e-8.
    EXPECT_LT(RelativeDifference(n, d), 1e-7);
  }
  std::printf("worst relative block difference: analytic-autodiff %.2e, numeric-autodiff %.2e\n",
              worst_auto, worst_numeric);
}

TEST(IdentifyCost, GradientCheckerPasses) {
  std::mt19937_64 rng(12);
  double worst = 0;
  for (int trial = 0; trial < 20; ++trial) {
    Case c = RandomCase(&rng, trial % 2 == 1);
    const auto analytic = MakeCornerCost(JacobianKind::kAnalytic, c.data);
    ceres::NumericDiffOptions nd;
    nd.ridders_relative_initial_step_size = 1e-3;
    ceres::GradientChecker checker(analytic.get(), static_cast<const std::vector<const ceres::Manifold*>*>(nullptr), nd);
    std::vector<const double*> params;
    for (const auto& b : c.blocks) params.push_back(b.data());
    ceres::GradientChecker::ProbeResults results;
    // 1e-5 relative: the k3 column of the intrinsics is ~1e-6 px beside entries of ~1e3 px, so
    // its Ridders estimate carries ~1e-12 px of absolute error; everything else agrees to ~1e-10.
    EXPECT_TRUE(checker.Probe(params.data(), 1e-5, &results)) << results.error_log;
    worst = std::max(worst, results.maximum_relative_error);
  }
  std::printf("GradientChecker (Ridders) worst relative error: %.2e\n", worst);
}

// A corner behind the camera, or on its centre plane, makes Evaluate return false (with and
// without Jacobians); the same corner mirrored in front evaluates.
TEST(IdentifyCost, PointBehindCameraFailsTheResidual) {
  std::mt19937_64 rng(13);
  for (int trial = 0; trial < 10; ++trial) {
    Case c = RandomCase(&rng, trial % 2 == 0);
    std::vector<const double*> params;
    for (const auto& b : c.blocks) params.push_back(b.data());
    std::vector<std::vector<double>> storage;
    std::vector<double*> jac;
    for (const auto& b : c.blocks) storage.emplace_back(2 * b.size()), jac.push_back(storage.back().data());
    for (const double z : {-400.0, 0.0, 400.0}) {
      const Eigen::Vector3d pc(30, -20, z);
      c.data.start_base_point = c.target_correction.inverse() * (c.base_from_camera * pc);
      const auto cost = MakeCornerCost(JacobianKind::kAnalytic, c.data);
      double r[2];
      EXPECT_EQ(cost->Evaluate(params.data(), r, nullptr), z > 0) << "trial " << trial << " z " << z;
      EXPECT_EQ(cost->Evaluate(params.data(), r, jac.data()), z > 0) << "trial " << trial << " z " << z;
    }
  }
}

TEST(IdentifyCost, RightJacobianMatchesFiniteDifferences) {
  std::mt19937_64 rng(14);
  for (int t = 0; t < 20; ++t) {
    const Eigen::Vector3d w(U(&rng, 1.5), U(&rng, 1.5), U(&rng, 1.5));
    const Eigen::Vector3d small = w * (t % 2 ? 1e-9 : 1.0);
    const Eigen::Matrix3d jr = SO3RightJacobian(small), r = AngleAxisToMatrix(small);
    for (int k = 0; k < 3; ++k) {
      const double h = 1e-6;
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(k) * h;
      const Eigen::Matrix3d d = r.transpose() * (AngleAxisToMatrix(small + e) - AngleAxisToMatrix(small - e)) / (2 * h);
      const Eigen::Vector3d omega(d(2, 1), d(0, 2), d(1, 0));
      EXPECT_LT((omega - jr.col(k)).norm(), 1e-8);
    }
  }
}

}  // namespace
}  // namespace avs

namespace avs {
namespace {

// The solve evaluates every corner of a view (frame, camera, target) in one CornerView computed
// from the first corner's data (EvaluateCornerInView). Other corners of the view (other target
// points, other pixels) evaluated in it must equal their own residual and derivative: the
// autodiff functor of each corner (an independent derivative) and central differences of the
// exact residual, on random heads, errors, mounts, target poses and joint offsets.
TEST(IdentifyCost, CornersOfAViewEvaluateInTheViewOfAnother) {
  std::mt19937_64 rng(23);
  double worst = 0;
  for (int trial = 0; trial < 20; ++trial) {
    Case c = RandomCase(&rng, trial % 2 == 0);
    std::vector<const double*> params;
    for (const auto& b : c.blocks) params.push_back(b.data());
    CornerView view(c.head);
    ComputeCornerView(c.data, params.data(), true, &view);
    for (int k = 0; k < 4; ++k) {
      CornerResidualData other = c.data;  // same frame, camera and target; another point and pixel
      other.start_base_point += Eigen::Vector3d(U(&rng, 30), U(&rng, 30), U(&rng, 30));
      other.pixel += Eigen::Vector2d(U(&rng, 20), U(&rng, 20));
      const auto autodiff = MakeCornerCost(JacobianKind::kAutodiff, other);
      const Evaluated v = EvaluateInView(view, other, c.blocks), d = Evaluate(*autodiff, c.blocks);
      EXPECT_NEAR((v.residual - d.residual).norm(), 0, 1e-9) << "trial " << trial;
      for (size_t i = 0; i < v.jacobians.size(); ++i) {
        const double e = (v.jacobians[i] - d.jacobians[i]).norm() / std::max(d.jacobians[i].norm(), 1e-6);
        worst = std::max(worst, e);
        EXPECT_LT(e, 1e-8) << "trial " << trial << " corner " << k << " block " << i;
      }
      // Central differences of the exact residual (EvaluateCornerAnalytic of `other`).
      for (size_t b = 0; b < c.blocks.size(); ++b)
        for (size_t p = 0; p < c.blocks[b].size(); ++p) {
          std::vector<std::vector<double>> plus = c.blocks, minus = c.blocks;
          const double h = 1e-6 * std::max(1.0, std::abs(c.blocks[b][p]));
          plus[b][p] += h, minus[b][p] -= h;
          std::vector<const double*> pp, pm;
          for (size_t q = 0; q < c.blocks.size(); ++q) pp.push_back(plus[q].data()), pm.push_back(minus[q].data());
          Eigen::Vector2d rp, rm;
          ASSERT_TRUE(EvaluateCornerAnalytic(other, pp.data(), rp.data(), nullptr));
          ASSERT_TRUE(EvaluateCornerAnalytic(other, pm.data(), rm.data(), nullptr));
          const Eigen::Vector2d fd = (rp - rm) / (2 * h);
          const double scale = std::max(1.0, v.jacobians[b].col(p).norm());
          EXPECT_LT((fd - v.jacobians[b].col(p)).norm() / scale, 1e-5) << "trial " << trial << " block " << b << " " << p;
        }
    }
  }
  std::printf("worst relative block difference, corner in another corner's view vs autodiff: %.2e\n", worst);
}

}  // namespace
}  // namespace avs
