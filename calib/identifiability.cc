#include "calib/identifiability.h"

#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace avs {

JacobianAccumulator::JacobianAccumulator(int num_parameters, int chunk_rows)
    : n_(num_parameters), chunk_rows_(chunk_rows), stack_(Eigen::MatrixXd::Zero(num_parameters + chunk_rows, num_parameters)) {}

Eigen::Ref<Eigen::RowVectorXd> JacobianAccumulator::NewRow() {
  if (pending_ == chunk_rows_) Fold();
  ++total_rows_;
  auto row = stack_.row(n_ + pending_++);
  row.setZero();
  return row;
}

void JacobianAccumulator::Fold() {
  if (pending_ == 0) return;
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(Eigen::MatrixXd(stack_.topRows(n_ + pending_)));
  const Eigen::MatrixXd r = qr.matrixQR().topRows(n_).triangularView<Eigen::Upper>();
  stack_.topRows(n_) = r;
  pending_ = 0;
}

Eigen::MatrixXd JacobianAccumulator::Finish() {
  Fold();
  return stack_.topRows(n_);
}

std::string NullDirection::Describe(const std::vector<std::string>& labels) const {
  std::ostringstream s;
  s << labels[resolved_by];
  std::vector<std::string> others;
  for (const auto& [k, c] : components) {
    if (k == resolved_by) continue;
    char buf[64];
    std::snprintf(buf, sizeof buf, " (%+.2f)", c);
    others.push_back(labels[k] + buf);
  }
  if (others.empty()) {
    s << " does not change any observation";
  } else {
    s << " moves with ";
    for (size_t i = 0; i < others.size(); ++i) s << (i ? ", " : "") << others[i];
  }
  return s.str();
}

bool IdentifiabilityAnalysis::IsResolved(int parameter) const {
  return std::binary_search(resolved.begin(), resolved.end(), parameter);
}

std::string IdentifiabilityAnalysis::Describe(const std::vector<std::string>& labels) const {
  std::ostringstream s;
  char buf[160];
  std::snprintf(buf, sizeof buf, "%d parameters, %d residuals: numerical rank %d, condition number %.3g (column-scaled)\n",
                num_parameters, num_rows, rank, condition_number);
  s << buf;
  if (null_directions.empty()) s << "  every parameter is determined by the data\n";
  for (const NullDirection& d : null_directions) s << "  cannot be determined: " << d.Describe(labels) << "\n";
  return s.str();
}

IdentifiabilityAnalysis AnalyseIdentifiability(const Eigen::MatrixXd& r_factor,
                                               const std::vector<bool>& prefer, double rank_tolerance,
                                               double pixel_noise, int num_rows) {
  const int n = static_cast<int>(r_factor.cols());
  IdentifiabilityAnalysis a;
  a.num_parameters = n;
  a.num_rows = num_rows;
  Eigen::VectorXd scale(n);
  for (int j = 0; j < n; ++j) {
    const double norm = r_factor.col(j).norm();
    scale[j] = norm > 0 ? norm : 1.0;
  }
  const Eigen::MatrixXd scaled = r_factor * scale.cwiseInverse().asDiagonal();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled, Eigen::ComputeFullV);
  a.singular_values = svd.singularValues();
  const double smax = n > 0 ? a.singular_values[0] : 0;
  a.rank = 0;
  for (int i = 0; i < n; ++i)
    if (a.singular_values[i] > rank_tolerance * smax && smax > 0) ++a.rank;
  a.condition_number = a.rank > 0 ? smax / a.singular_values[a.rank - 1] : INFINITY;
  const int nullity = n - a.rank;
  const Eigen::MatrixXd null_basis = svd.matrixV().rightCols(nullity);  // n × nullity

  // Choose one parameter per null direction.
  Eigen::MatrixXd w = null_basis;
  std::vector<int> chosen;
  for (int step = 0; step < nullity; ++step) {
    int best = -1, best_link = -1;
    double best_norm = 0, best_link_norm = 0;
    for (int i = 0; i < n; ++i) {
      if (std::find(chosen.begin(), chosen.end(), i) != chosen.end()) continue;
      const double norm = w.row(i).norm();
      if (norm > best_norm) best_norm = norm, best = i;
      if (prefer[i] && norm > best_link_norm) best_link_norm = norm, best_link = i;
    }
    // A link error that takes a real part in the direction wins over a larger other component.
    const int pick = best_link >= 0 && best_link_norm > 0.2 * best_norm ? best_link : best;
    chosen.push_back(pick);
    // Remaining null space: the part with no component on `pick`.
    const Eigen::RowVectorXd c = w.row(pick);
    Eigen::JacobiSVD<Eigen::MatrixXd> sv(c, Eigen::ComputeFullV);
    w = w * sv.matrixV().rightCols(w.cols() - 1);
  }
  std::sort(chosen.begin(), chosen.end());
  a.resolved = chosen;
  // One direction per chosen parameter: N = V0 · (V0[S,:])⁻¹.
  if (nullity > 0) {
    Eigen::MatrixXd vs(nullity, nullity);
    for (int k = 0; k < nullity; ++k) vs.row(k) = null_basis.row(chosen[k]);
    const Eigen::MatrixXd directions = null_basis * vs.fullPivLu().inverse();
    for (int k = 0; k < nullity; ++k) {
      NullDirection d;
      d.resolved_by = chosen[k];
      for (int i = 0; i < n; ++i) {
        const double v = directions(i, k);
        if (std::abs(v) >= 0.05 || i == chosen[k]) d.components.emplace_back(i, v);
      }
      std::sort(d.components.begin(), d.components.end(),
                [](auto& x, auto& y) { return std::abs(x.second) > std::abs(y.second); });
      a.null_directions.push_back(d);
    }
  }
  // Predicted σ with the chosen parameters held.
  a.predicted_sigma = Eigen::VectorXd::Constant(n, std::nan(""));
  std::vector<int> free;
  for (int i = 0; i < n; ++i)
    if (!a.IsResolved(i)) free.push_back(i);
  if (!free.empty()) {
    Eigen::MatrixXd rd(n, free.size());
    for (size_t k = 0; k < free.size(); ++k) rd.col(k) = r_factor.col(free[k]);
    const Eigen::MatrixXd normal = rd.transpose() * rd;
    const Eigen::MatrixXd cov = normal.ldlt().solve(Eigen::MatrixXd::Identity(free.size(), free.size()));
    for (size_t k = 0; k < free.size(); ++k) a.predicted_sigma[free[k]] = pixel_noise * std::sqrt(std::max(0.0, cov(k, k)));
  }
  return a;
}

}  // namespace avs

