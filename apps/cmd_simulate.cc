// avs simulate: a synthetic capture dataset with ground truth (calib/simulate.h).
#include <filesystem>
#include <iostream>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/terminal.h"
#include "calib/simulate.h"
#include "model/budget.h"

DEFINE_string(sim_config, "", "simulation file (YAML), e.g. datasets/triclops-sim/simulation.yaml");

namespace avs::app {
namespace {

int RunSimulate() {
  if (FLAGS_sim_config.empty() || FLAGS_out.empty()) {
    std::cerr << "avs simulate: --sim_config and --out (the dataset folder to write) are required\n";
    return kExitBadInput;
  }
  const calib::SimulationConfig config = calib::LoadSimulationConfig(FLAGS_sim_config);
  CheckBudget(calib::EstimateSimulation(config), FLAGS_allow_large);  // model/budget.h
  if (config.head->as_built)  // the head-file rule (io::HeadFile::ModelForUse)
    std::cout << "avs simulate: " << config.head->ModelDescription() << "; it is the true head of the simulation\n";
  ProgressBar bar("rendering", FLAGS_progress);
  const calib::SimulationResult r =
      calib::Simulate(config, FLAGS_seed, FLAGS_out, FLAGS_threads, bar.Callback());
  bar.Finish();
  const calib::Dataset& d = r.dataset;
  size_t corners = 0;
  for (const auto& f : d.truth->corners)
    for (const auto& c : f) corners += c.size();
  std::cout << "avs simulate: " << d.frames.size() << " frames x " << d.model().num_cameras() << " cameras written to "
            << FLAGS_out << " (" << r.candidates_accepted << " of " << r.candidates_tried
            << " candidates (joint configurations" << (config.moving ? " and moving-target poses" : "")
            << ") saw the target; " << corners << " true corners in view; seed " << FLAGS_seed
            << ")\n";
  return kExitOk;
}

AVS_COMMAND("simulate", "render a synthetic capture dataset with ground truth",
            "avs simulate --sim_config=datasets/triclops-sim/simulation.yaml --seed=1 --out=datasets/triclops-sim",
            {"sim_config", "out", "seed", "threads", "progress", "allow_large"}, RunSimulate);

}  // namespace
}  // namespace avs::app
