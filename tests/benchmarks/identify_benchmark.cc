// Identification timings on synthetic TRICLOPS observations (50 frames, 6×8 tags, 0.3 px):
// one full Jacobian evaluation (every corner's residual and derivatives, joint offsets included)
// and one whole solve (IdentifyHead: analysis, re-weighted solves, estimability,
// covariance), per derivative kind, on one thread; and the whole identify of the shipped
// datasets/triclops-sim (detections from its cache, loaded once), with the Ceres solves and the
// estimability + covariance work quoted separately (counters solve_ms, analysis_ms).
// Run: build/tests/identify_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "calib/identify.h"
#include "calib/identify_cost.h"
#include "calib/identify_input.h"
#include <ceres/ceres.h>
#include "calib/identify_synthetic.h"  // tests/calib/
#include "model/io/head_file.h"
#include "model/parallel.h"

#include <optional>

namespace {

using namespace avs;

const io::HeadFile& Triclops() {
  static const io::HeadFile f = io::LoadHeadFile(std::string(AVS_SOURCE_DIR) + "/datasets/heads/triclops.yaml");
  return f;
}

const testing::SyntheticCapture& Capture() {
  static const testing::SyntheticCapture c = [] {
    testing::SyntheticOptions o;
    o.seed = 5;
    return testing::MakeSyntheticCapture(Triclops().head, o);
  }();
  return c;
}

void BM_JacobianEvaluation(benchmark::State& state) {
  const JacobianKind kind = static_cast<JacobianKind>(state.range(0));
  const CaptureData& data = Capture().data;
  const Head& head = Triclops().head;
  const Eigen::Isometry3d t0 = StartTargetPose(data);
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  for (const CornerObservation& o : data.observations) {
    CornerResidualData d;  // a static target: its start pose folded into the point
    d.head = &head, d.camera = o.camera, d.joints = data.frame_joints[o.frame];
    d.start_base_point = t0 * o.target_point, d.pixel = o.pixel;
    costs.push_back(MakeCornerCost(kind, d));
  }
  std::vector<double> links(4 * head.num_links(), 0.0), mount(6, 0.0), target(6, 0.0), dq(head.num_joints(), 0.0);
  const auto intr = data.intrinsics[0].ToArray();
  std::vector<double> jac(18 * 9);
  for (auto _ : state) {
    for (size_t i = 0; i < costs.size(); ++i) {
      const int cam = data.observations[i].camera;
      std::vector<const double*> p;
      for (int l : head.chain(cam)) p.push_back(links.data() + 4 * l);
      p.push_back(mount.data()), p.push_back(target.data()), p.push_back(intr.data()), p.push_back(dq.data());
      double* j[9];
      for (size_t b = 0; b < p.size(); ++b) j[b] = jac.data() + 18 * b;
      double r[2];
      benchmark::DoNotOptimize(costs[i]->Evaluate(p.data(), r, j));
    }
  }
  state.SetLabel(JacobianKindName(kind));
  state.counters["corners"] = static_cast<double>(costs.size());
}
BENCHMARK(BM_JacobianEvaluation)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_Solve(benchmark::State& state) {
  IdentifyOptions opt;
  opt.jacobian = static_cast<JacobianKind>(state.range(0));
  opt.num_threads = 1;
  int iterations = 0;
  for (auto _ : state) {
    const IdentificationResult r = IdentifyHead(Capture().data, opt);
    iterations = r.summary.iterations;
    benchmark::DoNotOptimize(r.estimate.data());
  }
  state.SetLabel(JacobianKindName(opt.jacobian));
  state.counters["lm_iterations"] = iterations;
}
BENCHMARK(BM_Solve)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void IdentifyTriclopsSim(benchmark::State& state, bool own_threads) {
  // own_threads: ParallelFor starts and joins threads at every call, as before the pool.
  std::optional<parallel_internal::PoolHold> hold;
  if (own_threads && !hold.emplace().held()) state.SkipWithError("the pool could not be held");
  calib::DetectOptions detect;
  detect.write_cache = false;
  static const auto input = LoadCaptureForIdentification(std::string(AVS_SOURCE_DIR) + "/datasets/triclops-sim", detect);
  IdentifyOptions opt;
  opt.num_threads = static_cast<int>(state.range(0));  // the solve's and the analysis's frames
  double solve = 0, analysis = 0;
  int solves = 0;
  for (auto _ : state) {
    const IdentificationResult r = IdentifyHead(input->data, opt);
    solve = r.solve_seconds, analysis = r.analysis_seconds, solves = r.summary.solves;
    benchmark::DoNotOptimize(r.estimate.data());
  }
  state.counters["solve_ms"] = 1e3 * solve;
  state.counters["analysis_ms"] = 1e3 * analysis;
  state.counters["solves"] = solves;
  state.counters["corners"] = static_cast<double>(input->data.observations.size());
}
void BM_IdentifyTriclopsSim(benchmark::State& s) { IdentifyTriclopsSim(s, false); }
void BM_IdentifyTriclopsSimOwnThreads(benchmark::State& s) { IdentifyTriclopsSim(s, true); }
// Arg: threads. Wall time (UseRealTime) is the measure of the 2-thread speed-up; CPU time (the
// process's) is reported beside it.
BENCHMARK(BM_IdentifyTriclopsSim)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK(BM_IdentifyTriclopsSimOwnThreads)->Arg(2)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

// What `avs identify` does before the solve, on datasets/triclops-sim: the manifest alone
// (LoadDataset), then the whole input (manifest, detections cache, every image's bytes hashed
// to validate the cache). The cache must exist: run `avs detect --dataset=datasets/triclops-sim`.
void BM_LoadTriclopsSimManifest(benchmark::State& state) {
  for (auto _ : state) {
    const calib::Dataset d = calib::LoadDataset(std::string(AVS_SOURCE_DIR) + "/datasets/triclops-sim");
    benchmark::DoNotOptimize(d.frames.data());
  }
}
BENCHMARK(BM_LoadTriclopsSimManifest)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_LoadTriclopsSimInput(benchmark::State& state) {
  calib::DetectOptions detect;
  detect.write_cache = false;
  detect.threads = 1;
  for (auto _ : state) {
    const auto input = LoadCaptureForIdentification(std::string(AVS_SOURCE_DIR) + "/datasets/triclops-sim", detect);
    if (!input->detection || input->detection->images_from_cache != input->detection->images)
      state.SkipWithError("run avs detect --dataset=datasets/triclops-sim first");
    benchmark::DoNotOptimize(input->data.observations.data());
  }
}
BENCHMARK(BM_LoadTriclopsSimInput)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

}  // namespace

BENCHMARK_MAIN();
