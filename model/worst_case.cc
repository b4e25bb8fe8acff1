#include "model/worst_case.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

namespace avs {

double SumOfNorms(const Eigen::Matrix3Xd& g) {
  double s = 0;
  for (int k = 0; k < g.cols(); ++k) s += g.col(k).norm();
  return s;
}

namespace {

struct Best {
  double norm2 = -1;
  Eigen::Vector3d error = Eigen::Vector3d::Zero();
  Eigen::VectorXd signs;
};

void Consider(const Eigen::Matrix3Xd& g, const Eigen::VectorXd& s, Best* best) {
  const Eigen::Vector3d e = g * s;
  const double n2 = e.squaredNorm();
  if (n2 > best->norm2) {
    best->norm2 = n2;
    best->error = e;
    best->signs = s;
  }
}

}  // namespace

WorstSigns MaxNormOverSigns(const Eigen::Matrix3Xd& g, Eigen::VectorXd* signs_out) {
  const int n = static_cast<int>(g.cols());
  Best best;
  best.signs = Eigen::VectorXd::Ones(n);
  std::vector<double> norms(n);
  for (int k = 0; k < n; ++k) norms[k] = g.col(k).norm();
  const double kTie = 1e-12;

  Eigen::VectorXd s(n);
  std::vector<int> tied;
  std::vector<double> boundaries;
  bool any_crossing = false;
  for (int j = 0; j < n; ++j) {
    if (norms[j] == 0) continue;
    for (int k = j + 1; k < n; ++k) {
      if (norms[k] == 0) continue;
      Eigen::Vector3d u = g.col(j).cross(g.col(k));
      const double un = u.norm();
      if (!(un > kTie * norms[j] * norms[k])) continue;  // parallel pair: no crossing
      any_crossing = true;
      u /= un;
      tied.clear();
      for (int m = 0; m < n; ++m) {
        const double d = u.dot(g.col(m));
        if (std::abs(d) <= kTie * norms[m]) {
          tied.push_back(m);
          s[m] = 1;
        } else {
          s[m] = d > 0 ? 1 : -1;
        }
      }
      // Cells around u: directions u + ε·w, w in the tangent plane; tied generators split the
      // tangent plane into sectors at the lines w·g_m = 0.
      Eigen::Vector3d e1 = g.col(j) / norms[j];
      e1 -= u * u.dot(e1);
      e1.normalize();
      const Eigen::Vector3d e2 = u.cross(e1);
      boundaries.clear();
      for (int m : tied) {
        const double phi = std::atan2(e2.dot(g.col(m)), e1.dot(g.col(m)));
        if (norms[m] == 0) continue;
        double b = phi + M_PI / 2;
        b = std::fmod(b + 4 * M_PI, 2 * M_PI);
        boundaries.push_back(b);
        boundaries.push_back(std::fmod(b + M_PI, 2 * M_PI));
      }
      std::sort(boundaries.begin(), boundaries.end());
      const int nb = static_cast<int>(boundaries.size());
      for (int b = 0; b < nb; ++b) {
        const double lo = boundaries[b];
        const double hi = b + 1 < nb ? boundaries[b + 1] : boundaries[0] + 2 * M_PI;
        if (hi - lo <= 0) continue;
        const double mid = 0.5 * (lo + hi);
        const Eigen::Vector3d w = std::cos(mid) * e1 + std::sin(mid) * e2;
        for (int m : tied) s[m] = w.dot(g.col(m)) >= 0 ? 1 : -1;
        Consider(g, s, &best);
      }
    }
  }
  if (!any_crossing) {
    // All non-zero generators are parallel (rank ≤ 1): align every one with the first.
    int first = -1;
    for (int k = 0; k < n; ++k)
      if (norms[k] > 0) {
        first = k;
        break;
      }
    for (int k = 0; k < n; ++k)
      s[k] = (first < 0 || g.col(k).dot(g.col(first)) >= 0) ? 1 : -1;
    Consider(g, s, &best);
  }
  WorstSigns out;
  out.norm = std::sqrt(std::max(0.0, best.norm2));
  out.error = best.error;
  if (signs_out) *signs_out = best.signs;
  return out;
}

}  // namespace avs
