#include "model/worst_case.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace avs {

double SumOfNorms(const Eigen::Matrix3Xd& g) {
  double s = 0;
  for (int k = 0; k < g.cols(); ++k) s += g.col(k).norm();
  return s;
}

namespace {

constexpr double kTie = 1e-12;  // relative: u·g_m within kTie·|g_m| of 0 counts as on the circle

// Candidates are compared by |E|² from the search's running sums; those within rounding of the
// one kept are compared again by |E|² of one product over the merged generators, the first found
// winning an exact tie. So E and −E, a vertex met again at another corner of its cell and mirror
// vertices of a symmetric head keep the signs found first (the order of the crossings is fixed):
// which of them is kept matters to the exact and eq20 models, which evaluate the signs.
constexpr double kSameNorm2 = 1e-12;

struct Best {
  double kept_norm2 = -1;   // |E|² of the candidate kept, running sums (−1: none yet)
  double exact_norm2 = -1;  // the same as one product
};

// Considers the candidate E = (ex, ey, ez): tied generators take tied_sign(m), the others the
// sign of u·g_m (ws->dot).
template <typename TiedSign>
void Consider(int n, double ex, double ey, double ez, const TiedSign& tied_sign, WorstSignsWorkspace* ws,
              Best* best) {
  const double n2 = ex * ex + ey * ey + ez * ez;
  if (!(n2 >= best->kept_norm2 - kSameNorm2 * std::abs(best->kept_norm2))) return;
  for (int m = 0; m < n; ++m) {
    const double t = tied_sign(m);
    ws->candidate[m] = t != 0 ? t : (ws->dot[m] > 0 ? 1 : -1);
  }
  const Eigen::Vector3d e = ws->merged * ws->candidate;
  const double exact = e.squaredNorm();
  if (!(exact > best->exact_norm2)) return;
  best->kept_norm2 = n2;
  best->exact_norm2 = exact;
  ws->best_signs.swap(ws->candidate);
}

// Where three or more circles cross at u: the cells around u are the directions u + ε·w, w in
// the tangent plane, which the tied generators split into sectors at the lines w·g_m = 0.
void ConsiderSectors(int n, int j, const Eigen::Vector3d& u, double sx, double sy, double sz,
                     WorstSignsWorkspace* ws, Best* best) {
  const double *gx = ws->x.data(), *gy = ws->y.data(), *gz = ws->z.data();
  ws->tied.clear();
  for (int m = 0; m < n; ++m)
    if (std::abs(ws->dot[m]) <= ws->tie[m]) ws->tied.push_back(m);
  Eigen::Vector3d e1 = Eigen::Vector3d(gx[j], gy[j], gz[j]) / ws->norm[j];
  e1 -= u * u.dot(e1);
  e1.normalize();
  const Eigen::Vector3d e2 = u.cross(e1);
  ws->boundaries.clear();
  for (int m : ws->tied) {
    const Eigen::Vector3d gm(gx[m], gy[m], gz[m]);
    double b = std::atan2(e2.dot(gm), e1.dot(gm)) + M_PI / 2;
    b = std::fmod(b + 4 * M_PI, 2 * M_PI);
    ws->boundaries.push_back(b);
    ws->boundaries.push_back(std::fmod(b + M_PI, 2 * M_PI));
  }
  std::sort(ws->boundaries.begin(), ws->boundaries.end());
  const int nb = static_cast<int>(ws->boundaries.size());
  for (int b = 0; b < nb; ++b) {
    const double lo = ws->boundaries[b];
    const double hi = b + 1 < nb ? ws->boundaries[b + 1] : ws->boundaries[0] + 2 * M_PI;
    if (hi - lo <= 0) continue;
    const double mid = 0.5 * (lo + hi);
    const Eigen::Vector3d w = std::cos(mid) * e1 + std::sin(mid) * e2;
    double ex = sx, ey = sy, ez = sz;
    for (int m : ws->tied) {
      const double s = w.x() * gx[m] + w.y() * gy[m] + w.z() * gz[m] >= 0 ? 1 : -1;
      ws->signs[m] = s;
      ex += s * gx[m], ey += s * gy[m], ez += s * gz[m];
    }
    Consider(
        n, ex, ey, ez, [&](int m) { return std::abs(ws->dot[m]) <= ws->tie[m] ? ws->signs[m] : 0.0; }, ws, best);
  }
}

// Four lanes of doubles (GCC/Clang vector extensions: SSE2 pairs by default; the search is also
// compiled for AVX2 and picked at load time where GCC can). Lanes are summed in the same order
// whichever is used, so the result does not depend on the machine. Not under ThreadSanitizer:
// target_clones picks the version in an ifunc resolver that the dynamic loader runs before the
// TSan runtime is initialised, and the instrumented resolver crashes the test binary at load.
typedef double Lanes __attribute__((vector_size(32)));
typedef long long LaneMask __attribute__((vector_size(32)));
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && \
    !defined(__SANITIZE_THREAD__)
#define AVS_CLONE_FOR_AVX2 __attribute__((target_clones("avx2", "default")))
#else
#define AVS_CLONE_FOR_AVX2
#endif

// The search over the n merged (pairwise non-parallel, non-zero) generators in ws->x, y, z
// (padded to a multiple of 4 with zero generators whose tie thresholds are −1: never on a circle).
AVS_CLONE_FOR_AVX2 void SearchDistinct(int n, WorstSignsWorkspace* ws, Best* best) {
  const double *gx = ws->x.data(), *gy = ws->y.data(), *gz = ws->z.data();
  const double *norm = ws->norm.data(), *tie2 = ws->tie2.data();
  double* dot = ws->dot.data();
  const int padded = (n + 3) & ~3;
  const Lanes plus = {1, 1, 1, 1}, minus = {-1, -1, -1, -1};
  ws->visited.clear();
  bool any_crossing = false;
  for (int j = 0; j < n; ++j) {
    for (int k = j + 1; k < n; ++k) {
      // u = g_j × g_k unnormalised: the signs of u·g_m do not need |u|, and the tie test
      // |u·g_m| ≤ kTie·|g_m|·|u| is taken squared, so the usual crossing needs no root.
      const double cx = gy[j] * gz[k] - gz[j] * gy[k], cy = gz[j] * gx[k] - gx[j] * gz[k],
                   cz = gx[j] * gy[k] - gy[j] * gx[k];
      const double un2 = (cx * cx + cy * cy) + cz * cz;
      const double parallel = kTie * norm[j] * norm[k];
      if (!(un2 > parallel * parallel)) continue;  // parallel pair: no crossing
      any_crossing = true;
      // The sum of the generators off the crossing, once (their signs are those of u·g_m).
      const Lanes ux = {cx, cx, cx, cx}, uy = {cy, cy, cy, cy}, uz = {cz, cz, cz, cz},
                  scale = {un2, un2, un2, un2};
      Lanes ax = {0, 0, 0, 0}, ay = ax, az = ax;
      LaneMask count = {0, 0, 0, 0};
      for (int m = 0; m < padded; m += 4) {
        Lanes x, y, z, t;
        std::memcpy(&x, gx + m, sizeof x), std::memcpy(&y, gy + m, sizeof y);
        std::memcpy(&z, gz + m, sizeof z), std::memcpy(&t, tie2 + m, sizeof t);
        const Lanes d = ux * x + uy * y + uz * z;
        std::memcpy(dot + m, &d, sizeof d);
        const LaneMask on = d * d <= t * scale;
        const LaneMask positive = d > 0;
        const Lanes s = (Lanes)((((LaneMask)plus & positive) | ((LaneMask)minus & ~positive)) & ~on);
        ax += s * x, ay += s * y, az += s * z;
        count -= on;
      }
      const double sx = (ax[0] + ax[1]) + (ax[2] + ax[3]), sy = (ay[0] + ay[1]) + (ay[2] + ay[3]),
                   sz = (az[0] + az[1]) + (az[2] + az[3]);
      const long long tied = (count[0] + count[1]) + (count[2] + count[3]);
      auto on = [&](int m) { return dot[m] * dot[m] <= tie2[m] * un2; };
      // The usual crossing: only g_j and g_k on it, and not (nearly) perpendicular, where the
      // order of the sectors by angle is rounding noise that only ConsiderSectors reproduces.
      const double jk = gx[j] * gx[k] + gy[j] * gy[k] + gz[j] * gz[k];
      if (tied == 2 && on(j) && on(k) && std::abs(jk) > 1e-6 * norm[j] * norm[k]) {
        // Two circles: the four cells are the four sign pairs of (s_j, s_k), taken in the order
        // of the sectors by angle about u from g_j (as ConsiderSectors would), so that of equal
        // maxima (E and −E when the others sum to zero) the same one comes first.
        static constexpr double kOrder[2][4][2] = {{{1, 1}, {-1, 1}, {-1, -1}, {1, -1}},
                                                   {{-1, 1}, {-1, -1}, {1, -1}, {1, 1}}};
        const int acute = jk > 0;
        for (const auto& ab : kOrder[acute]) {
          const double a = ab[0], b = ab[1];
          Consider(
              n, sx + a * gx[j] + b * gx[k], sy + a * gy[j] + b * gy[k], sz + a * gz[j] + b * gz[k],
              [&](int m) { return m == j ? a : m == k ? b : 0.0; }, ws, best);
        }
        continue;
      }
      if (n <= 64) {
        // Three or more circles through u are met again from every pair among them: visit the
        // crossing once per set of tied generators (the same set gives the same cells).
        uint64_t set = 0;
        for (int m = 0; m < n; ++m)
          if (on(m)) set |= uint64_t{1} << m;
        if (std::find(ws->visited.begin(), ws->visited.end(), set) != ws->visited.end()) continue;
        ws->visited.push_back(set);
      }
      const double un = std::sqrt(un2);
      for (int m = 0; m < n; ++m) dot[m] /= un;  // u·g_m for the unit u, as ConsiderSectors expects
      ConsiderSectors(n, j, Eigen::Vector3d(cx, cy, cz) / un, sx, sy, sz, ws, best);
    }
  }
  if (!any_crossing && n > 0) {
    // All generators are parallel (rank ≤ 1): align every one with the first.
    double ex = 0, ey = 0, ez = 0;
    for (int m = 0; m < n; ++m) {
      dot[m] = gx[m] * gx[0] + gy[m] * gy[0] + gz[m] * gz[0] >= 0 ? 1 : -1;
      ex += dot[m] * gx[m], ey += dot[m] * gy[m], ez += dot[m] * gz[m];
    }
    Consider(n, ex, ey, ez, [](int) { return 0.0; }, ws, best);
  }
}

}  // namespace

