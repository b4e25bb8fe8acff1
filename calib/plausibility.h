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
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "model/head.h"

namespace avs::calib {

inline constexpr double kMinPlausibleScaleMm = 10;
inline constexpr double kMaxTargetDistanceRatio = 1000;

// `link_errors`: 4 per link (dθ, dd, dr, dα; rad and mm), `mounts`: the identified link_from_camera
// of each camera. Each warning names the field ("dd[2L]", "mount[left]", "target") in mm.
std::vector<std::string> ImplausibleSizeWarnings(const Head& nominal, const Eigen::VectorXd& link_errors,
                                                 const std::vector<Eigen::Isometry3d>& mounts,
                                                 const Eigen::Isometry3d& base_from_target);

}  // namespace avs::calib
