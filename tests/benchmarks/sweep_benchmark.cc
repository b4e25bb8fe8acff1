// Throughput of the TRICLOPS design sweep (both cameras, triangulation included), in
// configurations per second, against a baseline that does what a user without Wu's model would
// do: finite differences of re-evaluated forward kinematics with generic dynamic matrices.
//
//   build/tests/benchmarks/sweep_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// Counters: configs_per_s is the rate over wall time; per core = rate / threads.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <optional>
#include <thread>

#include "model/io/head_file.h"
#include "model/io/plan_file.h"
#include "model/parallel.h"
#include "model/sensitivity.h"
#include "model/sweep.h"

namespace avs {
namespace {

struct Fixture {
  io::HeadFile hf = io::LoadHeadFile(AVS_SOURCE_DIR "/datasets/heads/triclops.yaml");
  io::PlanFile plans = io::LoadPlanFile(AVS_SOURCE_DIR "/datasets/plans/triclops-table1.yaml", hf.head);
  SweepDomain domain = *hf.study;  // the full study: 187 × 177 = 33099 configurations
  Eigen::VectorXd tol = plans.plans[0].ToleranceVector(hf.head);
};
Fixture& F() {
  static Fixture f;
  return f;
}

void RunModel(benchmark::State& state, ErrorModel model, bool worst) {
  Fixture& f = F();
  SweepInput in;
  in.fixed_errors = f.tol;
  if (worst) in.tolerances = f.tol;
  SweepOptions o;
  o.model = model;
  o.worst = worst;
  o.threads = static_cast<int>(state.range(0));
  size_t configs = 0;
  for (auto _ : state) {
    const SweepResult r = RunSweep(f.hf.head, f.domain, in, o);
    benchmark::DoNotOptimize(r.fixed.max_rel);
    configs += r.records.size();
  }
  state.counters["configs_per_s"] = benchmark::Counter(static_cast<double>(configs), benchmark::Counter::kIsRate);
  state.counters["threads"] = static_cast<double>(o.threads);
}

// What `avs design --mode paper` computes: Table 1's six plans (E and RSS of each) and their
// sensitivity rankings in one pass (StudyPlans), with every summary.
void BM_StudyPlansPaper(benchmark::State& state) {
  Fixture& f = F();
  std::vector<const TolerancePlan*> plans;
  for (const TolerancePlan& p : f.plans.plans) plans.push_back(&p);
  SweepOptions o;
  o.threads = static_cast<int>(state.range(0));
  o.worst = false;  // --mode paper
  size_t configs = 0;
  for (auto _ : state) {
    const std::vector<PlanStudy> r = StudyPlans(f.hf.head, f.domain, plans, o);
    benchmark::DoNotOptimize(r.front().sweep.fixed.max_rel);
    configs += r.front().sweep.records.size();
  }
  state.counters["configs_per_s"] = benchmark::Counter(static_cast<double>(configs), benchmark::Counter::kIsRate);
  state.counters["threads"] = static_cast<double>(o.threads);
}

void BM_SweepFirstOrder(benchmark::State& s) { RunModel(s, ErrorModel::kFirstOrder, false); }
void BM_SweepExact(benchmark::State& s) { RunModel(s, ErrorModel::kExact, false); }
void BM_SweepFirstOrderWithWorstAndRss(benchmark::State& s) { RunModel(s, ErrorModel::kFirstOrder, true); }

// ---- baseline: generic dynamic matrices, gradient by central finite differences --------------

Eigen::MatrixXd DynamicDh(double th, double d, double r, double al) {
  Eigen::MatrixXd a(4, 4);
  a << std::cos(th), -std::sin(th) * std::cos(al), std::sin(th) * std::sin(al), r * std::cos(th),  //
      std::sin(th), std::cos(th) * std::cos(al), -std::cos(th) * std::sin(al), r * std::sin(th),   //
      0, std::sin(al), std::cos(al), d, 0, 0, 0, 1;
  return a;
}

// The least-squares point of eq. 36 from generic matrices.
Eigen::VectorXd DynamicPoint(const Head& head, const Eigen::VectorXd& q, const Eigen::VectorXd& e,
                             const Eigen::Vector2d& uv) {
  std::vector<Eigen::MatrixXd> frames(head.num_links());
  for (int i = 0; i < head.num_links(); ++i) {
    const DhParameters p = head.LinkParameters(i, q, &e);
    const Eigen::MatrixXd a = DynamicDh(p.theta, p.d, p.r, p.alpha);
    const int parent = head.links()[i].parent;
    frames[i] = parent < 0 ? a : Eigen::MatrixXd(frames[parent] * a);
  }
  Eigen::MatrixXd A(2 * head.num_cameras(), 3);
  Eigen::VectorXd b(2 * head.num_cameras());
  for (int c = 0; c < head.num_cameras(); ++c) {
    const Camera& cam = head.cameras()[c];
    const Eigen::MatrixXd pose = frames[cam.link] * Eigen::MatrixXd(cam.link_from_camera.matrix());
    const Eigen::MatrixXd inv = pose.inverse();
    const double f = cam.focal_length;
    A.row(2 * c) = f * inv.block(0, 0, 1, 3) - uv.x() * inv.block(2, 0, 1, 3);
    A.row(2 * c + 1) = f * inv.block(1, 0, 1, 3) - uv.y() * inv.block(2, 0, 1, 3);
    b(2 * c) = uv.x() * inv(2, 3) - f * inv(0, 3);
    b(2 * c + 1) = uv.y() * inv(2, 3) - f * inv(1, 3);
  }
  return (A.transpose() * A).inverse() * (A.transpose() * b);
}

void BM_BaselineFiniteDifferences(benchmark::State& state) {
  Fixture& f = F();
  const Head& head = f.hf.head;
  const size_t n = f.domain.NumConfigurations();
  const Eigen::Vector2d uv = f.domain.image_points[0];
  size_t configs = 0;
  for (auto _ : state) {
    Eigen::VectorXd axis, q;
    double peak = 0;
    // A subset (every 16th configuration) keeps the benchmark short; the rate is per config.
    for (size_t i = 0; i < n; i += 16) {
      f.domain.Configuration(i, &axis, &q);
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(head.num_errors());
      const Eigen::VectorXd p0 = DynamicPoint(head, q, zero, uv);
      Eigen::MatrixXd g(3, head.num_errors());
      for (int k = 0; k < head.num_errors(); ++k) {
        Eigen::VectorXd ep = zero, em = zero;
        ep[k] = 1e-6;
        em[k] = -1e-6;
        g.col(k) = (DynamicPoint(head, q, ep, uv) - DynamicPoint(head, q, em, uv)) / 2e-6;
      }
      const Eigen::VectorXd e = g * f.tol;
      peak = std::max(peak, e.norm() / p0.norm());
      ++configs;
    }
    benchmark::DoNotOptimize(peak);
  }
  state.counters["configs_per_s"] = benchmark::Counter(static_cast<double>(configs), benchmark::Counter::kIsRate);
  state.counters["threads"] = 1;
}

// What a ParallelFor call costs beyond its work: 90 chunks of almost nothing (an identification
// makes ~150 calls over its 90 frames). Arg: threads. /own: with the pool held by another job,
// so the call starts and joins threads of its own (parallel_internal::PoolHold), as every call did before the pool.
void ParallelForCall(benchmark::State& state, bool own) {
  const int threads = static_cast<int>(state.range(0));
  std::optional<parallel_internal::PoolHold> hold;
  if (own && !hold.emplace().held()) state.SkipWithError("the pool could not be held");
  std::vector<double> out(90);
  for (auto _ : state) {
    ParallelFor(out.size(), threads, 1, [&](size_t begin, size_t end, int) {
      for (size_t i = begin; i < end; ++i) out[i] += 1.0 / static_cast<double>(i + 1);
    });
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["threads"] = threads;
}
void BM_ParallelForCall(benchmark::State& s) { ParallelForCall(s, false); }
void BM_ParallelForCallOwnThreads(benchmark::State& s) { ParallelForCall(s, true); }

// Arg: threads (issue 15 compares 2 with 1; tests/benchmarks/two_core.sh).
BENCHMARK(BM_BaselineFiniteDifferences)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ParallelForCall)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_ParallelForCallOwnThreads)->Arg(2)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_SweepFirstOrder)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StudyPlansPaper)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SweepExact)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SweepFirstOrderWithWorstAndRss)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace avs

BENCHMARK_MAIN();
