#pragma once
// What `avs identify` and `avs calibrate` share (apps/cmd_identify.cc): the identification's
// options from identify's flags, and the as-built head file written from a result.
#include <string>

#include "calib/identify.h"
#include "calib/identify_input.h"
#include "model/io/atomic_file.h"

namespace avs::app {

// --loss, --loss_scale, --jacobian, --gauge, --estimate_intrinsics, --assumed_pixel_noise,
// --max_iterations, --threads, --joint_noise. Throws std::runtime_error naming a bad flag.
IdentifyOptions IdentifyOptionsFromFlags(const Head& head);

// Stages --out (the dataset's head file with the as-built block: link errors, mounts, target,
// intrinsics with σ) and commits every staged output.
void WriteAsBuiltHead(const IdentificationResult& r, const IdentificationInput& input, const std::string& command,
                      io::OutputSet* outputs);

}  // namespace avs::app
