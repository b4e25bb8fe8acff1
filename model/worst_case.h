#pragma once
// The worst sign combination of a linear error model in 3-D.
//
// Under the first-order model the depth error is E = Σ_k s_k·g_k with g_k = t_k·∂P/∂p_k (tolerance
// times sensitivity) and s_k = ±1 the unknown sign of error k. The largest |E| over all 2^n sign
// combinations is the farthest vertex of the zonotope Σ[−g_k, g_k]. A farthest vertex is a vertex,
// and in 3-D every vertex's sign pattern is that of a cell of the arrangement of the great circles
// {u : u·g_k = 0} on the sphere; every cell touches a crossing of two circles, u = g_j × g_k. So it
// suffices to visit each crossing and the (few) cells around it: O(n³) work, exact — not a bound.
//
// At a crossing where only g_j and g_k vanish (the usual case) the four cells around it are the
// four sign pairs of (s_j, s_k), the other signs being those of u·g_m: the sum of the others is
// formed once and the four candidates are S ± g_j ± g_k, no trigonometry. Where three or more
// circles cross (coplanar generators: TRICLOPS has many) the cells are the sectors between the
// tied generators' lines in the tangent plane, found by angle, once per set of tied generators.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace avs {

struct WorstSigns {
  double norm = 0;                         // max over signs of |Σ s_k g_k|
  Eigen::Vector3d error = Eigen::Vector3d::Zero();  // the maximising Σ s_k g_k
};

// Buffers of the search, reused between calls (one per thread): a sweep makes one call per
// configuration and should not allocate in it.
struct WorstSignsWorkspace {
  std::vector<int> group;                       // merged generator of each input one (−1: zero)
  std::vector<double> orient;                   // ±1 relative to its merged generator
  std::vector<double> x, y, z, norm, tie, tie2;  // merged generators (structure of arrays)
  std::vector<double> dot, signs;               // per merged generator
  std::vector<int> tied;
  std::vector<uint64_t> visited;                // sets of tied generators already searched
  std::vector<double> boundaries;
  Eigen::Matrix3Xd merged;                      // the merged generators as columns
  Eigen::VectorXd candidate, best_signs;        // signs of the merged generators
};

// generators: 3 × n (columns g_k). signs (optional) receives the maximising s (±1; +1 for
// generators that are zero).
WorstSigns MaxNormOverSigns(const Eigen::Matrix3Xd& generators, Eigen::VectorXd* signs = nullptr);
WorstSigns MaxNormOverSigns(const Eigen::Matrix3Xd& generators, Eigen::VectorXd* signs,
                            WorstSignsWorkspace* workspace);

// Triangle-inequality bound Σ_k |g_k| (≥ the exact value); for reports that compare the two.
double SumOfNorms(const Eigen::Matrix3Xd& generators);

}  // namespace avs
