// Identification timings on synthetic TRICLOPS observations (50 frames, 6×8 tags, 0.3 px):
// one full Jacobian evaluation (every corner's residual and derivatives) and one whole solve
// (IdentifyHead: analysis, Ceres solve, covariance), per derivative kind, on one thread.
// Run: build/tests/identify_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "calib/identify.h"
#include "calib/identify_cost.h"
#include "calib/identify_synthetic.h"  // tests/calib/
#include "model/io/head_file.h"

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
    CornerResidualData d{&head, o.camera, data.frame_joints[o.frame], t0 * o.target_point, o.pixel};
    costs.push_back(MakeCornerCost(kind, d));
  }
  std::vector<double> links(4 * head.num_links(), 0.0), mount(6, 0.0), target(6, 0.0);
  const auto intr = data.intrinsics[0].ToArray();
  std::vector<double> jac(18 * 8);
  for (auto _ : state) {
    for (size_t i = 0; i < costs.size(); ++i) {
      const int cam = data.observations[i].camera;
      std::vector<const double*> p;
      for (int l : head.chain(cam)) p.push_back(links.data() + 4 * l);
      p.push_back(mount.data()), p.push_back(target.data()), p.push_back(intr.data());
      double* j[8];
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

}  // namespace

BENCHMARK_MAIN();