namespace avs {

std::string EstimableCombination::Describe(const std::vector<std::string>& labels) const {
  std::ostringstream s;
  for (size_t t = 0; t < terms.size(); ++t) {
    const double c = terms[t].second;
    char buf[48];
    if (t == 0) {
      s << (c < 0 ? "-" : "");
      if (std::abs(std::abs(c) - 1) > 5e-4) std::snprintf(buf, sizeof buf, "%.3g*", std::abs(c)), s << buf;
    } else {
      s << (c < 0 ? " - " : " + ");
      if (std::abs(std::abs(c) - 1) > 5e-4) std::snprintf(buf, sizeof buf, "%.3g*", std::abs(c)), s << buf;
    }
    s << labels[terms[t].first];
  }
  return s.str();
}

Eigen::VectorXd EstimableCombination::Vector(int n) const {
  Eigen::VectorXd c = Eigen::VectorXd::Zero(n);
  for (const auto& [i, v] : terms) c[i] += v;
  return c;
}

bool Estimability::IsEstimable(const Eigen::VectorXd& c, double* sigma, double* weak_effect) const {
  const Eigen::VectorXd ct = c.cwiseQuotient(scale);
  const Eigen::VectorXd w = weak.transpose() * ct;
  const double var = c.dot(covariance * c);
  const double s = std::sqrt(std::max(0.0, var));
  const double effect = w.norm() * reach;
  if (sigma) *sigma = s;
  if (weak_effect) *weak_effect = effect;
  return s > 0 && effect <= negligible * s;
}

Eigen::VectorXd Estimability::WeakDirection(int i) const {
  const int n = static_cast<int>(scale.size());
  const Eigen::VectorXd row = weak.row(i).transpose();
  if (row.norm() < 1e-12) return Eigen::VectorXd::Zero(n);
  Eigen::VectorXd d = (weak * row).cwiseQuotient(scale);
  return d / d[i];
}

Estimability AnalyseEstimability(const Eigen::MatrixXd& r_factor, const Eigen::VectorXd& gauge_bound,
                                 double rank_tolerance) {
  const int n = static_cast<int>(r_factor.cols());
  Estimability e;
  e.gauge_bound = gauge_bound;
  e.scale.resize(n);
  for (int j = 0; j < n; ++j) {
    const double norm = r_factor.col(j).norm();
    e.scale[j] = norm > 0 ? norm : 1.0;
  }
  const Eigen::MatrixXd scaled = r_factor * e.scale.cwiseInverse().asDiagonal();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled, Eigen::ComputeFullV);
  e.singular_values = svd.singularValues();
  const double smax = n > 0 ? e.singular_values[0] : 0;
  for (int i = 0; i < n; ++i)
    if (smax > 0 && e.singular_values[i] > rank_tolerance * smax) ++e.rank;
  const Eigen::MatrixXd& v = svd.matrixV();
  e.weak = v.rightCols(n - e.rank);
  const Eigen::MatrixXd vr = v.leftCols(e.rank);
  const Eigen::VectorXd inv_s2 = e.singular_values.head(e.rank).array().square().inverse();
  const Eigen::MatrixXd dinv_vr = e.scale.cwiseInverse().asDiagonal() * vr;
  e.covariance = dinv_vr * inv_s2.asDiagonal() * dinv_vr.transpose();
  e.reach = e.scale.cwiseProduct(gauge_bound).norm();
  return e;
}

