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

// The edge's offset along n from p where the cell inside the border cell has the OTHER colour
// (a data cell of the outside's colour): the border is then a bar one cell (w0 px) wide whose inner
// edge, of opposite sign, is a cell away, and its blur takes gradient off the inner side of
// EdgeOffset's window: the centroid moves outwards (measured on renders: +0.06 px at 2.5-3 px
// cells, +0.03 px at 3-3.5 px, +0.01 px at 3.5-4 px; at most +0.007 px where the inside cell has
// the border's colour). Here the profile across both edges is fitted by least squares:
//   v(τ) = a − b·(Φ((c − τ)/σ) − m·Φ((c − w − τ)/σ)),
// level a, contrast b (its sign the border's), outer edge c, bar width w, blur σ, and m the inner
// edge's share of the contrast (1 away from the data cell's ends, less beside a neighbouring cell
// of the border's colour: a separable blur makes that exact). Started from the centroid's c0.
bool BarEdgeOffset(const cv::Mat& g, const Eigen::Vector2d& p, const Eigen::Vector2d& n, double w0, double c0,
                   double* offset) {
  // Half a cell beyond either edge (no further: a cell beyond the inner edge another may start).
  const double r = std::min(0.5 * w0, 2.0), step = 0.25;
  std::vector<double> tau, v;
  for (double t = c0 - w0 - r; t <= c0 + r + 1e-9; t += step) {
    double x = 0;
    if (!Bilinear(g, p + t * n, &x)) return false;
    tau.push_back(t), v.push_back(x);
  }
  const int k = static_cast<int>(tau.size());
  double out = 0, in = 0;
  if (!Bilinear(g, p + (c0 + r) * n, &out) || !Bilinear(g, p + (c0 - 0.5 * w0) * n, &in)) return false;
  Eigen::Matrix<double, 6, 1> x;  // a, b, c, w, σ, m
  x << out, out - in, c0, w0, 0.8, 1.0;
  constexpr double kInvSqrt2 = 0.70710678118654752440, kInvSqrt2Pi = 0.39894228040143267794;
  const auto cost = [&](const Eigen::Matrix<double, 6, 1>& y, Eigen::MatrixXd* jac, Eigen::VectorXd* res) {
    double sum = 0;
    for (int i = 0; i < k; ++i) {
      const double z1 = (y[2] - tau[i]) / y[4], z2 = (y[2] - y[3] - tau[i]) / y[4];
      const double p1 = 0.5 * std::erfc(-z1 * kInvSqrt2), p2 = 0.5 * std::erfc(-z2 * kInvSqrt2);
      const double e = y[0] - y[1] * (p1 - y[5] * p2) - v[i];
      sum += e * e;
      if (res) (*res)[i] = e;
      if (jac) {  // the Gaussian densities only for the Jacobian (erfc and exp are most of the fit's time)
        const double d1 = kInvSqrt2Pi * std::exp(-0.5 * z1 * z1), d2 = kInvSqrt2Pi * std::exp(-0.5 * z2 * z2);
        jac->row(i) << 1, -(p1 - y[5] * p2), -y[1] * (d1 - y[5] * d2) / y[4], -y[1] * y[5] * d2 / y[4],
            y[1] * (d1 * z1 - y[5] * d2 * z2) / y[4], y[1] * p2;
      }
    }
    return sum;
  };
  Eigen::MatrixXd jac(k, 6), jac_y(k, 6);
  Eigen::VectorXd res(k), res_y(k);
  double f = cost(x, &jac, &res), lambda = 1e-3;
  for (int it = 0; it < 30; ++it) {
    const Eigen::Matrix<double, 6, 6> jtj = jac.transpose() * jac;
    const Eigen::Matrix<double, 6, 1> jtr = jac.transpose() * res;
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Eigen::Matrix<double, 6, 6> a = jtj;
      a.diagonal() += lambda * jtj.diagonal().cwiseMax(1e-12);
      const Eigen::Matrix<double, 6, 1> y = x - a.ldlt().solve(jtr);
      if (!(y[4] > 0.2 && y[4] < w0 && y[3] > 0.5 * w0 && y[3] < 1.5 * w0) || !y.allFinite()) {
        lambda *= 10;
        continue;
      }
      // With its Jacobian at once: a trial is accepted more often than not, and the accepted
      // point's Jacobian was computed a second time (the same numbers).
      const double fy = cost(y, &jac_y, &res_y);
      if (fy < f) {
        const double moved = std::abs(y[2] - x[2]);
        x = y, f = fy, jac.swap(jac_y), res.swap(res_y), lambda = std::max(1e-7, lambda / 10), improved = true;
        if (moved < 1e-5) it = 30;
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;
  }
  if (!(std::abs(x[2] - c0) < 0.5 * w0) || !(x[5] > -0.2 && x[5] < 1.3)) return false;
  *offset = x[2];
  return true;
}

}  // namespace

