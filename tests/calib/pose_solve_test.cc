// Pose measurements in a solve: the eye-to-hand case of issue 13 with a static tracker measuring
// a tool on the last link of a simulated two-axis positioner, noise of the stated σ. The problem
// here is a small Ceres problem of the test (link errors, tracker pose, tool mount, per-frame
// joint offsets with their encoder prior) built from MakePoseCost, to check the residual and its
// Jacobian where they matter: the identified errors and their σ.
//
// What is estimable is derived by hand, independently of the code: on a two-axis positioner,
// whatever sits before the first joint's rotation (dθ, dd of the first link: a rotation about and
// a shift along its axis, which commute with the joint) is taken up by the tracker's pose, and
// whatever sits after the second joint's rotation (all four errors of the last link) by the tool
// mount. What remains is dr and dα of the first link: the distance and the angle between the two
// axes. The test checks that the information's null space is exactly that, and that the two
// estimable errors land within 3σ of the truth over several seeds.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "calib/pose_cost.h"
#include "calib/pose_measurements.h"
#include "model/io/atomic_file.h"
#include "model/io/head_file.h"
#include "model/io/parse_number.h"
#include "model/io/yaml_node.h"
#include "model/units.h"
#include "pose_simulation.h"

namespace avs {
namespace {

// Prior δq_j / σ_j of a frame's joint offsets (errors in variables).
struct JointPrior {
  template <typename T>
  bool operator()(const T* dq, T* r) const {
    for (int j = 0; j < 2; ++j) r[j] = dq[j] / T(sigma[j]);
    return true;
  }
  double sigma[2];
};

struct Solved {
  Eigen::VectorXd x;           // [link errors (8), device (6), tool (6)]
  Eigen::VectorXd sigma;       // of x, from the pseudo-inverse (meaningful where estimable)
  Eigen::MatrixXd null_space;  // orthonormal, of the column-scaled information (rows: x's entries)
  double final_cost = 0;
};

Solved SolvePoses(const Head& head, const PoseMeasurementSet& set, double encoder_sigma) {
  const PoseStartPoses start = StartPoses(head, set);
  std::vector<double> x(20, 0.0);
  std::vector<std::vector<double>> dq(set.num_measurements(), std::vector<double>(2, 0.0));
  ceres::Problem problem;
  std::vector<double*> globals = {x.data(), x.data() + 4, x.data() + 8, x.data() + 14};
  for (int i = 0; i < set.num_measurements(); ++i) {
    const PoseResidualData d = PoseResidualFor(head, set, start, i);
    EXPECT_EQ(PoseCostLinks(head, d.device_link, d.tool_link), (std::vector<int>{0, 1}));
    problem.AddResidualBlock(MakePoseCost(JacobianKind::kAnalytic, d).release(), nullptr,
                             {globals[0], globals[1], globals[2], globals[3], dq[i].data()});
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<JointPrior, 2, 2>(
                                 new JointPrior{{encoder_sigma, encoder_sigma}}),
                             nullptr, dq[i].data());
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 100;
  so.function_tolerance = 1e-14;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-14;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  // The whitened Jacobian at the solution, globals then the frames' offsets.
  std::vector<double*> order = globals;
  for (auto& b : dq) order.push_back(b.data());
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = order;
  ceres::CRSMatrix crs;
  double cost = 0;
  problem.Evaluate(eo, &cost, nullptr, nullptr, &crs);
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r)
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) j(r, crs.cols[k]) = crs.values[k];
  // Column scaling by a physical range (5°, 10 mm for link errors; 20°, 200 mm for the poses;
  // 1° for joint offsets) so the null space is judged in comparable units.
  Eigen::VectorXd scale(crs.num_cols);
  for (int c = 0; c < crs.num_cols; ++c) {
    const bool link = c < 8, pose = c >= 8 && c < 20;
    const bool angular = link ? DhIsAngular(c % 4) : pose ? (c - 8) % 6 >= 3 : true;
    scale[c] = link ? (angular ? DegToRad(5) : 10) : pose ? (angular ? DegToRad(20) : 200) : DegToRad(1);
  }
  const Eigen::MatrixXd js = j * scale.asDiagonal();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(js, Eigen::ComputeThinV);
  const Eigen::VectorXd s = svd.singularValues();
  int rank = 0;
  while (rank < s.size() && s[rank] > 1e-8 * s[0]) ++rank;
  Solved out;
  out.x = Eigen::Map<Eigen::VectorXd>(x.data(), 20);
  out.null_space = svd.matrixV().rightCols(s.size() - rank).topRows(20);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(crs.num_cols, crs.num_cols);
  for (int k = 0; k < rank; ++k) cov += svd.matrixV().col(k) * svd.matrixV().col(k).transpose() / (s[k] * s[k]);
  cov = scale.asDiagonal() * cov * scale.asDiagonal();
  out.sigma = cov.diagonal().head(20).cwiseSqrt();
  out.final_cost = summary.final_cost;
  return out;
}

Eigen::Isometry3d Tracker() {
  Eigen::Isometry3d tracker = Eigen::Isometry3d::Identity();  // 2.5 m ahead, looking back at the tool
  tracker.linear() = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                     Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  tracker.translation() = Eigen::Vector3d(2500, 200, 400);
  return tracker;
}

Eigen::Isometry3d NominalTool() {
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(20, 30, 60);
  return tool;
}

