// The pose-measurement residual (calib/pose_cost.h) against an independent exact model: the
// test composes device_from_tool from ForwardKinematics with the full link-error vector and the
// true joints (reading + δq), corrects the start poses with its own D(δ) (Eigen's AngleAxis), and
// takes the rotation's log with Eigen's AngleAxis. Every block of the analytic Jacobian is checked
// against central differences of that model, on random heads (prismatic joints, skew axes, fixed
// links, trees), with the device on the base or on a link, the tool on every link or the base,
// either correction side; and the first-order prediction against the exact perturbed model.
#include "calib/pose_cost.h"

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "calib/identify.h"
#include "model/kinematics.h"
#include "model/units.h"
#include "pose_simulation.h"
#include "random_capture.h"
#include "random_head.h"

namespace avs {
namespace {

double U(std::mt19937_64* rng, double s) { return std::uniform_real_distribution<double>(-s, s)(*rng); }
int Pick(std::mt19937_64* rng, int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(*rng); }

// The test's own D(δ) and log.
Eigen::Isometry3d D(const std::vector<double>& b) {
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d w(b[3], b[4], b[5]);
  if (w.norm() > 0) d.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  d.translation() = Eigen::Vector3d(b[0], b[1], b[2]);
  return d;
}
Eigen::Vector3d Log(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}
Eigen::Isometry3d RandomPose(std::mt19937_64* rng, double length, double angle) {
  std::vector<double> b(6);
  for (int i = 0; i < 3; ++i) b[i] = U(rng, length), b[3 + i] = U(rng, angle);
  return D(b);
}

struct Case {
  Head head;
  PoseResidualData data;
  std::vector<int> links;                // block order
  std::vector<std::vector<double>> blocks;
};

// The exact model of the test: device_from_tool at the blocks.
Eigen::Isometry3d Model(const Case& c, const std::vector<std::vector<double>>& blocks) {
  const Head& h = c.head;
  const int n = static_cast<int>(c.links.size());
  Eigen::VectorXd errors = Eigen::VectorXd::Zero(h.num_errors());
  for (int j = 0; j < n; ++j)
    for (int k = 0; k < 4; ++k) errors[4 * c.links[j] + k] = blocks[j][k];
  const Eigen::VectorXd q = c.data.joints + Eigen::Map<const Eigen::VectorXd>(blocks[n + 2].data(), h.num_joints());
  KinematicsData kin(h);
  ForwardKinematics(h, q, &errors, &kin);
  const auto place = [&](int link, const Eigen::Isometry3d& p0, PoseCorrection side, const std::vector<double>& b) {
    const Eigen::Isometry3d parent = link < 0 ? Eigen::Isometry3d::Identity() : kin.base_from_link[link];
    return parent * (side == PoseCorrection::kRight ? p0 * D(b) : D(b) * p0);
  };
  const Eigen::Isometry3d base_from_device =
      place(c.data.device_link, c.data.parent_from_device, c.data.device_correction, blocks[n]);
  const Eigen::Isometry3d base_from_tool =
      place(c.data.tool_link, c.data.parent_from_tool, c.data.tool_correction, blocks[n + 1]);
  return base_from_device.inverse() * base_from_tool;
}

Vector6d ModelResidual(const Case& c, const std::vector<std::vector<double>>& blocks) {
  const Eigen::Isometry3d tp = Model(c, blocks), tm = c.data.device_from_tool;
  Vector6d r;
  r.head<3>() = tm.linear().transpose() * (tp.translation() - tm.translation()) / c.data.sigma_position;
  r.tail<3>() = Log(tm.linear().transpose() * tp.linear()) / c.data.sigma_angle;
  return r;
}

Head AnyRandomHead(std::mt19937_64* rng, int kind) {
  switch (kind % 4) {
    case 0: return testing::RandomHead(rng);
    case 1: return testing::RandomCameraHead(testing::HeadFamily::kSkewVergence, rng);  // fixed link
    case 2: return testing::RandomCameraHead(testing::HeadFamily::kSlide, rng);         // prismatic
    default: return testing::RandomHead(rng, {1, 3, 2, true});
  }
}

// device_link/tool_link: −2 picks at random (the base or a link).
Case RandomCase(std::mt19937_64* rng, int kind, int device_link, int tool_link, double residual_angle) {
  Case c{AnyRandomHead(rng, kind), {}, {}, {}};
  const Head& h = c.head;
  PoseResidualData& d = c.data;
  d.head = &c.head;
  d.device_link = device_link == -2 ? (Pick(rng, 0, 2) == 0 ? Pick(rng, 0, h.num_links() - 1) : -1) : device_link;
  d.tool_link = tool_link == -2 ? Pick(rng, -1, h.num_links() - 1) : tool_link;
  d.parent_from_device = RandomPose(rng, 2000, kPi);
  d.parent_from_tool = RandomPose(rng, 100, kPi);
  d.device_correction = Pick(rng, 0, 1) ? PoseCorrection::kRight : PoseCorrection::kLeft;
  d.tool_correction = Pick(rng, 0, 1) ? PoseCorrection::kRight : PoseCorrection::kLeft;
  d.joints = testing::RandomJoints(h, rng);
  d.sigma_position = 0.02 + std::abs(U(rng, 0.2));
  d.sigma_angle = 1e-4 + std::abs(U(rng, 1e-3));
  c.links = PoseCostLinks(h, d.device_link, d.tool_link);
  const Eigen::VectorXd errors = testing::RandomErrors(h, rng, 0.02, 0.5);
  for (int link : c.links)
    c.blocks.push_back({errors[4 * link], errors[4 * link + 1], errors[4 * link + 2], errors[4 * link + 3]});
  for (int b = 0; b < 2; ++b) {
    std::vector<double> pose(6);
    for (int i = 0; i < 3; ++i) pose[i] = U(rng, 20), pose[3 + i] = U(rng, 0.3);
    c.blocks.push_back(pose);
  }
  std::vector<double> dq(h.num_joints());
  for (int j = 0; j < h.num_joints(); ++j) dq[j] = h.joints()[j].type == JointType::kRevolute ? U(rng, 0.01) : U(rng, 0.3);
  c.blocks.push_back(dq);
  // The measurement: the model's pose moved by a random pose (the residual is not zero).
  d.device_from_tool = Model(c, c.blocks) * RandomPose(rng, 5, residual_angle);
  return c;
}

struct Evaluated {
  Vector6d residual;
  std::vector<Eigen::MatrixXd> jacobians;
};

Evaluated EvaluateCost(const ceres::CostFunction& cost, const std::vector<std::vector<double>>& blocks) {
  std::vector<const double*> params;
  std::vector<std::vector<double>> storage;
  std::vector<double*> jac;
  for (const auto& b : blocks) params.push_back(b.data()), storage.emplace_back(6 * b.size());
  for (auto& s : storage) jac.push_back(s.data());
  Evaluated e;
  EXPECT_TRUE(cost.Evaluate(params.data(), e.residual.data(), jac.data()));
  for (size_t i = 0; i < blocks.size(); ++i)
    e.jacobians.push_back(Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        storage[i].data(), 6, blocks[i].size()));
  return e;
}

// Central differences of the test's model, per block, with a step of 1e-5 (mm or rad): the
// truncation error O(h²) is ~1e-10 relative; the rounding error, with a device metres away and
// σ_pos of 0.02 mm, is ~eps·2000 mm / (h·σ) ≈ 1e-6 absolute.
std::vector<Eigen::MatrixXd> ModelJacobians(const Case& c) {
  std::vector<Eigen::MatrixXd> out;
  for (size_t b = 0; b < c.blocks.size(); ++b) {
    Eigen::MatrixXd j(6, c.blocks[b].size());
    for (size_t k = 0; k < c.blocks[b].size(); ++k) {
      const double h = 1e-5;
      auto plus = c.blocks, minus = c.blocks;
      plus[b][k] += h, minus[b][k] -= h;
      j.col(k) = (ModelResidual(c, plus) - ModelResidual(c, minus)) / (2 * h);
    }
    out.push_back(j);
  }
  return out;
}

// |a_b − ref_b| relative to the reference block, with a floor for blocks that do not act (a link
// on both chains before they part moves device and tool together: exactly zero, differences of
// rounding size): 1e-3 of the whole Jacobian.
std::vector<double> BlockErrors(const std::vector<Eigen::MatrixXd>& a, const std::vector<Eigen::MatrixXd>& ref) {
  double total = 0;
  for (const Eigen::MatrixXd& j : ref) total += j.squaredNorm();
  std::vector<double> err;
  for (size_t b = 0; b < ref.size(); ++b)
    err.push_back((a[b] - ref[b]).norm() / std::max({ref[b].norm(), 1e-3 * std::sqrt(total), 1.0}));
  return err;
}

void ExpectBlocksMatchModel(const Case& c, const std::string& what, double* worst) {
  const auto cost = MakePoseCost(JacobianKind::kAnalytic, c.data);
  const Evaluated a = EvaluateCost(*cost, c.blocks);
  EXPECT_LT((a.residual - ModelResidual(c, c.blocks)).norm(), 1e-9 * std::max(1.0, a.residual.norm())) << what;
  const std::vector<Eigen::MatrixXd> fd = ModelJacobians(c);
  ASSERT_EQ(fd.size(), a.jacobians.size());
  const std::vector<double> errors = BlockErrors(a.jacobians, fd);
  for (size_t b = 0; b < fd.size(); ++b) {
    const double err = errors[b];
    *worst = std::max(*worst, err);
    EXPECT_LT(err, 1e-6) << what << " block " << b << "\nanalytic\n" << a.jacobians[b] << "\nfd\n" << fd[b];
  }
}

TEST(PoseCost, EveryBlockMatchesCentralDifferencesOnRandomHeads) {
  std::mt19937_64 rng(131);
  double worst = 0;
  for (int trial = 0; trial < 80; ++trial) {
    const Case c = RandomCase(&rng, trial, -2, -2, trial % 3 == 0 ? 1.0 : 0.01);
    ExpectBlocksMatchModel(c, "trial " + std::to_string(trial) + " device link " + std::to_string(c.data.device_link) +
                                  " tool link " + std::to_string(c.data.tool_link), &worst);
  }
  std::printf("worst relative block difference, analytic vs central differences: %.2e\n", worst);
}

// The tool on every link of a head (and on the base), the device on the base; then the device on
// a link with the tool on the same or another branch, so chains share links.
TEST(PoseCost, ToolOnEveryLinkAndDeviceOnALink) {
  std::mt19937_64 rng(132);
  double worst = 0;
  for (int kind = 0; kind < 4; ++kind) {
    const Head probe = AnyRandomHead(&rng, kind);
    for (int tool = -1; tool < probe.num_links(); ++tool) {
      std::mt19937_64 r2(1000 * kind + tool + 1);
      ExpectBlocksMatchModel(RandomCase(&r2, kind, -1, tool, 0.05), "kind " + std::to_string(kind) + " tool " +
                                                                        std::to_string(tool), &worst);
    }
    for (int device = 0; device < probe.num_links(); ++device) {
      std::mt19937_64 r2(5000 * kind + device);
      ExpectBlocksMatchModel(RandomCase(&r2, kind, device, -2, 0.05), "kind " + std::to_string(kind) + " device " +
                                                                          std::to_string(device), &worst);
    }
  }
  std::printf("worst relative block difference over tool/device links: %.2e\n", worst);
}

// The block order of OWNERS.md: device chain first, then the tool chain's other links.
TEST(PoseCost, BlockOrderIsDeviceChainThenTheToolsOtherLinks) {
  std::mt19937_64 rng(133);
  const Head h = testing::RandomHead(&rng, {2, 2, 2, true});  // s0 s1 | b0_0 b0_1 | b1_0 b1_1
  const int b0_1 = h.FindLink("b0_1"), b1_1 = h.FindLink("b1_1");
  const std::vector<int> expect = {h.FindLink("s0"), h.FindLink("s1"), h.FindLink("b0_0"), b0_1, h.FindLink("b1_0"), b1_1};
  EXPECT_EQ(PoseCostLinks(h, b0_1, b1_1), expect);
  EXPECT_EQ(PoseCostLinks(h, -1, b1_1), (std::vector<int>{expect[0], expect[1], expect[4], expect[5]}));
  EXPECT_EQ(PoseCostLinks(h, -1, -1), std::vector<int>{});
  EXPECT_EQ(PoseCostBlocks(h, b0_1, b1_1), 9);
}

// A hand-computed case: one revolute joint about the base z axis, a link of length r = 100 mm
// along its x axis, the tool at the link's origin, the device at the base frame. A dθ of the link
// moves the tool origin by r·dθ along the tool's y axis and turns it by dθ about its z axis: with
// the measurement equal to the prediction the whitened columns are r/σ_pos·e_y and 1/σ_ang·e_z.
TEST(PoseCost, HandComputedSingleJoint) {
  Joint j{"pan", JointType::kRevolute, -1, 1};
  Link l{"arm", -1, 0, DhParameters{0, 0, 100, 0}};
  Camera cam{"unused", 0, Eigen::Isometry3d::Identity(), 8};
  const Head h("one", {j}, {l}, {cam});
  PoseResidualData d;
  d.head = &h;
  d.device_link = -1;
  d.tool_link = 0;
  d.joints = Eigen::VectorXd::Constant(1, 0.3);
  d.sigma_position = 0.5;
  d.sigma_angle = 0.01;
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  tool.translation() = Eigen::Vector3d(100 * std::cos(0.3), 100 * std::sin(0.3), 0);
  d.device_from_tool = tool;
  std::vector<double> e(4, 0), dev(6, 0), tl(6, 0), dq(1, 0);
  const double* params[] = {e.data(), dev.data(), tl.data(), dq.data()};
  double r[6], j0[24], j1[36], j2[36], j3[6];
  double* jac[] = {j0, j1, j2, j3};
  EvaluatePoseAnalytic(d, params, r, jac);
  for (double v : r) EXPECT_NEAR(v, 0, 1e-12);
  const double expect_theta[6] = {0, 100 / 0.5, 0, 0, 0, 1 / 0.01};
  for (int row = 0; row < 6; ++row) {
    EXPECT_NEAR(j0[4 * row + kTheta], expect_theta[row], 1e-9) << row;
    EXPECT_NEAR(j3[row], expect_theta[row], 1e-9) << row;  // the joint offset: the same column
  }
  // dr moves the tool along its own x axis; dd along z; dα turns it about x.
  EXPECT_NEAR(j0[4 * 0 + kR], 1 / 0.5, 1e-12);
  EXPECT_NEAR(j0[4 * 2 + kD], 1 / 0.5, 1e-12);
  EXPECT_NEAR(j0[4 * 3 + kAlpha], 1 / 0.01, 1e-12);
  // The device moving by +1 mm along its x axis moves the tool by −1 mm in the device frame.
  EXPECT_NEAR(j1[6 * 0 + 0], -std::cos(0.3) / 0.5, 1e-12);
  EXPECT_NEAR(j1[6 * 1 + 0], std::sin(0.3) / 0.5, 1e-12);
}

// First order against the exact perturbed model: r(x + s·Δ) − r(x) − J·s·Δ shrinks as s², and is
// small beside the linear term, for errors of the size a built head has.
TEST(PoseCost, FirstOrderPredictionMatchesExactPerturbedKinematics) {
  std::mt19937_64 rng(134);
  double worst_ratio_dev = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const Case c = RandomCase(&rng, trial, -2, -2, 0.02);
    const auto cost = MakePoseCost(JacobianKind::kAnalytic, c.data);
    const Evaluated a = EvaluateCost(*cost, c.blocks);
    std::vector<std::vector<double>> step = c.blocks;
    for (size_t b = 0; b < step.size(); ++b)
      for (size_t k = 0; k < step[b].size(); ++k) {
        // Link errors of 0.5 mrad and 0.05 mm; pose blocks of 1 mm and 2 mrad; joint offsets 1 mrad.
        const bool pose = b == c.links.size() || b == c.links.size() + 1;
        const bool angular = pose ? k >= 3 : (b < c.links.size() ? DhIsAngular(static_cast<int>(k)) : true);
        step[b][k] = angular ? U(&rng, pose ? 2e-3 : 5e-4) : U(&rng, pose ? 1.0 : 0.05);
      }
    double remainder[2];
    for (int half = 0; half < 2; ++half) {
      const double s = half ? 0.5 : 1.0;
      auto moved = c.blocks;
      Vector6d linear = Vector6d::Zero();
      for (size_t b = 0; b < step.size(); ++b) {
        Eigen::VectorXd db(step[b].size());
        for (size_t k = 0; k < step[b].size(); ++k) moved[b][k] += s * step[b][k], db[k] = s * step[b][k];
        linear += a.jacobians[b] * db;
      }
      const Vector6d exact = ModelResidual(c, moved) - ModelResidual(c, c.blocks);
      remainder[half] = (exact - linear).norm();
      if (half == 0) {
        EXPECT_LT(remainder[0], 0.05 * linear.norm()) << "trial " << trial;
      }
    }
    // Second order: halving the step quarters the remainder.
    const double ratio = remainder[0] / remainder[1];
    worst_ratio_dev = std::max(worst_ratio_dev, std::abs(ratio - 4));
    EXPECT_NEAR(ratio, 4, 0.4) << "trial " << trial;
  }
  std::printf("first-order remainder ratio under halving: worst |ratio - 4| = %.3f\n", worst_ratio_dev);
}

