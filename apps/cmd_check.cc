// avs check: does an as-built head meet a tolerance plan? PASS, FAIL or UNDETERMINED per part.
#include <iostream>

#include "apps/command.h"
#include "apps/flags.h"
#include "calib/as_built.h"
#include "model/io/atomic_file.h"
#include "model/io/head_file.h"
#include "model/io/plan_file.h"

DEFINE_double(confidence, 0.95, "confidence level of the verdicts: k is the two-sided normal quantile");

namespace avs::app {
namespace {

int RunCheck() {
  if (FLAGS_as_built.empty()) throw std::runtime_error("--as_built (a head file written by `avs identify`) is required");
  if (FLAGS_plans.empty()) throw std::runtime_error("--plans is required");
  const io::HeadFile hf = io::LoadHeadFile(FLAGS_as_built);
  if (!hf.as_built) throw std::runtime_error(FLAGS_as_built + " has no as_built block (write one with `avs identify`)");
  const io::PlanFile plans = io::LoadPlanFile(FLAGS_plans, hf.head);
  if (FLAGS_plan.empty() && plans.plans.size() != 1) throw std::runtime_error("--plan: name one plan of " + FLAGS_plans);
  const TolerancePlan* plan = FLAGS_plan.empty() ? &plans.plans[0] : plans.Find(FLAGS_plan);
  if (!plan) throw std::runtime_error("--plan: no plan '" + FLAGS_plan + "' in " + FLAGS_plans);
  const CheckReport rep = CheckAsBuilt(hf.head, *hf.as_built, *plan, FLAGS_confidence);
  std::cout << "avs check: " << FLAGS_as_built << " against plan '" << plan->name << "'\n" << rep.Format(hf.head, hf.units);
  if (!FLAGS_json.empty()) io::WriteFileAtomically(FLAGS_json, rep.Json(hf.head), {FLAGS_as_built, FLAGS_plans});
  std::cout << (rep.any_fail ? "FAIL: at least one part is out of tolerance\n"
                             : rep.trusted ? "no part fails\n" : "no verdict: the noise model of the identification cannot be trusted\n");
  return rep.any_fail ? kExitFailure : kExitOk;
}

}  // namespace

AVS_COMMAND("check", "check an as-built head against a tolerance plan (PASS / FAIL / UNDETERMINED)",
            "avs check --as_built=triclops-as-built.yaml --plans=datasets/plans/triclops-table1.yaml --plan=1 --confidence=0.95",
            {"as_built", "plans", "plan", "confidence", "json"}, RunCheck);

}  // namespace avs::app
