// Detection throughput on the shipped dataset (datasets/triclops-sim: 90 images of 640x480 px):
// read + decode + libapriltag + bookkeeping, no cache. items_per_second = images per second.
//   build/tests/detect_benchmark --benchmark_filter=DetectShippedDataset
#include <benchmark/benchmark.h>

#include "calib/detection.h"

namespace {

void DetectShippedDataset(benchmark::State& state) {
  const avs::calib::Dataset d = avs::calib::LoadDataset(std::string(AVS_SOURCE_DIR) + "/datasets/triclops-sim");
  avs::calib::DetectOptions o;
  o.threads = static_cast<int>(state.range(0));
  o.read_cache = false;
  o.write_cache = false;
  int64_t images = 0;
  for (auto _ : state) {
    const avs::calib::DatasetDetections r = avs::calib::DetectDataset(d, o);
    benchmark::DoNotOptimize(r.summary.tags);
    images += r.summary.images;
  }
  state.SetItemsProcessed(images);
}
BENCHMARK(DetectShippedDataset)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3);

}  // namespace

BENCHMARK_MAIN();