// The numeric kind (Ceres' central differences of the same model, relative steps) agrees with
// the analytic one; Ceres' GradientChecker (Ridders' extrapolation) too, with the device on the
// base (a link on both chains has an exactly zero block, which a relative check cannot judge).
TEST(PoseCost, NumericKindAndGradientCheckerAgree) {
  std::mt19937_64 rng(135);
  double worst_numeric = 0, worst = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Case c = RandomCase(&rng, trial, -2, -2, 0.01);
    const auto analytic = MakePoseCost(JacobianKind::kAnalytic, c.data);
    const auto numeric = MakePoseCost(JacobianKind::kNumeric, c.data);
    const Evaluated a = EvaluateCost(*analytic, c.blocks), n = EvaluateCost(*numeric, c.blocks);
    EXPECT_LT((a.residual - n.residual).norm(), 1e-12 * std::max(1.0, a.residual.norm()));
    const std::vector<double> errors = BlockErrors(a.jacobians, n.jacobians);
    for (size_t b = 0; b < a.jacobians.size(); ++b) {
      const double err = errors[b];
      worst_numeric = std::max(worst_numeric, err);
      // Ceres steps by 1e-6·|x|: on link errors of ~1e-3 that is a 1e-9 step, whose rounding
      // error reaches ~1e-5 of the Jacobian with a device metres away (the model test above and
      // Ridders below are the tight checks).
      EXPECT_LT(err, 1e-4) << "trial " << trial << " block " << b;
    }
  }
  for (int trial = 0; trial < 20; ++trial) {
    const Case c = RandomCase(&rng, trial, -1, -2, 0.3);
    const auto analytic = MakePoseCost(JacobianKind::kAnalytic, c.data);
    ceres::NumericDiffOptions nd;
    nd.ridders_relative_initial_step_size = 1e-3;
    ceres::GradientChecker checker(analytic.get(), static_cast<const std::vector<const ceres::Manifold*>*>(nullptr), nd);
    std::vector<const double*> params;
    for (const auto& b : c.blocks) params.push_back(b.data());
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params.data(), 1e-6, &results)) << results.error_log;
    worst = std::max(worst, results.maximum_relative_error);
  }
  std::printf("worst relative block difference analytic vs numeric kind %.2e; GradientChecker (Ridders) %.2e\n",
              worst_numeric, worst);
}

