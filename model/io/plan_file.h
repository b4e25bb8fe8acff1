#pragma once
// Tolerance-plan files (YAML): the parts of a head, how each feature is priced, and one or more
// plans of tolerances. See docs/tolerance-plans.md; datasets/plans/triclops-table1.yaml holds the
// paper's Table 1.
#include <string>
#include <vector>

#include "model/io/yaml_node.h"
#include "model/tolerance_plan.h"

namespace avs::io {

struct PlanFile {
  std::string path;
  FileUnits units;
  std::vector<TolerancePlan> plans;
  const TolerancePlan* Find(const std::string& name) const;
};

// The plans are checked against the head: every link in exactly one part, every tolerance
// given and not negative, every cost model known. Throws InputError (file, line, field).
PlanFile LoadPlanFile(const std::string& path, const Head& head);
PlanFile ParsePlanFile(const YamlNode& root, const Head& head);

// Writes plans back as a plan file (in the given units), e.g. an optimised plan.
std::string FormatPlanFile(const std::vector<TolerancePlan>& plans, const Head& head,
                           const FileUnits& units, const std::string& header_comment);

}  // namespace avs::io
