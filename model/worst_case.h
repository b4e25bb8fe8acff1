#pragma once
// The worst sign combination of a linear error model in 3-D.
//
// Under the first-order model the depth error is E = Σ_k s_k·g_k with g_k = t_k·∂P/∂p_k (tolerance
// times sensitivity) and s_k = ±1 the unknown sign of error k. The largest |E| over all 2^n sign
// combinations is the farthest vertex of the zonotope Σ[−g_k, g_k]. A farthest vertex is a vertex,
// and in 3-D every vertex's sign pattern is that of a cell of the arrangement of the great circles
// {u : u·g_k = 0} on the sphere; every cell touches a crossing of two circles, u = g_j × g_k. So it
// suffices to visit each crossing and the (few) cells around it: O(n³) work, exact — not a bound.
#include <Eigen/Core>

namespace avs {

struct WorstSigns {
  double norm = 0;                         // max over signs of |Σ s_k g_k|
  Eigen::Vector3d error = Eigen::Vector3d::Zero();  // the maximising Σ s_k g_k
};

// generators: 3 × n (columns g_k). signs (optional) receives the maximising s (±1; +1 for
// generators that are zero).
WorstSigns MaxNormOverSigns(const Eigen::Matrix3Xd& generators, Eigen::VectorXd* signs = nullptr);

// Triangle-inequality bound Σ_k |g_k| (≥ the exact value); for reports that compare the two.
double SumOfNorms(const Eigen::Matrix3Xd& generators);

}  // namespace avs
