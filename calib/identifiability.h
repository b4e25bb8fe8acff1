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

// Estimability (issue 9). From R (RᵀR = the whitened information, data plus joint-reading priors,
// never a gauge prior), columns scaled to unit norm (D = column norms, x̃ = D·x), the SVD
// R·D⁻¹ = U·S·Vᵀ splits the scaled parameter space into the weak subspace V_w (singular values
// ≤ rank_tolerance·s_max, exact gauge directions included) and the rest V_r.
//
// A functional cᵀx, c̃ = D⁻¹c, has σ² = Σ_r (v_rᵀc̃)²/s_r² (the pseudo-inverse) and weak part
// w = V_wᵀc̃. Nothing in the data limits the weak coordinates y_w = V_wᵀD·x, so a gauge (or
// anything else) may set them; we bound them by the physical range b of every parameter
// (|x_i| ≤ b_i, gauge_bound: a few degrees and mm for link errors, more for mounts and the
// target): ‖y_w‖ ≤ ‖D·b‖ (reach). Then |effect of the weak coordinates on cᵀx| ≤ ‖w‖·reach, and
// cᵀx is MEASURED iff ‖w‖·reach ≤ negligible·σ (negligible = 0.05): whatever the gauge, it moves
// a measured value by less than 5 % of its σ (in practice by rounding only).
struct EstimableCombination {
  std::vector<std::pair<int, double>> terms;  // (parameter, coefficient in internal units), lead 1
  double value = 0, sigma = 0;                // Σ coefficient·x (unit of the lead term)
  // "dtheta[tilt] - 0.98*dalpha[left_base]" (coefficients in internal units: rad, mm).
  std::string Describe(const std::vector<std::string>& labels) const;
  Eigen::VectorXd Vector(int n) const;
};

struct Estimability {
  Eigen::VectorXd scale;            // D
  Eigen::VectorXd singular_values;  // of R·D⁻¹, descending
  int rank = 0;
  Eigen::MatrixXd weak;             // n × w, orthonormal, scaled coordinates
  Eigen::MatrixXd covariance;       // D⁻¹·V_r·S_r⁻²·V_rᵀ·D⁻¹ (pseudo-inverse, physical units)
  Eigen::VectorXd gauge_bound;      // b
  double reach = 0;                 // ‖D·b‖
  double negligible = 0.05;

  int weak_dimension() const { return static_cast<int>(weak.cols()); }
  // σ of cᵀx and whether it is measured (see above); weak_effect = ‖w‖·reach.
  bool IsEstimable(const Eigen::VectorXd& c, double* sigma = nullptr, double* weak_effect = nullptr) const;
  // A direction (physical, component 1 on parameter i) along which the data do not see parameter
  // i move: D⁻¹V_w V_w[i,:]ᵀ normalised. Zero vector when i is not weak at all.
  Eigen::VectorXd WeakDirection(int i) const;
};

Estimability AnalyseEstimability(const Eigen::MatrixXd& r_factor, const Eigen::VectorXd& gauge_bound,
                                 double rank_tolerance);

// The estimable functionals supported on `candidates` (parameters not measured on their own), in
// reduced row-echelon form over the bound-normalised coordinates x_i/b_i (each leads with
// coefficient 1 on its pivot; coefficients below 1e-6 of the largest dropped if the functional
// stays estimable), with value cᵀx and σ. Only functionals that pass IsEstimable are returned.
std::vector<EstimableCombination> EstimableCombinations(const Estimability& e, const std::vector<int>& candidates,
                                                        const Eigen::VectorXd& x);

// prefer_to_resolve[i]: parameter i is a link error (preferred when resolving a null direction).
IdentifiabilityAnalysis AnalyseIdentifiability(const Eigen::MatrixXd& r_factor,
                                               const std::vector<bool>& prefer_to_resolve,
                                               double rank_tolerance, double pixel_noise, int num_rows);

}  // namespace avs
