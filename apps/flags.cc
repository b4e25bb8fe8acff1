#include "apps/flags.h"

#include <sstream>
#include <stdexcept>

DEFINE_string(head, "", "head file (YAML), e.g. datasets/heads/triclops.yaml");
DEFINE_string(plans, "", "tolerance-plan file (YAML), e.g. datasets/plans/triclops-table1.yaml");
DEFINE_string(plan, "",
              "name of one plan in --plans; may be left empty when the file holds a single plan (design: "
              "empty studies every plan; optimize: empty takes the first plan with a free feature)");
DEFINE_string(out, "",
              "where to write the command's result: identify, the as-built head file; optimize, the plan file; "
              "target, the board (.pdf, .svg or .png); simulate, the dataset folder (created); report, the HTML file");
DEFINE_string(json, "", "write the results as JSON to this file");
DEFINE_string(csv, "", "write per-configuration results as CSV to this file");
DEFINE_int32(threads, 0, "worker threads (0: all cores); results do not depend on it");
DEFINE_uint64(seed, 1, "random seed (results are reproducible for a given seed)");
DEFINE_string(dataset, "", "capture dataset folder (holding manifest.yaml) or manifest file");
DEFINE_string(target, "", "AprilTag target file (YAML)");
DEFINE_string(progress, "auto", "progress bar: auto (on a terminal), always, never");
DEFINE_double(confidence, 0.95,
              "confidence level of the verdicts, in (0, 1): k is the two-sided normal quantile (0.95: k = 1.96)");
DEFINE_string(as_built, "", "as-built head file written by `avs identify`");
DEFINE_bool(allow_large, false, "run work beyond the work and memory budget (docs/limits.md) instead of refusing it");
DEFINE_string(model, "first-order", "error model: first-order (linear, M1..M4), eq20 (the paper's T + dT) or exact");
DEFINE_string(mode, "paper",
              "headline error mode: paper (every tolerance at + sign), worst (worst sign combination per "
              "configuration) or statistical (Monte Carlo percentile)");
DEFINE_string(steps, "", "grid steps per study axis, in the head file's units, e.g. tilt=1,vergence=0.5");
DEFINE_int32(path_steps, 0, "if > 0: sweep the simultaneous path of Fig. 4 (every axis moving together) in this many steps instead of the grid");
DEFINE_string(image_point, "", "image point u,v on the image plane, in the head file's length unit (default: the study's)");
DEFINE_int32(mc_samples, 200, "Monte Carlo samples per configuration (0: none)");
DEFINE_string(mc_distribution, "uniform", "Monte Carlo errors: uniform in ±tolerance, or normal with sigma = tolerance/3");
DEFINE_double(mc_percentile, 95, "percentile of |E| reported per configuration by Monte Carlo");

namespace avs::app {

std::vector<FlagItem> ParseKeyValueFlag(const std::string& flag, const std::string& text, const std::string& expected) {
  std::vector<FlagItem> items;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size())
      throw std::runtime_error("--" + flag + ": expected " + expected + ", got '" + item + "'");
    FlagItem it{item.substr(0, eq), item.substr(eq + 1), item};
    for (size_t k = 0; k < items.size(); ++k)
      if (items[k].key == it.key)
        throw std::runtime_error("--" + flag + ": '" + it.key + "' is given twice: '" + items[k].text + "' (item " +
                                 std::to_string(k + 1) + ") and '" + it.text + "' (item " +
                                 std::to_string(items.size() + 1) + ")");
    items.push_back(std::move(it));
  }
  return items;
}

}  // namespace avs::app
