#pragma once
// --joints name=value,... (the head file's units): a joint configuration, shared by `avs
// kinematics` and `avs export cameras` (camera-pair extrinsics at that configuration).
#include <gflags/gflags.h>

#include <Eigen/Core>

#include "model/io/head_file.h"

DECLARE_string(joints);

namespace avs::app {

// Joints not listed are at mid-range; a name given twice, an unknown joint, a value that is not a
// number or outside the joint's limits is an error (std::runtime_error).
Eigen::VectorXd ParseJointsFlag(const io::HeadFile& hf);

}  // namespace avs::app
