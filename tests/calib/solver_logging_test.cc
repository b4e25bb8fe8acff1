// What the avs commands do to Ceres's glog output (calib/solver_logging.h): nothing of it below
// FATAL reaches the user, who reads avs's own words about the solve instead.
#include <ceres/ceres.h>
#include <glog/logging.h>
#include <gtest/gtest.h>

#include <string>

#include "calib/solver_logging.h"

namespace avs {
namespace {

std::string StderrOfAFailedSolve() {
  double x = 1;
  ceres::Problem problem;
  // A residual that cannot be evaluated at the start, as identify_cost.cc's for a corner behind
  // its camera (it returns false).
  struct Cost : ceres::SizedCostFunction<1, 1> {
    bool Evaluate(const double* const*, double*, double**) const override { return false; }
  };
  problem.AddResidualBlock(new Cost, nullptr, &x);
  ceres::Solver::Options options;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  testing::internal::CaptureStderr();
  ceres::Solve(options, &problem, &summary);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(summary.termination_type, ceres::FAILURE);
  return err;
}

TEST(SolverLogging, CeresFailuresPrintNothingOnceKeptToFatal) {
  const int before = FLAGS_minloglevel;
  // The premise, on this machine's Ceres: even SILENT prints the failure through glog.
  FLAGS_minloglevel = google::GLOG_INFO;
  EXPECT_NE(StderrOfAFailedSolve().find("Residual and Jacobian evaluation failed"), std::string::npos);
  calib::KeepSolverLogsToFatal();
  EXPECT_EQ(StderrOfAFailedSolve(), "");
  FLAGS_minloglevel = before;
}

}  // namespace
}  // namespace avs
