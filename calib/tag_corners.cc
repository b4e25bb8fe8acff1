#include "calib/tag_corners.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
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

// The standard normal's distribution Φ and density φ at z: on [−8, 8], the cubic Hermite
// interpolants of both between nodes 1/64 apart (Φ' = φ, φ' = −zφ), kept as each interval's
// polynomial coefficients (one cache line an interval); their error is below 3e-10 on either,
// against a grey level's 1/255. Outside, Φ is 0 or 1 (Φ(−8) = 6e-16) and φ is 0. The bar fit
// spends most of its time here: std::erfc and std::exp cost ~20 ns each, a lookup a few ns.
class NormalTable {
 public:
  static const NormalTable& Get() {
    static const NormalTable table;
    return table;
  }
  // Φ(z), and φ(z) when density is given. NaN for a NaN z.
  double At(double z, double* density) const {
    const double t = (z + kRange) * kPerUnit;
    if (!(t > 0 && t < kIntervals)) {
      if (density) *density = 0;
      return t >= kIntervals ? 1.0 : z < 0 ? 0.0 : std::numeric_limits<double>::quiet_NaN();
    }
    const int j = static_cast<int>(t);
    const double f = t - j;
    const Interval& c = interval_[j];
    if (density) *density = ((c.pdf[3] * f + c.pdf[2]) * f + c.pdf[1]) * f + c.pdf[0];
    return ((c.cdf[3] * f + c.cdf[2]) * f + c.cdf[1]) * f + c.cdf[0];
  }

 private:
  static constexpr double kRange = 8, kPerUnit = 64;
  static constexpr int kIntervals = static_cast<int>(2 * kRange * kPerUnit);
  struct Interval {
    double cdf[4], pdf[4];  // coefficients of f⁰..f³, f the position in the interval (0..1)
  };
  // The cubic on [0, 1] with values y0, y1 and derivatives (per unit of f) d0, d1 at its ends.
  static void Hermite(double y0, double d0, double y1, double d1, double* c) {
    c[0] = y0, c[1] = d0, c[2] = 3 * (y1 - y0) - 2 * d0 - d1, c[3] = 2 * (y0 - y1) + d0 + d1;
  }
  NormalTable() {
    const auto cdf = [](double z) { return 0.5 * std::erfc(-z * 0.70710678118654752440); };
    const auto pdf = [](double z) { return 0.39894228040143267794 * std::exp(-0.5 * z * z); };
    const double h = 1 / kPerUnit;
    for (int j = 0; j < kIntervals; ++j) {
      const double z0 = -kRange + j * h, z1 = z0 + h;
      Hermite(cdf(z0), h * pdf(z0), cdf(z1), h * pdf(z1), interval_[j].cdf);
      Hermite(pdf(z0), -h * z0 * pdf(z0), pdf(z1), -h * z1 * pdf(z1), interval_[j].pdf);
    }
  }
  std::array<Interval, kIntervals> interval_;
};

}  // namespace

double TabulatedNormal(double z, double* density) { return NormalTable::Get().At(z, density); }

double BarProfile(const std::array<double, 6>& x, double tau, std::array<double, 6>* jacobian) {
  const double b = x[1], m = x[5], inv = 1 / x[4], z1 = (x[2] - tau) * inv, z2 = z1 - x[3] * inv;
  const NormalTable& phi = NormalTable::Get();
  if (!jacobian) return x[0] - b * (phi.At(z1, nullptr) - m * phi.At(z2, nullptr));
  double d1 = 0, d2 = 0;
  const double p1 = phi.At(z1, &d1), p2 = phi.At(z2, &d2), bs = b * inv;
  *jacobian = {1, -(p1 - m * p2), -bs * (d1 - m * d2), -bs * m * d2, bs * (d1 * z1 - m * d2 * z2), b * p2};
  return x[0] - b * (p1 - m * p2);
}

namespace {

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
// Levenberg-Marquardt on the normal equations, accumulated sample by sample (6 × 6).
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
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  Vec6 x;  // a, b, c, w, σ, m
  x << out, out - in, c0, w0, 0.8, 1.0;
  // The sum of squared residuals at y; with jtj, jtr: JᵀJ (upper triangle) and Jᵀr there.
  const auto cost = [&](const Vec6& y, Mat6* jtj, Vec6* jtr) {
    const std::array<double, 6> z = {y[0], y[1], y[2], y[3], y[4], y[5]};
    double sum = 0;
    if (!jtj) {
      for (int i = 0; i < k; ++i) {
        const double e = BarProfile(z, tau[i], nullptr) - v[i];
        sum += e * e;
      }
      return sum;
    }
    double h[21] = {}, g[6] = {};  // JᵀJ's upper triangle by columns, Jᵀr
    std::array<double, 6> j;
    for (int i = 0; i < k; ++i) {
      const double e = BarProfile(z, tau[i], &j) - v[i];
      sum += e * e;
      for (int col = 0, at = 0; col < 6; ++col) {
        g[col] += e * j[col];
        for (int row = 0; row <= col; ++row) h[at++] += j[row] * j[col];
      }
    }
    for (int col = 0, at = 0; col < 6; ++col) {
      (*jtr)[col] = g[col];
      for (int row = 0; row <= col; ++row) (*jtj)(row, col) = h[at++];
    }
    return sum;
  };
  Mat6 jtj, jtj_y;
  Vec6 jtr, jtr_y;
  double f = cost(x, &jtj, &jtr), lambda = 1e-3;
  for (int it = 0; it < 30; ++it) {
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Mat6 a = jtj.selfadjointView<Eigen::Upper>();
      a.diagonal() += lambda * jtj.diagonal().cwiseMax(1e-12);
      const Vec6 y = x - a.ldlt().solve(jtr);
      if (!(y[4] > 0.2 && y[4] < w0 && y[3] > 0.5 * w0 && y[3] < 1.5 * w0) || !y.allFinite()) {
        lambda *= 10;
        continue;
      }
      // With its normal equations at once (a trial is accepted more often than not), except for
      // the last: a step that moves the edge by less than 1e-5 px ends the fit if accepted.
      const double moved = std::abs(y[2] - x[2]);
      const bool last = moved < 1e-5;
      const double fy = last ? cost(y, nullptr, nullptr) : cost(y, &jtj_y, &jtr_y);
      if (fy < f) {
        x = y, f = fy, lambda = std::max(1e-7, lambda / 10), improved = true;
        if (last) it = 30;
        else jtj = jtj_y, jtr = jtr_y;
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