std::vector<EstimableCombination> EstimableCombinations(const Estimability& e, const std::vector<int>& cand,
                                                        const Eigen::VectorXd& x) {
  std::vector<EstimableCombination> out;
  const int u = static_cast<int>(cand.size());
  const int n = static_cast<int>(e.scale.size());
  if (u == 0) return out;
  // Scaled coefficients c̃_U with V_w[U,:]ᵀ c̃_U = 0: the null space of that w × u matrix.
  Eigen::MatrixXd m(std::max(1, e.weak_dimension()), u);
  m.setZero();
  for (int k = 0; k < u; ++k)
    if (e.weak_dimension() > 0) m.col(k) = e.weak.row(cand[k]).transpose();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(m, Eigen::ComputeFullV);
  const Eigen::VectorXd sv = svd.singularValues();
  int rank = 0;
  for (int i = 0; i < sv.size(); ++i)
    if (sv[i] > 1e-7) ++rank;
  const int dim = u - rank;
  if (dim <= 0) return out;
  const Eigen::MatrixXd z = svd.matrixV().rightCols(dim);  // u × dim, scaled coordinates
  // Rows in bound-normalised coordinates: coefficient of x_i/b_i is c_i·b_i = c̃_i·D_i·b_i.
  Eigen::MatrixXd rows(dim, u);
  for (int k = 0; k < u; ++k) rows.col(k) = z.row(k).transpose() * e.scale[cand[k]] * e.gauge_bound[cand[k]];
  // Reduced row echelon form with partial pivoting.
  std::vector<int> pivots;
  int r = 0;
  for (int col = 0; col < u && r < dim; ++col) {
    int best = r;
    for (int i = r; i < dim; ++i)
      if (std::abs(rows(i, col)) > std::abs(rows(best, col))) best = i;
    if (std::abs(rows(best, col)) < 1e-9 * rows.cwiseAbs().maxCoeff()) continue;
    rows.row(r).swap(rows.row(best));
    rows.row(r) /= rows(r, col);
    for (int i = 0; i < dim; ++i)
      if (i != r) rows.row(i) -= rows(i, col) * rows.row(r);
    pivots.push_back(col);
    ++r;
  }
  for (int i = 0; i < r; ++i) {
    const double big = rows.row(i).cwiseAbs().maxCoeff();
    Eigen::VectorXd full = Eigen::VectorXd::Zero(n), pruned = Eigen::VectorXd::Zero(n);
    for (int k = 0; k < u; ++k) {
      const double c = rows(i, k) / e.gauge_bound[cand[k]];
      full[cand[k]] = c;
      if (std::abs(rows(i, k)) >= 1e-6 * big) pruned[cand[k]] = c;
    }
    double sigma = 0;
    Eigen::VectorXd c = pruned;
    if (!e.IsEstimable(c, &sigma)) {
      c = full;
      if (!e.IsEstimable(c, &sigma)) continue;
    }
    // Normalise to coefficient 1 on the pivot (physical units).
    const int lead = cand[pivots[i]];
    c /= c[lead];
    EstimableCombination comb;
    comb.terms.emplace_back(lead, 1.0);
    std::vector<std::pair<int, double>> rest;
    for (int k = 0; k < n; ++k)
      if (k != lead && c[k] != 0) rest.emplace_back(k, c[k]);
    std::sort(rest.begin(), rest.end(), [&](auto& a, auto& b) {
      return std::abs(a.second * e.gauge_bound[a.first]) > std::abs(b.second * e.gauge_bound[b.first]);
    });
    comb.terms.insert(comb.terms.end(), rest.begin(), rest.end());
    comb.value = c.dot(x);
    e.IsEstimable(c, &comb.sigma);
    out.push_back(comb);
  }
  return out;
}

}  // namespace avs
