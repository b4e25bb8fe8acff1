#pragma once
// Flags shared by several commands (gflags flags are global: each is defined once, in flags.cc).
#include <gflags/gflags.h>

#include <string>
#include <vector>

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

namespace avs::app {

// The one parser of the key=value list flags (--steps, --optimize_steps, --joints, --joint_noise,
// --round_steps): "tilt=1,vergence=0.5" -> {tilt, 1}, {vergence, 0.5} in the order given. Empty
// items (",,") are skipped. Throws std::runtime_error "--FLAG: ..." for an item without '=', an
// empty key or value, and a key given twice, naming both items (issue 16: a typo is never
// ignored, and neither the first nor the last silently wins). `expected` says the form, e.g.
// "axis=step". The caller checks the keys and parses the values.
struct FlagItem {
  std::string key, value;
  std::string text;  // the item as typed, for messages
};
std::vector<FlagItem> ParseKeyValueFlag(const std::string& flag, const std::string& text, const std::string& expected);

}  // namespace avs::app
