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

}  // namespace avs
