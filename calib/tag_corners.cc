#include "calib/tag_corners.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace avs::calib {
namespace {

// Bilinear grey level at (x, y) (OpenCV convention); false outside the pixel centres' hull.
bool Bilinear(const cv::Mat& g, const Eigen::Vector2d& p, double* v) {
  if (!(p.x() >= 0 && p.y() >= 0 && p.x() <= g.cols - 1 && p.y() <= g.rows - 1)) return false;
  const int x0 = std::min(static_cast<int>(p.x()), g.cols - 2), y0 = std::min(static_cast<int>(p.y()), g.rows - 2);
  const double fx = p.x() - x0, fy = p.y() - y0;
  const uint8_t* r0 = g.ptr<uint8_t>(y0);
  const uint8_t* r1 = g.ptr<uint8_t>(y0 + 1);
  *v = (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
  return true;
}

// The edge's offset along n from p: the centroid of the gradient (of sign `sign`) in a window of
// ±h about the current estimate, re-centred until the window is symmetric about its centroid.
bool EdgeOffset(const cv::Mat& g, const Eigen::Vector2d& p, const Eigen::Vector2d& n, double h, double sign,
                double* offset) {
  constexpr double kStep = 0.25;
  const int m = static_cast<int>(std::ceil(h / kStep));
  std::vector<double> v(2 * m + 3);
  double c = 0;
  for (int it = 0; it < 8; ++it) {
    for (int k = 0; k < 2 * m + 3; ++k)
      if (!Bilinear(g, p + (c + (k - m - 1) * kStep) * n, &v[k])) return false;
    double sw = 0, st = 0;
    for (int k = 1; k <= 2 * m + 1; ++k) {
      const double tau = (k - m - 1) * kStep;
      if (std::abs(tau) > h) continue;
      const double w = std::max(0.0, sign * (v[k + 1] - v[k - 1]));
      sw += w, st += w * tau;
    }
    if (!(sw > 0)) return false;
    const double move = st / sw;
    c += move;
    if (!(std::abs(c) <= 1.5 * h)) return false;  // ran off: no single edge here
    if (std::abs(move) < 1e-4) break;
  }
  *offset = c;
  return true;
}

// One edge from a towards b: offset(s) = c0 + c1·u + c2·u² along the outward normal n, u = 2s/len − 1.
struct EdgeCurve {
  Eigen::Vector2d a, dir, n;
  double len = 0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  Eigen::Vector2d At(double s) const {
    const double u = 2 * s / len - 1;
    return a + s * dir + (c[0] + c[1] * u + c[2] * u * u) * n;
  }
  Eigen::Vector2d Derivative(double s) const {
    const double u = 2 * s / len - 1;
    return dir + (c[1] + 2 * c[2] * u) * (2 / len) * n;
  }
};

// cell: the tag's cell size across this edge (px, from the neighbouring edges: the next edge
// inside the tag lies one such cell away, closer than the tag's mean cell on a tilted tag).
bool FitEdge(const cv::Mat& g, const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& centre,
             double cell, EdgeCurve* e) {
  e->a = a;
  e->len = (b - a).norm();
  e->dir = (b - a) / e->len;
  e->n = Eigen::Vector2d(-e->dir.y(), e->dir.x());
  if (e->n.dot(0.5 * (a + b) - centre) < 0) e->n = -e->n;
  const double h = std::min(0.4 * cell, 3.0), margin = std::max(2.0, 0.6 * cell);
  if (h < 1.0 || e->len - 2 * margin < 4) return false;
  // Which side is dark: the printed border is black inside the detection square on most
  // families, white on the reversed-border ones.
  double in = 0, out = 0;
  const Eigen::Vector2d mid = 0.5 * (a + b);
  if (!Bilinear(g, mid - h * e->n, &in) || !Bilinear(g, mid + h * e->n, &out) || in == out) return false;
  const double sign = out > in ? 1 : -1;
  std::vector<double> u, off;
  for (double s = margin; s <= e->len - margin + 1e-9; s += 1.0) {
    double o = 0;
    if (EdgeOffset(g, a + s * e->dir, e->n, h, sign, &o)) u.push_back(2 * s / e->len - 1), off.push_back(o);
  }
  std::vector<bool> keep(u.size(), true);
  for (int pass = 0; pass < 2; ++pass) {
    const int k = static_cast<int>(std::count(keep.begin(), keep.end(), true));
    if (k < 6) return false;
    Eigen::MatrixXd A(k, 3);
    Eigen::VectorXd y(k);
    for (size_t i = 0, r = 0; i < u.size(); ++i)
      if (keep[i]) A.row(r) << 1, u[i], u[i] * u[i], y[r++] = off[i];
    e->c = A.colPivHouseholderQr().solve(y);
    if (pass == 1) break;
    // Drop the points more than 4 robust σ (and 0.05 px) off the curve, then refit once.
    std::vector<double> res;
    for (size_t i = 0; i < u.size(); ++i) res.push_back(std::abs(off[i] - (e->c[0] + e->c[1] * u[i] + e->c[2] * u[i] * u[i])));
    std::vector<double> sorted = res;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double limit = std::max(0.05, 4 * 1.4826 * sorted[sorted.size() / 2]);
    for (size_t i = 0; i < u.size(); ++i) keep[i] = res[i] <= limit;
  }
  return true;
}

}  // namespace

bool RefineTagCorners(const cv::Mat& gray, int cells, std::array<Eigen::Vector2d, 4>* corners) {
  if (gray.type() != CV_8UC1 || gray.cols < 2 || gray.rows < 2 || cells < 1) return false;
  const std::array<Eigen::Vector2d, 4>& p = *corners;
  const Eigen::Vector2d centre = (p[0] + p[1] + p[2] + p[3]) / 4;
  double perimeter = 0;
  for (int k = 0; k < 4; ++k) perimeter += (p[(k + 1) % 4] - p[k]).norm();
  const double cell = perimeter / 4 / cells;
  std::array<EdgeCurve, 4> edge;  // edge k from corner k to corner k+1
  for (int k = 0; k < 4; ++k) {
    const double across = std::min((p[k] - p[(k + 3) % 4]).norm(), (p[(k + 2) % 4] - p[(k + 1) % 4]).norm()) / cells;
    if (!FitEdge(gray, p[k], p[(k + 1) % 4], centre, across, &edge[k])) return false;
  }
  std::array<Eigen::Vector2d, 4> out;
  for (int k = 0; k < 4; ++k) {
    // Corner k: the end of edge k−1 meets the start of edge k (Newton in the two arc parameters).
    const EdgeCurve& e0 = edge[(k + 3) % 4];
    const EdgeCurve& e1 = edge[k];
    double s0 = e0.len, s1 = 0;
    bool converged = false;
    for (int it = 0; it < 20 && !converged; ++it) {
      const Eigen::Vector2d f = e0.At(s0) - e1.At(s1);
      Eigen::Matrix2d j;
      j.col(0) = e0.Derivative(s0), j.col(1) = -e1.Derivative(s1);
      if (!(std::abs(j.determinant()) > 1e-6)) return false;
      const Eigen::Vector2d d = j.inverse() * f;
      s0 -= d[0], s1 -= d[1];
      converged = d.norm() < 1e-9;
    }
    if (!converged) return false;
    out[k] = e1.At(s1);
    if (!((out[k] - p[k]).norm() <= std::max(1.5, 0.3 * cell))) return false;
  }
  *corners = out;
  return true;
}

}  // namespace avs::calib
