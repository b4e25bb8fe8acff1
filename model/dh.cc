#include "model/dh.h"

namespace avs {

const char* DhErrorName(int index) {
  static const char* kNames[] = {"dtheta", "dd", "dr", "dalpha"};
  return (index >= 0 && index < 4) ? kNames[index] : "?";
}

Eigen::Isometry3d DhTransform(const DhParameters& p) {
  Eigen::Isometry3d t;
  t.matrix() = DhMatrix(p.theta, p.d, p.r, p.alpha);
  return t;
}

Eigen::Matrix4d DhPartial(const DhParameters& p, int index) {
  const double ct = std::cos(p.theta), st = std::sin(p.theta);
  const double ca = std::cos(p.alpha), sa = std::sin(p.alpha);
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  switch (index) {
    case kTheta:  // eq. 9, corrected
      m << -st, -ct * ca, ct * sa, -p.r * st,  //
          ct, -st * ca, st * sa, p.r * ct,     //
          0, 0, 0, 0,                          //
          0, 0, 0, 0;
      break;
    case kD:  // eq. 12
      m(2, 3) = 1;
      break;
    case kR:  // eq. 11
      m(0, 3) = ct;
      m(1, 3) = st;
      break;
    case kAlpha:  // eq. 10
      m << 0, st * sa, st * ca, 0,  //
          0, -ct * sa, -ct * ca, 0,  //
          0, ca, -sa, 0,             //
          0, 0, 0, 0;
      break;
    default:
      break;
  }
  return m;
}

Matrix6x4d DhLocalTwists(const DhParameters& p) {
  return DhLocalTwists(p.r, std::cos(p.alpha), std::sin(p.alpha));
}

Matrix6x4d DhLocalTwists(double r, double ca, double sa) {
  Matrix6x4d j = Matrix6x4d::Zero();
  // dθ
  j(1, kTheta) = r * ca;
  j(2, kTheta) = -r * sa;
  j(4, kTheta) = sa;
  j(5, kTheta) = ca;
  // dd
  j(1, kD) = sa;
  j(2, kD) = ca;
  // dr
  j(0, kR) = 1;
  // dα
  j(3, kAlpha) = 1;
  return j;
}

}  // namespace avs
