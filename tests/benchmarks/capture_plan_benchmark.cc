// Capture planning timings (calib/capture_plan.h) on TRICLOPS with the triclops-sim placement,
// one thread:
//   BM_CandidateInformation  visibility + identify's per-frame information of candidates
//                            (counter candidates/s: kept candidates per second);
//   BM_SelectFrames          choosing N = 45 frames from 2,000 kept candidates (relaxation,
//                            rounding, swaps, the exact σ of the result);
//   BM_WholePlanning         both: 2,000 kept candidates evaluated and 45 frames chosen (issue 14:
//                            under 10 s on one core).
// Run: build/tests/benchmarks/capture_plan_benchmark --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "calib/capture_plan.h"
#include "model/io/plan_file.h"
#include "model/units.h"

namespace {

using namespace avs;

const calib::SimulationConfig& Config() {
  static const calib::SimulationConfig c =
      calib::LoadSimulationConfig(std::string(AVS_SOURCE_DIR) + "/datasets/triclops-sim/simulation.yaml");
  return c;
}

const Eigen::VectorXd& Tolerance() {
  static const Eigen::VectorXd t =
      io::LoadPlanFile(std::string(AVS_SOURCE_DIR) + "/datasets/plans/triclops-table1.yaml", Config().head->head)
          .Find("1")
          ->ToleranceVector(Config().head->head);
  return t;
}

calib::PlanNoise Noise() {
  calib::PlanNoise n;
  n.pixel_sigma = 0.065;
  n.joint_sigma = Eigen::VectorXd::Constant(4, DegToRad(0.01));
  return n;
}

// Enough random draws for `kept` candidates the cameras see (about 2 % of the draws).
const std::vector<Eigen::VectorXd>& Draws() {
  static const std::vector<Eigen::VectorXd> d = calib::RandomCandidates(Config().head->head, 200000, 1);
  return d;
}

void BM_CandidateInformation(benchmark::State& state) {
  const calib::PlanScene scene = calib::SceneFromSimulation(Config());
  const int kept = static_cast<int>(state.range(0));
  int64_t total = 0;
  for (auto _ : state) {
    const calib::CandidateInformation info = calib::EvaluateCandidates(scene, Draws(), Noise(), false, {}, {}, kept);
    total += info.size();
    benchmark::DoNotOptimize(info.frames.data());
  }
  state.counters["candidates/s"] = benchmark::Counter(static_cast<double>(total), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CandidateInformation)->Arg(500)->Unit(benchmark::kMillisecond);

void BM_SelectFrames(benchmark::State& state) {
  const calib::PlanScene scene = calib::SceneFromSimulation(Config());
  static const calib::CandidateInformation info = calib::EvaluateCandidates(scene, Draws(), Noise(), false, {}, {}, 2000);
  const calib::PlanOptions po;
  const calib::Reach reach = calib::AnalyseReach(info, Tolerance(), po);
  calib::Selection s;
  for (auto _ : state) {
    s = calib::SelectFrames(info, Tolerance(), reach.targets, static_cast<int>(state.range(0)), po);
    benchmark::DoNotOptimize(s.chosen.data());
  }
  state.counters["achieved"] = s.achieved;
  state.counters["bound"] = s.bound;
  state.counters["candidates"] = info.size();
}
BENCHMARK(BM_SelectFrames)->Arg(45)->Unit(benchmark::kMillisecond);

void BM_WholePlanning(benchmark::State& state) {
  const calib::PlanScene scene = calib::SceneFromSimulation(Config());
  const calib::PlanOptions po;
  calib::Selection s;
  int kept = 0;
  for (auto _ : state) {
    const calib::CandidateInformation info = calib::EvaluateCandidates(scene, Draws(), Noise(), false, {}, {}, 2000);
    const calib::Reach reach = calib::AnalyseReach(info, Tolerance(), po);
    s = calib::SelectFrames(info, Tolerance(), reach.targets, 45, po);
    kept = info.size();
    benchmark::DoNotOptimize(s.chosen.data());
  }
  state.counters["candidates"] = kept;
  state.counters["achieved"] = s.achieved;
  state.counters["bound"] = s.bound;
}
BENCHMARK(BM_WholePlanning)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
