#pragma once
// Which parameters the data can determine: the numerical rank of the column-scaled Jacobian,
// its condition number, and every null-space direction named by the parameters it moves.
//
// Method. Rows of the Jacobian are folded into an n×n triangular R (RᵀR = JᵀJ, by repeated
// Householder QR, so J itself is never held and JᵀJ is never formed); each column is scaled to
// unit norm; the SVD of the scaled R gives singular values s_i and right vectors V. A direction
// with s_i ≤ rank_tolerance·s_max is one the data cannot determine. One parameter per null
// direction is chosen to resolve it (held fixed, or left to a prior): among the parameters the
// direction moves, a link error is preferred to a mount, target or intrinsics parameter (a camera
// mount is never known to design tolerance, so a link error that only trades with it is not
// measurable); within that preference the largest component wins. The null space is then
// re-expressed as one direction per chosen parameter (component 1 on it, 0 on the other chosen
// ones), which is what the report names: "dtheta[1] moves with target.rz (−1.00)".
#include <Eigen/Core>
#include <string>
#include <vector>

namespace avs {

// Accumulates Jacobian rows into R. Add rows in any number of calls.
class JacobianAccumulator {
 public:
  explicit JacobianAccumulator(int num_parameters, int chunk_rows = 2048);
  // A row, dense over the parameters.
  Eigen::Ref<Eigen::RowVectorXd> NewRow();
  int rows() const { return total_rows_; }
  // R (n×n, upper triangular) with RᵀR = JᵀJ.
  Eigen::MatrixXd Finish();

 private:
  void Fold();
  int n_;
  int chunk_rows_;
  int pending_ = 0;
  int total_rows_ = 0;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> stack_;  // R, then pending rows
};

struct NullDirection {
  int resolved_by = -1;  // the parameter chosen to resolve it
  // Parameters the direction moves, with coefficients in column-scaled units (resolved_by has
  // 1), sorted by |coefficient|, those below 0.05 left out.
  std::vector<std::pair<int, double>> components;
  std::string Describe(const std::vector<std::string>& labels) const;
};

struct IdentifiabilityAnalysis {
  int num_parameters = 0;
  int num_rows = 0;
  int rank = 0;
  double condition_number = 0;  // s_max / s_min over the determined directions (column-scaled)
  Eigen::VectorXd singular_values;  // column-scaled, descending
  std::vector<NullDirection> null_directions;
  std::vector<int> resolved;        // one parameter per null direction, ascending
  // σ of every parameter for the given pixel noise with `resolved` held fixed (NaN for those),
  // from (J_dᵀJ_d)⁻¹.
  Eigen::VectorXd predicted_sigma;

  bool IsResolved(int parameter) const;
  std::string Describe(const std::vector<std::string>& labels) const;
};

// prefer_to_resolve[i]: parameter i is a link error (preferred when resolving a null direction).
IdentifiabilityAnalysis AnalyseIdentifiability(const Eigen::MatrixXd& r_factor,
                                               const std::vector<bool>& prefer_to_resolve,
                                               double rank_tolerance, double pixel_noise, int num_rows);

}  // namespace avs