bool EdgePoint(const cv::Mat& g, const Eigen::Vector2d& p, const Eigen::Vector2d& dir, const Eigen::Vector2d& n,
               const Eigen::Vector2d& q, double cell, double h, double sign, double level, double in,
               Eigen::Vector2d* point) {
  // Measured along q, in px along q; cos: normal distance per px along q.
  const double cos = q.dot(n);
  if (!(cos > 0.2)) return false;
  double o = 0;
  if (!EdgeOffset(g, p, q, h / cos, sign, &o)) return false;
  // The cell inside the border cell, here and half a cell either way along the edge: if any has
  // the outside's colour, a second edge lies a cell in (BarEdgeOffset). Only where that edge is
  // within 4 px of the window (its blur reaches it; further away the bar fit only adds noise).
  bool bar = false;
  for (double along : {-0.5, 0.0, 0.5}) {
    if (cell - h >= 4) break;
    double x = 0;
    if (!Bilinear(g, p + along * cell * dir + (o - 1.5 * cell / cos) * q, &x)) return false;
    bar = bar || (x - level) * (in - level) <= 0;
  }
  if (bar && !BarEdgeOffset(g, p, q, cell / cos, o, &o)) return false;
  *point = p + o * q;
  return true;
}

namespace {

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

// cell: the tag's cell size across this edge (px, from the neighbouring edges; it sets the window
// and the margin). across_a, across_b: the cell across the edge at a and at b (normal distance);
// q_a, q_b: the neighbouring edges' directions at a and at b, outwards (the grid lines there).
bool FitEdge(const cv::Mat& g, const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& centre,
             double cell, double across_a, double across_b, const Eigen::Vector2d& q_a, const Eigen::Vector2d& q_b,
             EdgeCurve* e) {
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
  const double level = 0.5 * (in + out);
  for (double s = margin; s <= e->len - margin + 1e-9; s += 1.0) {
    const double across = across_a + (across_b - across_a) * s / e->len;
    const Eigen::Vector2d q = ((1 - s / e->len) * q_a + (s / e->len) * q_b).normalized();
    Eigen::Vector2d x;
    if (EdgePoint(g, a + s * e->dir, e->dir, e->n, q, across, h, sign, level, in, &x))
      u.push_back(2 * (x - a).dot(e->dir) / e->len - 1), off.push_back((x - a).dot(e->n));
  }
  std::vector<bool> keep(u.size(), true);
  for (int pass = 0; pass < 2; ++pass) {
    const int k = static_cast<int>(std::count(keep.begin(), keep.end(), true));
    if (k < 6) return false;
    Eigen::MatrixXd A(k, 3);
    Eigen::VectorXd y(k);
    for (size_t i = 0, r = 0; i < u.size(); ++i)
      if (keep[i]) {
        A.row(r) << 1, u[i], u[i] * u[i];
        y[r++] = off[i];
      }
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
    // The cell across the edge at either end: the distance of the opposite edge's corners from
    // this edge's line (the neighbouring edges' lengths overstate it on a sheared tag).
    const Eigen::Vector2d d = (p[(k + 1) % 4] - p[k]).normalized();
    const auto distance = [&](const Eigen::Vector2d& q) { return std::abs(d.x() * (q - p[k]).y() - d.y() * (q - p[k]).x()); };
    if (!FitEdge(gray, p[k], p[(k + 1) % 4], centre, across, distance(p[(k + 3) % 4]) / cells,
                 distance(p[(k + 2) % 4]) / cells, (p[k] - p[(k + 3) % 4]).normalized(),
                 (p[(k + 1) % 4] - p[(k + 2) % 4]).normalized(), &edge[k]))
      return false;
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
