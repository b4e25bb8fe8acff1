// The pre-issue-15 worst-sign search, unchanged but for its name (see the header).
#include "worst_case_reference.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

namespace avs::testing {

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

namespace {
WorstSigns MaxNormOverDistinct(const Eigen::Matrix3Xd& g, Eigen::VectorXd* signs_out);
}  // namespace

// Parallel generators act as one (their best signs align them), and zero ones not at all:
// merge them first, which keeps the answer exact and shrinks the O(n³) search.
WorstSigns ReferenceMaxNormOverSigns(const Eigen::Matrix3Xd& g, Eigen::VectorXd* signs_out) {
  const int n = static_cast<int>(g.cols());
  std::vector<int> group(n, -1);   // merged generator index
  std::vector<double> orient(n, 1);  // +1 / −1 relative to the merged direction
  Eigen::Matrix3Xd merged(3, n);
  int m = 0;
  for (int k = 0; k < n; ++k) {
    const double nk = g.col(k).norm();
    if (nk == 0) continue;
    for (int j = 0; j < m; ++j) {
      const double nj = merged.col(j).norm();
      if (g.col(k).cross(merged.col(j)).norm() <= 1e-12 * nk * nj) {
        group[k] = j;
        orient[k] = g.col(k).dot(merged.col(j)) >= 0 ? 1 : -1;
        merged.col(j) += orient[k] * g.col(k);
        break;
      }
    }
    if (group[k] < 0) {
      group[k] = m;
      merged.col(m++) = g.col(k);
    }
  }
  Eigen::VectorXd merged_signs;
  const WorstSigns w = MaxNormOverDistinct(merged.leftCols(m), &merged_signs);
  if (signs_out) {
    signs_out->resize(n);
    for (int k = 0; k < n; ++k) (*signs_out)[k] = group[k] < 0 ? 1.0 : orient[k] * merged_signs[group[k]];
  }
  WorstSigns out = w;
  if (signs_out) out.error = g * (*signs_out);
  return out;
}

namespace {
WorstSigns MaxNormOverDistinct(const Eigen::Matrix3Xd& g, Eigen::VectorXd* signs_out) {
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
}  // namespace

}  // namespace avs::testing
