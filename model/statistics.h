#pragma once
// Small statistics used by tolerance checks and requirements.
#include <cmath>
#include <stdexcept>

namespace avs {

// k with P(|Z| ≤ k) = confidence for a standard normal Z (1.96 for 0.95). Bisection on
// erf(k/√2) = confidence, monotone, to full double precision.
inline double TwoSidedNormalQuantile(double confidence) {
  if (!(confidence > 0 && confidence < 1)) throw std::invalid_argument("confidence must be in (0, 1)");
  double lo = 0, hi = 40;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (std::erf(mid / std::sqrt(2.0)) < confidence ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// Regularised lower incomplete gamma P(a, x) (Numerical Recipes' series / continued fraction).
inline double RegularizedGammaP(double a, double x) {
  if (x <= 0) return 0;
  const double lg = std::lgamma(a);
  if (x < a + 1) {
    double sum = 1 / a, term = sum;
    for (int n = 1; n < 1000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < 1e-16 * std::abs(sum)) break;
    }
    return sum * std::exp(-x + a * std::log(x) - lg);
  }
  double b = x + 1 - a, c = 1e300, d = 1 / b, h = d;
  for (int i = 1; i < 1000; ++i) {
    const double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < 1e-300) d = 1e-300;
    c = b + an / c;
    if (std::abs(c) < 1e-300) c = 1e-300;
    d = 1 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1) < 1e-16) break;
  }
  return 1 - std::exp(-x + a * std::log(x) - lg) * h;
}

// q with P(χ²_dof ≤ q) = probability; dof > 0 need not be an integer (Satterthwaite's
// approximations use fractional degrees of freedom). Bisection, monotone.
inline double ChiSquareQuantile(double dof, double probability) {
  if (!(probability > 0 && probability < 1)) throw std::invalid_argument("probability must be in (0, 1)");
  if (!(dof > 0)) throw std::invalid_argument("degrees of freedom must be > 0");
  double lo = 0, hi = 100 + 20 * dof;
  while (RegularizedGammaP(0.5 * dof, 0.5 * hi) < probability) hi *= 2;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (RegularizedGammaP(0.5 * dof, 0.5 * mid) < probability ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace avs
