// avs calibrate: a camera's or a stereo rig's intrinsics and camera-to-camera extrinsics from a
// target moved by hand (issue 13). Not a second solver: the identification (calib/identify.h) of
// a head whose cameras stand on the base, with the target free per frame and the intrinsics
// estimated; the first camera is the reference frame. docs/arrangements.md.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/support_capture.h"
#include "apps/support_identify.h"
#include "calib/identify_report.h"
#include "model/units.h"

namespace avs::app {
namespace {

// right_from_left of camera c against the reference camera 0, with σ of its mount correction.
std::string FormatExtrinsics(const IdentificationResult& r, const Head& head) {
  std::string s;
  char buf[256];
  for (int c = 1; c < head.num_cameras(); ++c) {
    const Eigen::Isometry3d t = r.link_from_camera[c].inverse() * r.link_from_camera[0];
    const Eigen::AngleAxisd aa(t.linear());
    const Eigen::Vector3d w = aa.angle() * aa.axis();
    const int m = r.layout.MountOffset(c);
    std::snprintf(buf, sizeof buf,
                  "%s_from_%s: translation [%.4f, %.4f, %.4f] mm (sigma %.4f, %.4f, %.4f), rotation vector [%.5f, %.5f, "
                  "%.5f] deg (sigma %.5f, %.5f, %.5f)\n",
                  head.cameras()[c].name.c_str(), head.cameras()[0].name.c_str(), t.translation().x(),
                  t.translation().y(), t.translation().z(), r.sigma[m], r.sigma[m + 1], r.sigma[m + 2], RadToDeg(w.x()),
                  RadToDeg(w.y()), RadToDeg(w.z()), RadToDeg(r.sigma[m + 3]), RadToDeg(r.sigma[m + 4]),
                  RadToDeg(r.sigma[m + 5]));
    s += buf;
  }
  return s;
}

int RunCalibrate() {
  if (FLAGS_dataset.empty()) throw std::runtime_error("--dataset is required");
  if (FLAGS_out.empty()) throw std::runtime_error("--out (the calibrated head file to write) is required");
  auto input = LoadDatasetCapture();
  const Head& head = input->head_file.head;
  for (const Camera& c : head.cameras())
    if (c.link >= 0)
      throw std::runtime_error(input->head_file.path + ": camera '" + c.name + "' hangs from link '" +
                               head.links()[c.link].name + "'; avs calibrate takes cameras on the base (link: base) "
                               "and a moving target (a head with joints: avs identify)");
  // The target: as the head file declares it, else moved by hand between frames.
  if (head.targets().empty()) {
    TargetMount t;
    t.placement = TargetPlacement::kFree;
    input->data.targets = {t};
  }
  IdentifyOptions opt = IdentifyOptionsFromFlags(head);
  opt.estimate_intrinsics = true;
  ReportContext ctx;
  ctx.head = &head;
  ctx.units = input->head_file.units;
  ctx.confidence = FLAGS_confidence;
  io::OutputSet outputs(input->inputs);
  outputs.Check(FLAGS_out);
  outputs.Check(FLAGS_json);
  const IdentificationResult r = IdentifyHead(input->data, opt);
  std::cout << FormatIdentificationReport(r, input->data, ctx);
  std::cout << "\n" << FormatExtrinsics(r, head);
  if (!FLAGS_json.empty()) outputs.Stage(FLAGS_json, FormatIdentificationJson(r, input->data, ctx) + "\n");
  if (!r.converged) {
    std::cerr << "avs calibrate: the solve did not converge (" << r.summary.termination << "); nothing written\n";
    return kExitNoConvergence;
  }
  WriteAsBuiltHead(r, *input, "calibrate", &outputs);
  return kExitOk;
}

}  // namespace

AVS_COMMAND("calibrate", "calibrate a camera or a stereo rig (intrinsics, camera-to-camera extrinsics) from a moving target",
            "avs calibrate --dataset=datasets/stereo-rig-sim --out=rig-calibrated.yaml --json=calibrate.json",
            {"dataset", "out", "json", "threads", "progress", "loss", "loss_scale", "jacobian", "assumed_pixel_noise",
             "confidence", "max_iterations"},
            RunCalibrate);

}  // namespace avs::app
