// Every number an identification produces, at full precision, for comparing two builds (a speed
// change must not change a result): datasets/triclops-sim (detections from its cache) on 1 and 2
// threads, and simulated captures of random camera heads (tests/model/random_head.h: skew axes, a
// prismatic slide, cameras on different links), with outliers (the robust loss's other branch),
// with intrinsics estimated, and with a given joint noise. One line per number:
//   <case> <quantity> <value>
// Compare two dumps with tests/benchmarks/compare_identify.py (docs/performance.md says how).
//   build/tests/benchmarks/identify_dump > after.txt
#include <cstdio>
#include <random>
#include <string>

#include "calib/identify.h"
#include "calib/identify_input.h"
#include "calib/random_capture.h"  // tests/calib/
#include "model/units.h"
#include "random_head.h"           // tests/model/

namespace {

using namespace avs;

void Print(const std::string& name, const std::string& what, double v) {
  std::printf("%s %s %.17g\n", name.c_str(), what.c_str(), v);
}

void Dump(const std::string& name, const IdentificationResult& r) {
  const IdentifyLayout& l = r.layout;
  for (int i = 0; i < l.size(); ++i) {
    Print(name, "estimate[" + l.labels[i] + "]", r.estimate[i]);
    Print(name, "sigma[" + l.labels[i] + "]", r.sigma[i]);
    Print(name, "measured[" + l.labels[i] + "]", r.measured[i] ? 1 : 0);
  }
  for (size_t k = 0; k < r.combinations.size(); ++k) {
    Print(name, "combination[" + std::to_string(k) + "].value", r.combinations[k].value);
    Print(name, "combination[" + std::to_string(k) + "].sigma", r.combinations[k].sigma);
  }
  Print(name, "pixel_sigma", r.noise.pixel_sigma);
  for (int j = 0; j < r.noise.joint_sigma.size(); ++j) Print(name, "joint_sigma[" + std::to_string(j) + "]", r.noise.joint_sigma[j]);
  Print(name, "pixel_redundancy", r.noise.pixel_redundancy);
  Print(name, "rms_before", r.rms_before);
  Print(name, "rms_after", r.rms_after);
  Print(name, "cost_before", r.cost_before);
  Print(name, "cost_after", r.cost_after);
  Print(name, "down_weighted", static_cast<double>(r.down_weighted.size()));
  Print(name, "solves", r.summary.solves);
  Print(name, "converged", r.converged ? 1 : 0);
  Print(name, "after.rank", r.after.rank);
  Print(name, "before.rank", r.before.rank);
  Print(name, "estimability.rank", r.estimability.rank);
  for (size_t f = 0; f < r.joint_offsets.size(); ++f)
    for (int j = 0; j < r.joint_offsets[f].size(); ++j)
      Print(name, "dq[" + std::to_string(f) + "][" + std::to_string(j) + "]", r.joint_offsets[f][j]);
}

}  // namespace

int main() {
  {
    calib::DetectOptions detect;
    detect.write_cache = false;
    const auto input = LoadCaptureForIdentification(std::string(AVS_SOURCE_DIR) + "/datasets/triclops-sim", detect);
    IdentifyOptions opt;
    for (int threads : {1, 2}) {
      opt.num_threads = threads;
      Dump("triclops-sim/threads" + std::to_string(threads), IdentifyHead(input->data, opt));
    }
  }
  uint64_t seed = 11;
  for (testing::HeadFamily family : testing::kHeadFamilies) {
    std::mt19937_64 rng(seed);
    const Head head = testing::RandomCameraHead(family, &rng);
    testing::RandomCaptureOptions co;
    co.seed = seed++;
    co.outlier_fraction = 0.02;
    co.intrinsics_start_error = 0.01;
    const testing::RandomCapture cap =
        testing::MakeRandomCapture(head, testing::RandomErrors(head, &rng, DegToRad(0.3), 0.3), co);
    const std::string name = std::string("random/") + testing::HeadFamilyName(family);
    IdentifyOptions opt;
    Dump(name, IdentifyHead(cap.data, opt));
    opt.estimate_intrinsics = true;
    Dump(name + "/intrinsics", IdentifyHead(cap.data, opt));
    opt.estimate_intrinsics = false;
    opt.joint_noise = testing::EncoderSigma(head, co);
    opt.loss = LossKind::kCauchy;
    Dump(name + "/given-joint-noise-cauchy", IdentifyHead(cap.data, opt));
  }
  return 0;
}
