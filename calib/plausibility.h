#pragma once
// Warnings for identified values no built head can have (issue 16: a file whose lengths are in
// mm but say `units: m` is read 1000x too large, and the identification then "finds"
// dd[2L] = -5515 in with exit 0). Nothing here is a PASS/FAIL: the data are not refused, since
// a far target or a large head is possible; the user is told what cannot be a manufacturing
// error and where to look. What can be checked honestly from the result alone:
//  - a length error (dd, dr) or a mount's shift larger than the whole nominal head (its largest
//    link length or camera offset, at least kMinPlausibleScaleMm): an error is a small change
//    of a part, never bigger than the head it is part of;
//  - a target farther from the base than kMaxTargetDistanceRatio times that size: a tag board
//    that far away is a few pixels wide in any camera a head like this carries.
// Below those warnings, the checks of the noise model the identification's σ rest on (each
// makes it "not trusted": no PASS/FAIL): a given joint σ or a stated pose σ that the residuals
// contradict, and the pixel σ read from a sample the robust loss truncated.
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "model/head.h"

namespace avs::calib {

// A GIVEN joint-reading σ (`--joint_noise`) against the data. Stated too small (an encoder's
// resolution for its accuracy, backlash forgotten), it made the identification print σ that are
// too small: on random heads a σ given at half the truth gave RMS z 1.9 and 10 % of the measured
// errors beyond 3σ, at 1 % of it RMS z 6.5 and 19 % false PASS with tolerances at the truth
// (tests/calib/verdict_adversarial_test.cc). The data say so: under the given σ each frame's
// posterior joint offset δq̂_f has E[δq̂_f²] = λ_f·σ², λ_f = 1 − (its posterior variance)/σ² (the
// frame's share of the prior's redundancy), so T = Σ_f δq̂_f²/σ² ≈ Σ_f λ_f·χ²_1, which
// Satterthwaite's approximation makes c·χ²_ν, c = Σλ²/Σλ, ν = (Σλ)²/Σλ². T above its
// 1 − kJointNoiseFalseAlarm quantile means the readings scatter more than the given σ allows.
inline constexpr double kJointNoiseFalseAlarm = 1e-6;
// The largest T consistent with the given σ (infinity when the prior takes no redundancy).
double GivenJointNoiseLimit(double sum_lambda, double sum_lambda_squared);
// The same for residuals whitened by a stated σ (pose measurements: a tracker's datasheet σ
// below its real scatter made the positioner's σ 2x too small at half the truth, 11x at a tenth):
// Σ r² over them, with `redundancy` their share of the redundancy, is χ²_redundancy; the largest
// value at probability 1 − kJointNoiseFalseAlarm (infinity without redundancy).
double GivenSigmaLimit(double redundancy);

// The pixel σ from the inliers of a robust fit. The inliers are the corners with |r| ≤ c (the
// loss scale, px): a sample truncated at c. For Gaussian noise of σ per axis,
// E[|r|² | |r| ≤ c] = 2σ²·h, h = 1 − u·e^(−u)/(1 − e^(−u)), u = c²/(2σ²), so the plain
// s² = Σ|r|²/redundancy underestimates σ² by h: 0.6 px noise under the default 1 px Huber scale
// read as 0.44 px, 0.8 px as 0.47 px (tests/calib/verdict_adversarial_test.cc). Returns the σ
// with σ²·h(σ) = s² (σ²·h rises from 0 to c²/4 as σ grows); NaN when s² is so close to c²/4 that
// the noise is not below the loss scale (σ > 1.3·c): no σ can be read from the inliers then.
double UntruncatedPixelSigma(double truncated_sigma, double loss_scale);

inline constexpr double kMinPlausibleScaleMm = 10;
inline constexpr double kMaxTargetDistanceRatio = 1000;

// `link_errors`: 4 per link (dθ, dd, dr, dα; rad and mm), `mounts`: the identified link_from_camera
// of each camera. Each warning names the field ("dd[2L]", "mount[left]", "target") in mm.
std::vector<std::string> ImplausibleSizeWarnings(const Head& nominal, const Eigen::VectorXd& link_errors,
                                                 const std::vector<Eigen::Isometry3d>& mounts,
                                                 const Eigen::Isometry3d& base_from_target);

}  // namespace avs::calib
