#pragma once
// The worst-sign search as it was before issue 15 (atan2, a sort and sin/cos at every crossing,
// every candidate re-summed): kept for tests only, as the reference the fast search in
// model/worst_case.cc must reproduce (same maxima to rounding).
#include <Eigen/Core>

#include "model/worst_case.h"

namespace avs::testing {

WorstSigns ReferenceMaxNormOverSigns(const Eigen::Matrix3Xd& generators, Eigen::VectorXd* signs = nullptr);

}  // namespace avs::testing
