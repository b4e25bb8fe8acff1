// Tolerance-plan files (model/io/plan_file.h) against the TRICLOPS head; built twice, seeded with
// the Table 1 plans (fuzz_plan) and with the optimisation plan (fuzz_optimize_plan). A plan that
// loads is written back (FormatPlanFile) and must read back to the same tolerances and names.
#include <cstdlib>

#include "fuzz_common.h"
#include "model/io/head_file.h"
#include "model/io/plan_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace avs;
  static const io::HeadFile head = io::LoadHeadFile(AVS_SOURCE_DIR "/datasets/heads/triclops.yaml");
  fuzz::Load([&] {
    const io::PlanFile pf = io::ParsePlanFile(
        io::YamlNode::LoadString(std::string(reinterpret_cast<const char*>(data), size), "plan.yaml"), head.head);
    const std::string text = io::FormatPlanFile(pf.plans, head.head, pf.units, "fuzz round trip");
    io::PlanFile back;
    try {
      back = io::ParsePlanFile(io::YamlNode::LoadString(text, "written.yaml"), head.head);
    } catch (const io::InputError& e) {
      std::fprintf(stderr, "a written plan does not read back: %s\n%s\n", e.what(), text.c_str());
      std::abort();
    }
    if (back.plans.size() != pf.plans.size()) std::abort();
    for (size_t i = 0; i < pf.plans.size(); ++i) {
      if (back.plans[i].name != pf.plans[i].name || back.plans[i].description != pf.plans[i].description) std::abort();
      if (back.plans[i].ToleranceVector(head.head) != pf.plans[i].ToleranceVector(head.head)) {
        // Unit conversion (in -> mm -> in) may move the last bit; the text must still be exact.
        if (!(back.plans[i].ToleranceVector(head.head) - pf.plans[i].ToleranceVector(head.head)).isZero(1e-12))
          std::abort();
      }
    }
  });
  return 0;
}
