// avs evaluate: how well a head predicts a capture it was not fitted to (calib/evaluate.h).
#include <gflags/gflags.h>

#include <iostream>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/support_capture.h"
#include "calib/evaluate.h"
#include "calib/identify_input.h"
#include "model/io/atomic_file.h"
#include "model/io/head_file.h"

DECLARE_string(loss);        // cmd_identify.cc: the same robust loss as the identification
DECLARE_double(loss_scale);

namespace avs::app {
namespace {

int RunEvaluate() {
  if (FLAGS_head.empty()) throw std::runtime_error("--head (the as-built head file to evaluate) is required");
  if (FLAGS_dataset.empty()) throw std::runtime_error("--dataset (a capture the head was not fitted to) is required");
  EvaluateOptions opt;
  if (FLAGS_loss == "huber") opt.loss = LossKind::kHuber;
  else if (FLAGS_loss == "cauchy") opt.loss = LossKind::kCauchy;
  else if (FLAGS_loss == "none") opt.loss = LossKind::kNone;
  else throw std::runtime_error("--loss: expected huber, cauchy or none, got '" + FLAGS_loss + "'");
  if (!(FLAGS_loss_scale > 0)) throw std::runtime_error("--loss_scale must be > 0 (px)");
  opt.loss_scale = FLAGS_loss_scale;
  const io::HeadFile hf = io::LoadHeadFile(FLAGS_head);
  const auto input = LoadDatasetCapture();
  std::vector<std::string> inputs = input->inputs;
  inputs.push_back(FLAGS_head);
  io::CheckOutputsAreNotInputs({FLAGS_json}, inputs);
  std::cout << hf.ModelDescription() << "\n";
  if (!hf.as_built)
    std::cout << "note: " << FLAGS_head << " has no as_built block: only the nominal head (and the truth, if any) is evaluated\n";
  HeldOutEvaluation ev = EvaluateModels(
      input->data, ModelsForEvaluation(hf, input->head_file.head, input->data.intrinsics, input->truth), opt);
  ev.notes.push_back("dataset: " + FLAGS_dataset);
  std::cout << ev.Format();
  if (!FLAGS_json.empty()) {
    io::WriteFileAtomically(FLAGS_json, ev.Json(), inputs);
    std::cout << "wrote " << FLAGS_json << "\n";
  }
  for (const ModelEvaluation& m : ev.models)
    if (!m.converged) return kExitNoConvergence;
  return kExitOk;
}

}  // namespace

AVS_COMMAND("evaluate", "held-out test of a head: predict a capture it was not fitted to (target pose refitted)",
            "avs evaluate --head=triclops-as-built.yaml --dataset=datasets/triclops-sim --json=evaluate.json",
            {"head", "dataset", "json", "threads", "progress", "loss", "loss_scale"}, RunEvaluate);

}  // namespace avs::app
