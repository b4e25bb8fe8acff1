#pragma once
// Flags shared by several commands (gflags flags are global: each is defined once, in flags.cc).
#include <gflags/gflags.h>

DECLARE_string(head);
DECLARE_string(plans);
DECLARE_string(plan);
DECLARE_string(out);
DECLARE_string(json);
DECLARE_string(csv);
DECLARE_int32(threads);
DECLARE_uint64(seed);
DECLARE_string(dataset);
DECLARE_string(target);
DECLARE_string(progress);
DECLARE_string(as_built);
DECLARE_double(confidence);  // identify and check (identify once called it identify_confidence)
DECLARE_bool(allow_large);
// Design studies (avs design, avs optimize).
DECLARE_string(model);
DECLARE_string(mode);
DECLARE_string(steps);
DECLARE_int32(path_steps);
DECLARE_string(image_point);
DECLARE_int32(mc_samples);
DECLARE_string(mc_distribution);
DECLARE_double(mc_percentile);
