#pragma once
// Central finite differences of exact models, for derivative tests.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace avs::testing {

// The twist (translation; rotation), in the frame of t0, of the change from t_minus to t_plus
// over 2h: the central difference of T0⁻¹·T(p) at p.
inline Eigen::Matrix<double, 6, 1> CentralTwist(const Eigen::Isometry3d& t0,
                                                const Eigen::Isometry3d& t_plus,
                                                const Eigen::Isometry3d& t_minus, double h) {
  const Eigen::Matrix4d d = t0.matrix().inverse() * (t_plus.matrix() - t_minus.matrix()) / (2 * h);
  Eigen::Matrix<double, 6, 1> x;
  x << d(0, 3), d(1, 3), d(2, 3), d(2, 1), d(0, 2), d(1, 0);
  return x;
}

// Relative difference |a − b| / max(|b|, floor).
template <typename A, typename B>
double RelativeError(const A& a, const B& b, double floor = 1e-12) {
  return (a - b).norm() / std::max(b.norm(), floor);
}

}  // namespace avs::testing
