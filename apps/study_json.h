#pragma once
// JSON of design-study results for the commands that write it (design, optimize); defined in
// support_study.cc. Lengths and angles in the head file's units, named in the keys.
#include <nlohmann/json.hpp>
#include <vector>

#include "apps/support_study.h"

namespace avs::app {

// Axis values and joints of one configuration ({"tilt_deg": ..., "joints": {...}}).
nlohmann::json ConfigurationJson(const io::HeadFile& hf, const SweepDomain& d, size_t configuration);
// One mode's summary: maxima, means, percentiles and where the maxima occur (null if absent).
nlohmann::json SummaryJson(const io::HeadFile& hf, const SweepDomain& d, const SweepResult& r,
                           const ModeSummary& s);
// The study: axes, points (kind and values), metric, field of view, depth range.
nlohmann::json StudyJson(const io::HeadFile& hf, const SweepDomain& d);
// The worst case against depth (DepthProfile), lengths in the head's unit.
nlohmann::json DepthProfileJson(const io::HeadFile& hf, const std::vector<DepthBin>& bins);

}  // namespace avs::app
