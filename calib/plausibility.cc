#include "calib/plausibility.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "model/dh.h"
#include "model/statistics.h"

namespace avs::calib {

namespace {

const char* kUnitsHint =
    ": check the units of the observations or dataset (a file in mm that says `units: {length: m}` reads 1000x too "
    "large; one in m that says mm, 1000x too small)";

std::string Mm(double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.4g mm", v);
  return buf;
}

}  // namespace

std::vector<std::string> ImplausibleSizeWarnings(const Head& nominal, const Eigen::VectorXd& link_errors,
                                                 const std::vector<Eigen::Isometry3d>& mounts,
                                                 const Eigen::Isometry3d& base_from_target) {
  double size = 0;  // the largest length of the nominal head
  for (const Link& l : nominal.links()) size = std::max({size, std::abs(l.nominal.d), std::abs(l.nominal.r)});
  for (const Camera& c : nominal.cameras()) size = std::max(size, c.link_from_camera.translation().norm());
  const double scale = std::max(size, kMinPlausibleScaleMm);
  const std::string of_head = " is larger than the whole nominal head (its largest length is " + Mm(size) + ")";
  std::vector<std::string> out;
  for (int l = 0; l < nominal.num_links() && 4 * l + 3 < link_errors.size(); ++l)
    for (int k : {kD, kR}) {
      const double e = link_errors[4 * l + k];
      if (std::abs(e) > scale)
        out.push_back(std::string(DhErrorName(k)) + "[" + nominal.links()[l].name + "] = " + Mm(e) + of_head + kUnitsHint);
    }
  for (int c = 0; c < nominal.num_cameras() && c < static_cast<int>(mounts.size()); ++c) {
    const double shift = (mounts[c].translation() - nominal.cameras()[c].link_from_camera.translation()).norm();
    if (shift > scale)
      out.push_back("mount[" + nominal.cameras()[c].name + "] moved by " + Mm(shift) + of_head + kUnitsHint);
  }
  const double distance = base_from_target.translation().norm();
  if (distance > kMaxTargetDistanceRatio * scale)
    out.push_back("target: " + Mm(distance) + " from the base, more than " +
                  std::to_string(static_cast<int>(kMaxTargetDistanceRatio)) + " times the head's size (" + Mm(scale) +
                  ")" + kUnitsHint);
  return out;
}

double GivenJointNoiseLimit(double sum_lambda, double sum_lambda_squared) {
  if (!(sum_lambda > 1e-9 && sum_lambda_squared > 0)) return INFINITY;
  const double c = sum_lambda_squared / sum_lambda, dof = sum_lambda * sum_lambda / sum_lambda_squared;
  return c * ChiSquareQuantile(dof, 1 - kJointNoiseFalseAlarm);
}

double GivenSigmaLimit(double redundancy) {
  if (!(redundancy > 1e-9)) return INFINITY;
  return ChiSquareQuantile(redundancy, 1 - kJointNoiseFalseAlarm);
}

double UntruncatedPixelSigma(double s, double c) {
  // σ²·h(σ) with u = c²/(2σ²): (c²/2)·(1/u − 1/(e^u − 1)), decreasing in u from c²/4 (u → 0).
  auto second_moment = [c](double u) { return 0.5 * c * c * (1 / u - 1 / std::expm1(u)); };
  if (!(s > 0) || !(c > 0)) return s;
  if (s * s >= second_moment(0.3)) return NAN;  // σ ≥ 1.29·c
  double lo = 0.3, hi = 1e6;                      // in u: second_moment(lo) > s² > second_moment(hi)
  if (second_moment(hi) >= s * s) return s;       // no measurable truncation
  for (int i = 0; i < 200; ++i) {
    const double mid = std::sqrt(lo * hi);
    (second_moment(mid) > s * s ? lo : hi) = mid;
  }
  return c / std::sqrt(2 * std::sqrt(lo * hi));
}

}  // namespace avs::calib