TEST(PoseCost, RotationLogAndInverseRightJacobian) {
  std::mt19937_64 rng(136);
  for (int t = 0; t < 40; ++t) {
    Eigen::Vector3d w(U(&rng, 1.7), U(&rng, 1.7), U(&rng, 1.7));
    if (t % 4 == 1) w *= 1e-9;
    if (t % 4 == 2) w *= 1e-4;
    EXPECT_LT((RotationLog(AngleAxisToMatrix(w)) - w).norm(), 1e-12 * std::max(1.0, w.norm()) + 1e-15) << t;
    EXPECT_LT((SO3RightJacobianInverse(w) * SO3RightJacobian(w) - Eigen::Matrix3d::Identity()).norm(), 1e-12) << t;
    // d Log(R(ω)·Exp(δ))/dδ by central differences.
    const Eigen::Matrix3d r = AngleAxisToMatrix(w);
    for (int k = 0; k < 3; ++k) {
      const double h = 1e-6;
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(k) * h;
      const Eigen::Vector3d col = (RotationLog(r * AngleAxisToMatrix(e)) - RotationLog(r * AngleAxisToMatrix(-e))) / (2 * h);
      EXPECT_LT((col - SO3RightJacobianInverse(w).col(k)).norm(), 1e-8) << t;
    }
  }
}

