#pragma once
// Standard Denavit-Hartenberg link transform of the paper's eq. 1 and its derivatives.
//
//   A(θ, d, r, α) = Rot_z(θ) · Trans_z(d) · Trans_x(r) · Rot_x(α)
//
// Every per-link parameter or error vector in avs has the order of that product:
//   index 0: θ  (rad)   rotation about z_{i-1}; the joint variable of a revolute joint
//   index 1: d  (mm)    offset along z_{i-1};  the joint variable of a prismatic joint
//   index 2: r  (mm)    length along x_i (the paper's r, often called a)
//   index 3: α  (rad)   twist about x_i
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>

namespace avs {

enum DhIndex : int { kTheta = 0, kD = 1, kR = 2, kAlpha = 3 };
inline constexpr int kDhParameters = 4;

// Short labels in the order above, for reports: "dtheta", "dd", "dr", "dalpha".
const char* DhErrorName(int index);
// True for θ and α (errors measured as angles).
inline bool DhIsAngular(int index) { return index == kTheta || index == kAlpha; }

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6x4d = Eigen::Matrix<double, 6, 4>;

struct DhParameters {
  double theta = 0;  // rad
  double d = 0;      // mm
  double r = 0;      // mm
  double alpha = 0;  // rad
  double operator[](int i) const { return std::array<double, 4>{theta, d, r, alpha}[i]; }
};

// Eq. 1 from the cosines and sines of θ and α, for callers that keep them (ForwardKinematics
// reuses cos α, sin α in the Jacobian). The one place the matrix is written.
template <typename T>
Eigen::Matrix<T, 4, 4> DhMatrixFromCosSin(const T& ct, const T& st, const T& d, const T& r, const T& ca,
                                          const T& sa) {
  Eigen::Matrix<T, 4, 4> a;
  a << ct, -st * ca, st * sa, r * ct,  //
      st, ct * ca, -ct * sa, r * st,   //
      T(0), sa, ca, d,                 //
      T(0), T(0), T(0), T(1);
  return a;
}

// Eq. 1. Templated on the scalar so Ceres' autodiff can use the same formula.
template <typename T>
Eigen::Matrix<T, 4, 4> DhMatrix(const T& theta, const T& d, const T& r, const T& alpha) {
  using std::cos;
  using std::sin;
  return DhMatrixFromCosSin<T>(cos(theta), sin(theta), d, r, cos(alpha), sin(alpha));
}

// Eq. 1 as a rigid transform (frame i-1 from frame i).
Eigen::Isometry3d DhTransform(const DhParameters& p);

// ∂A/∂p for p = θ, d, r, α: eq. 9-12 (eq. 9's entry (2,3) corrected to sθ·sα, see ERRATA).
Eigen::Matrix4d DhPartial(const DhParameters& p, int index);

// The differential transformation δA = A⁻¹·∂A/∂p per unit of each parameter, written as a
// twist (translation; rotation) in frame i: the columns of eq. 13-17 as corrected in ERRATA:
//   dθ: translation k1 = (0, r·cα, −r·sα), rotation k2 = (0, sα, cα)
//   dd: translation k2                   , rotation 0
//   dr: translation k3 = (1, 0, 0)       , rotation 0
//   dα: translation 0                    , rotation k3
// Exact at any parameter values (eq. 7 is linear in ∂A), not only at the nominal ones.
Matrix6x4d DhLocalTwists(const DhParameters& p);
// The same from r, cos α and sin α (the only parameters it depends on), for callers that have them.
Matrix6x4d DhLocalTwists(double r, double cos_alpha, double sin_alpha);

// Skew-symmetric matrix [v]× with [v]×·w = v × w.
inline Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

}  // namespace avs
