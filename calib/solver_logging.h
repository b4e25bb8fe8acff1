#pragma once
// Ceres logs through glog, and not only as Solver::Options::logging_type says: a non-finite or
// failed residual prints a 30-line dump of the residual block (residual_block.cc) and an
// "E... trust_region_minimizer.cc:71] Terminating: Residual and Jacobian evaluation failed."
// line even with ceres::SILENT (checked on Debian's Ceres 2.1). avs reports every solver outcome
// in its own words (calib/identify.h SolverSummary: converged or not, and why), so the avs
// process keeps glog to FATAL only: a failed CHECK inside Ceres, a bug of ours, stays visible.
// Called by the avs commands (apps/), never by the library on its own: a program that links
// avs::calib keeps its own glog settings.
namespace avs::calib {
void KeepSolverLogsToFatal();
}  // namespace avs::calib