WorstSigns MaxNormOverSigns(const Eigen::Matrix3Xd& g, Eigen::VectorXd* signs_out) {
  WorstSignsWorkspace ws;
  return MaxNormOverSigns(g, signs_out, &ws);
}

// Parallel generators act as one (their best signs align them), and zero ones not at all:
// merge them first, which keeps the answer exact and shrinks the O(n³) search.
WorstSigns MaxNormOverSigns(const Eigen::Matrix3Xd& g, Eigen::VectorXd* signs_out, WorstSignsWorkspace* ws) {
  const int n = static_cast<int>(g.cols());
  ws->group.assign(n, -1);
  ws->orient.assign(n, 1);
  const size_t padded = (n + 3) & ~3;
  for (std::vector<double>* v : {&ws->x, &ws->y, &ws->z, &ws->norm, &ws->tie, &ws->tie2, &ws->dot, &ws->signs})
    v->resize(padded);
  int m = 0;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d gk = g.col(k);
    const double nk = gk.norm();
    if (nk == 0) continue;
    for (int j = 0; j < m; ++j) {
      const Eigen::Vector3d mj(ws->x[j], ws->y[j], ws->z[j]);
      if (gk.cross(mj).norm() <= 1e-12 * nk * mj.norm()) {
        ws->group[k] = j;
        ws->orient[k] = gk.dot(mj) >= 0 ? 1 : -1;
        const Eigen::Vector3d sum = mj + ws->orient[k] * gk;
        ws->x[j] = sum.x(), ws->y[j] = sum.y(), ws->z[j] = sum.z();
        break;
      }
    }
    if (ws->group[k] < 0) {
      ws->group[k] = m;
      ws->x[m] = gk.x(), ws->y[m] = gk.y(), ws->z[m] = gk.z();
      ++m;
    }
  }
  for (int j = 0; j < m; ++j) {
    ws->norm[j] = Eigen::Vector3d(ws->x[j], ws->y[j], ws->z[j]).norm();
    ws->tie[j] = kTie * ws->norm[j];
    ws->tie2[j] = ws->tie[j] * ws->tie[j];
  }
  for (size_t j = m; j < padded; ++j) ws->x[j] = ws->y[j] = ws->z[j] = ws->norm[j] = 0, ws->tie[j] = ws->tie2[j] = -1;
  ws->merged.resize(3, m);
  for (int j = 0; j < m; ++j) ws->merged.col(j) = Eigen::Vector3d(ws->x[j], ws->y[j], ws->z[j]);
  ws->candidate = ws->best_signs = Eigen::VectorXd::Ones(m);
  Best best;
  SearchDistinct(m, ws, &best);
  WorstSigns out;
  if (best.exact_norm2 >= 0) {
    out.error = ws->merged * ws->best_signs;
    out.norm = std::sqrt(out.error.squaredNorm());
  }
  if (signs_out) {
    signs_out->resize(n);
    for (int k = 0; k < n; ++k)
      (*signs_out)[k] = ws->group[k] < 0 ? 1.0 : ws->orient[k] * ws->best_signs[ws->group[k]];
    out.error = g * (*signs_out);
  }
  return out;
}

}  // namespace avs