TEST(PoseCost, RefusesInconsistentData) {
  std::mt19937_64 rng(137);
  const Case c = RandomCase(&rng, 0, -1, 0, 0.01);
  const auto refused = [&](auto change) {
    PoseResidualData d = c.data;
    change(&d);
    EXPECT_THROW(MakePoseCost(JacobianKind::kAnalytic, d), std::invalid_argument);
  };
  refused([](PoseResidualData* d) { d->head = nullptr; });
  refused([](PoseResidualData* d) { d->sigma_position = 0; });
  refused([](PoseResidualData* d) { d->sigma_angle = -1; });
  refused([](PoseResidualData* d) { d->sigma_angle = NAN; });
  refused([&](PoseResidualData* d) { d->tool_link = c.head.num_links(); });
  refused([](PoseResidualData* d) { d->device_link = -2; });
  refused([](PoseResidualData* d) { d->joints = Eigen::VectorXd::Zero(1); });
  EXPECT_THROW(MakePoseCost(JacobianKind::kAutodiff, c.data), std::invalid_argument);
}

// The pose terms as observations of the identification (AddPoseMeasurements): the whitened
// Jacobian of every pose term over the whole parameter vector x and the frame's local vector
// (scattered from the term's blocks, as the per-frame elimination does) against central
// differences of the test's exact model: ForwardKinematics with x's link errors at reading + δq,
// base_from_device = D(device block) · start (left-multiplied, base frame), base_from_tool =
// base_from_link · start · D(tool block), the residual in the measured tool frame. On a random
// head with a prismatic slide and skewed axes, mixed with its corners, at a point away from zero;
// with the tracker estimated, then known (no block: its columns must not exist).
TEST(PoseCost, PoseTermsOfTheIdentifyProblemMatchFiniteDifferencesOfTheExactModel) {
  for (bool known : {false, true}) {
    SCOPED_TRACE(known ? "known tracker" : "estimated tracker");
    std::mt19937_64 rng(4242);
    const Head head = testing::RandomCameraHead(testing::HeadFamily::kSlide, &rng, 1000);
    testing::RandomCaptureOptions co;
    co.frames = 8;
    const testing::RandomCapture cap = testing::MakeRandomCapture(head, testing::RandomErrors(head, &rng, 0.002, 0.3), co);
    CaptureData data = cap.data;
    std::vector<std::string> ids;
    for (int f = 0; f < data.num_frames(); ++f) ids.push_back(data.FrameName(f));
    const int tool_link = head.cameras()[1].link;
    Eigen::Isometry3d tracker = RandomPose(&rng, 100, 0.3);
    tracker.translation() += Eigen::Vector3d(2500, 0, 0);
    const Eigen::Isometry3d tool = RandomPose(&rng, 60, 1.0);
    testing::PoseSimulationOptions po;
    PoseMeasurementSet set = testing::MeasurePoses(head, cap.link_errors, ids, cap.true_joints, data.frame_joints, tool_link,
                                                   tracker, tool * RandomPose(&rng, 1, 0.01), tool, po, &rng);
    if (known) set.devices[0].parent_from_frame = tracker, set.devices[0].known = true;
    AddPoseFrames(set, &data);
    ASSERT_EQ(data.num_frames(), cap.data.num_frames());  // every measurement on a frame with images
    const IdentifyProblem p = BuildIdentifyProblem(data, IdentifyOptions{}, set);
    ASSERT_EQ(p.extra_terms.size(), set.measurements.size());
    ASSERT_EQ(p.layout.pose_blocks.size(), known ? 1u : 2u);
    const int device_block = known ? -1 : p.layout.PoseBlockOffset(0);
    const int tool_block = p.layout.PoseBlockOffset(known ? 0 : 1);
    EXPECT_EQ(p.layout.labels[tool_block + 3], "tool[nest].rx");
    const int n = p.layout.size(), nq = head.num_joints(), ne = head.num_errors();
    // A point away from zero: link errors, poses and joint offsets of realistic size.
    Eigen::VectorXd x = p.start;
    x.head(ne) = testing::RandomErrors(head, &rng, 0.003, 0.5);
    for (int b : {device_block, tool_block})
      if (b >= 0)
        for (int k = 0; k < 6; ++k) x[b + k] = U(&rng, k < 3 ? 5.0 : 0.02);
    for (int i = 0; i < set.num_measurements(); ++i) {
      const IdentifyProblem::ResidualTerm& t = p.extra_terms[i];
      const int f = t.frame, nl = p.LocalSize(f);
      Eigen::VectorXd local = Eigen::VectorXd::Zero(nl);
      for (int j = 0; j < nq; ++j) local[j] = head.joints()[j].type == JointType::kRevolute ? U(&rng, 0.005) : U(&rng, 0.2);
      const PoseResidualData& d = p.poses.residuals[i];
      const auto model = [&](const Eigen::VectorXd& xv, const Eigen::VectorXd& lv) {
        KinematicsData kin(head);
        const Eigen::VectorXd errors = xv.head(ne);
        ForwardKinematics(head, d.joints + lv.head(nq), &errors, &kin);
        auto block = [&](int b) {
          std::vector<double> v(6, 0.0);
          if (b >= 0)
            for (int k = 0; k < 6; ++k) v[k] = xv[b + k];
          return v;
        };
        const Eigen::Isometry3d base_from_device = D(block(device_block)) * p.poses.start.parent_from_device[0];
        const Eigen::Isometry3d base_from_tool =
            kin.base_from_link[tool_link] * p.poses.start.parent_from_tool[0] * D(block(tool_block));
        const Eigen::Isometry3d tp = base_from_device.inverse() * base_from_tool, tm = d.device_from_tool;
        Vector6d r;
        r.head<3>() = tm.linear().transpose() * (tp.translation() - tm.translation()) / d.sigma_position;
        r.tail<3>() = Log(tm.linear().transpose() * tp.linear()) / d.sigma_angle;
        return r;
      };
      // The code's Jacobian, scattered into [x | local].
      std::vector<const double*> ptr;
      std::vector<std::vector<double>> jac(t.blocks.size());
      std::vector<double*> jp;
      for (size_t b = 0; b < t.blocks.size(); ++b) {
        const BlockRef& r = t.blocks[b];
        ASSERT_NE(r.where, BlockRef::Where::kConstant);
        ptr.push_back(r.where == BlockRef::Where::kGlobal ? x.data() + r.offset : local.data() + r.offset);
        jac[b].resize(6 * r.size);
        jp.push_back(jac[b].data());
      }
      Vector6d res;
      ASSERT_TRUE(t.evaluate(ptr.data(), res.data(), jp.data()));
      EXPECT_LT((res - model(x, local)).norm(), 1e-9 * (1 + res.norm()));
      Eigen::MatrixXd ja = Eigen::MatrixXd::Zero(6, n + nl);
      for (size_t b = 0; b < t.blocks.size(); ++b) {
        const BlockRef& r = t.blocks[b];
        for (int row = 0; row < 6; ++row)
          for (int k = 0; k < r.size; ++k)
            ja(row, (r.where == BlockRef::Where::kGlobal ? 0 : n) + r.offset + k) += jac[b][row * r.size + k];
      }
      for (int c = 0; c < n + nl; ++c) {
        const double h = 1e-6;
        Eigen::VectorXd xp = x, xm = x, lp = local, lm = local;
        if (c < n) xp[c] += h, xm[c] -= h;
        else lp[c - n] += h, lm[c - n] -= h;
        const Vector6d col = (model(xp, lp) - model(xm, lm)) / (2 * h);
        EXPECT_LT((ja.col(c) - col).norm(), 1e-6 * (1 + col.norm()))
            << "measurement " << i << " column " << (c < n ? p.layout.labels[c] : "local " + std::to_string(c - n));
      }
      // The device's columns exist only when it is estimated.
      if (known) {
        EXPECT_EQ(p.layout.labels[n - 6], "tool[nest].tx");
      }
    }
  }
}

}  // namespace
}  // namespace avs