TEST(PoseSolve, EyeToHandPositionerWithTrackerRecoversTheEstimableErrors) {
  const Head head = testing::TwoAxisPositioner();
  const Eigen::Isometry3d tracker = Tracker(), tool = NominalTool();
  const int az = head.FindLink("az"), el = head.FindLink("el");
  const int dr_az = 4 * az + kR, dalpha_az = 4 * az + kAlpha;
  double sum_sq = 0;
  int count = 0;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    testing::PoseSimulationOptions o;
    o.seed = seed;
    const testing::PoseSimulation sim = testing::SimulatePoses(head, el, tracker, tool, o);
    const Solved r = SolvePoses(head, sim.set, o.encoder_noise_angle);
    // Whitened cost ~ half the redundancy: 6·30 + 2·30 rows, 20 + 60 unknowns, 6 of them null.
    const double redundancy = 6 * 30 + 2 * 30 - (80 - r.null_space.cols());
    EXPECT_NEAR(2 * r.final_cost / redundancy, 1.0, 0.35) << "seed " << seed;
    // Null space: six directions, each of them tying the tracker pose or the tool mount to exactly
    // the link errors the reasoning above names, and none touching dr[az] or dα[az].
    ASSERT_EQ(r.null_space.cols(), 6) << "seed " << seed;
    // Parameter i alone is estimable iff its row of the (scaled, orthonormal) null space is zero.
    for (int i = 0; i < 8; ++i) {
      const double in_null = r.null_space.row(i).norm();
      const bool absorbed = i == 4 * az + kTheta || i == 4 * az + kD || i >= 4 * el;
      if (absorbed) {
        EXPECT_GT(in_null, 1e-3) << head.ErrorLabel(i) << " seed " << seed;
      } else {
        EXPECT_LT(in_null, 1e-6) << head.ErrorLabel(i) << " seed " << seed;
      }
    }
    // The first link's dθ, dd move with the tracker's pose only; the last link's with the tool's.
    for (int k = 0; k < 6; ++k) {
      const Eigen::VectorXd v = r.null_space.col(k);
      const bool device = v.segment(8, 6).norm() > 1e-9, tool_block = v.segment(14, 6).norm() > 1e-9;
      EXPECT_TRUE(device || tool_block);
    }
    for (int i : {dr_az, dalpha_az}) {
      const double z = (r.x[i] - sim.link_errors[i]) / r.sigma[i];
      EXPECT_LT(std::abs(z), 3.0) << head.ErrorLabel(i) << " seed " << seed << ": " << r.x[i] << " vs "
                                  << sim.link_errors[i] << " σ " << r.sigma[i];
      sum_sq += z * z;
      ++count;
    }
    if (seed == 1)
      std::printf("seed 1: dr[az] %.4f mm (truth %.4f, σ %.4f); dalpha[az] %.6f rad (truth %.6f, σ %.6f)\n",
                  r.x[dr_az], sim.link_errors[dr_az], r.sigma[dr_az], r.x[dalpha_az], sim.link_errors[dalpha_az],
                  r.sigma[dalpha_az]);
  }
  const double rms = std::sqrt(sum_sq / count);
  std::printf("normalised-error RMS of the estimable link errors over 6 seeds: %.2f\n", rms);
  EXPECT_LT(rms, 1.6);
}

// The shipped example (datasets/positioner-poses): its poses identify dr[az] and dα[az] within 3σ
// of the truth the simulation recorded beside them.
TEST(PoseSolve, ShippedPositionerExample) {
  const io::HeadFile head = io::LoadHeadFile("datasets/positioner-poses/head.yaml");
  const PoseMeasurementSet set = LoadPoseMeasurements("datasets/positioner-poses/poses.yaml", head.head);
  EXPECT_EQ(set.head_path, "datasets/positioner-poses/head.yaml");
  const io::YamlNode truth = io::YamlNode::LoadFile("datasets/positioner-poses/truth.yaml");
  const Solved r = SolvePoses(head.head, set, truth["encoder_sigma"].Double());
  for (const char* label : {"dr[az]", "dalpha[az]"}) {
    int i = 0;
    while (head.head.ErrorLabel(i) != label) ++i;
    const double t = truth["link_errors"][label].Double();
    EXPECT_LT(std::abs(r.x[i] - t), 3 * r.sigma[i]) << label << ": " << r.x[i] << " vs " << t << " σ " << r.sigma[i];
    std::printf("%s: %.5f (truth %.5f, σ %.5f)\n", label, r.x[i], t, r.sigma[i]);
  }
}

// Writes datasets/positioner-poses/{poses,truth}.yaml (run with --gtest_also_run_disabled_tests
// from the source root); the tests above read them.
TEST(PoseSolve, DISABLED_WriteShippedExample) {
  const Head head = testing::TwoAxisPositioner();
  testing::PoseSimulationOptions o;
  o.seed = 2026;
  const testing::PoseSimulation sim = testing::SimulatePoses(head, head.FindLink("el"), Tracker(), NominalTool(), o);
  io::WriteFileAtomically("datasets/positioner-poses/poses.yaml", FormatPoseMeasurements(sim.set, head, "head.yaml"));
  std::ostringstream t;
  t << "# Ground truth of the simulation that wrote poses.yaml (tests/calib/pose_solve_test.cc), mm and rad.\n"
    << "encoder_sigma: " << io::ExactNumber(o.encoder_noise_angle) << "\nlink_errors:\n";
  for (int k = 0; k < head.num_errors(); ++k)
    t << "  " << io::YamlQuote(head.ErrorLabel(k)) << ": " << io::ExactNumber(sim.link_errors[k]) << "\n";
  io::WriteFileAtomically("datasets/positioner-poses/truth.yaml", t.str());
}

}  // namespace
}  // namespace avs
