// avs identify: the as-built head from corner observations (calib/identify.h).
#include <algorithm>
#include <cmath>
#include <ctime>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/support_joint_noise.h"
#include "apps/support_capture.h"
#include "apps/support_identify.h"
#include "apps/terminal.h"
#include "calib/as_built.h"
#include "calib/as_built_io.h"
#include "calib/dataset.h"
#include "calib/identify.h"
#include "calib/identify_input.h"
#include "calib/folds.h"
#include "calib/overlay.h"
#include "calib/pose_measurements.h"
#include "model/io/head_file.h"
#include "model/io/input_file.h"
#include "calib/identify_report.h"
#include "model/io/atomic_file.h"
#include "model/io/head_writer.h"
#include "model/io/parse_number.h"
#include "model/io/plan_file.h"
#include "model/units.h"

DECLARE_string(overlay);  // cmd_detect.cc
DEFINE_double(overlay_scale, 50, "identify --overlay: residual vectors drawn this many times their length");
DEFINE_bool(estimate_intrinsics, false, "estimate every camera's intrinsics jointly (else held at the dataset's)");
DEFINE_string(loss, "huber", "robust loss: huber, cauchy or none");
DEFINE_double(loss_scale, 1.0, "px: residuals above it are down-weighted by the robust loss");
DEFINE_string(jacobian, "analytic", "derivative of the residual: analytic (M1..M4), autodiff or numeric");
DEFINE_string(gauge, "fix", "how directions the data cannot determine are presented: fix (one link error per direction "
                            "held at 0) or prior (least tolerance-weighted norm along them, tolerances of --plan); "
                            "never changes which values are measured or a verdict");
DEFINE_double(assumed_pixel_noise, 0.3, "px per axis: for the pre-solve identifiability analysis and the first solve "
                                        "(the pixel sigma is then estimated from the residuals)");
DEFINE_string(joint_noise, "", "sigma of the joint readings: one value for every joint or per joint 'pan=0.01,tilt=0.02' "
                               "(deg for revolute, mm for prismatic joints); empty: estimated from the data");
DEFINE_int32(max_iterations, 100, "Ceres iterations");
DEFINE_string(poses, "", "pose measurements (docs/pose-measurements.md): observations of the same identification, "
                         "beside --dataset's corners, or alone (the head from --head or the pose file's head:)");
DEFINE_int32(folds, 0, "if >= 2: k-fold repeatability, the spread of every measured parameter over K fits "
                       "(each on K-1 folds of the frames) against its sigma (calib/folds.h, docs/validation.md)");

namespace avs::app {

IdentifyOptions IdentifyOptionsFromFlags(const Head& head) {
  IdentifyOptions opt;
  if (FLAGS_loss == "huber") opt.loss = LossKind::kHuber;
  else if (FLAGS_loss == "cauchy") opt.loss = LossKind::kCauchy;
  else if (FLAGS_loss == "none") opt.loss = LossKind::kNone;
  else throw std::runtime_error("--loss: expected huber, cauchy or none, got '" + FLAGS_loss + "'");
  if (FLAGS_jacobian == "analytic") opt.jacobian = JacobianKind::kAnalytic;
  else if (FLAGS_jacobian == "autodiff") opt.jacobian = JacobianKind::kAutodiff;
  else if (FLAGS_jacobian == "numeric") opt.jacobian = JacobianKind::kNumeric;
  else throw std::runtime_error("--jacobian: expected analytic, autodiff or numeric, got '" + FLAGS_jacobian + "'");
  if (FLAGS_gauge == "fix") opt.gauge = GaugeMode::kFix;
  else if (FLAGS_gauge == "prior") opt.gauge = GaugeMode::kPrior;
  else throw std::runtime_error("--gauge: expected fix or prior, got '" + FLAGS_gauge + "'");
  opt.loss_scale = FLAGS_loss_scale;
  opt.estimate_intrinsics = FLAGS_estimate_intrinsics;
  opt.assumed_pixel_noise = FLAGS_assumed_pixel_noise;
  opt.max_iterations = FLAGS_max_iterations;
  // --threads 0: every core, as the flag says.
  opt.num_threads = FLAGS_threads > 0 ? FLAGS_threads : std::max(1u, std::thread::hardware_concurrency());
  if (!FLAGS_joint_noise.empty()) opt.joint_noise = ParseJointNoise(FLAGS_joint_noise, head, "--joint_noise");
  return opt;
}

void WriteAsBuiltHead(const IdentificationResult& r, const IdentificationInput& input, const std::string& command,
                      io::OutputSet* outputs) {
  std::time_t now = std::time(nullptr);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  std::string args;
  if (!FLAGS_dataset.empty()) args += " --dataset " + FLAGS_dataset;
  if (!FLAGS_poses.empty()) args += " --poses " + FLAGS_poses;
  io::AsBuiltBlock block = MakeAsBuiltBlock(r, "avs " + command + args + " (" + date + ")");
  AddTargetAndIntrinsics(r, &block);  // target pose and intrinsics with σ (calib/as_built_io.h)
  if (r.num_corners == 0) {  // pose measurements only: no target was seen, no intrinsics were used
    block.target.reset();
    block.intrinsics.clear();
  }
  outputs->Stage(FLAGS_out, io::FormatAsBuiltHeadFile(input.head_text, input.head_file.head, input.head_file.units, block));
  outputs->Commit();
  std::cout << "wrote " << FLAGS_out << (FLAGS_json.empty() ? "" : " and " + FLAGS_json) << "\n";
}

namespace {

// Pose measurements alone: the head from --head, else the pose file's `head:`; no corners, the
// frames are the measurements' (AddPoseFrames); the cameras' intrinsics are not used.
std::unique_ptr<IdentificationInput> LoadPoseOnlyInput() {
  const std::string head_path = FLAGS_head.empty() ? PoseFileHeadPath(FLAGS_poses) : FLAGS_head;
  if (head_path.empty())
    throw std::runtime_error("--poses without --dataset: give the head with --head, or name it in " + FLAGS_poses +
                             " (head: head.yaml)");
  auto in = std::make_unique<IdentificationInput>(
      IdentificationInput{io::LoadHeadFile(head_path), io::ReadInputFile(head_path), {}, {}, std::nullopt, std::nullopt});
  in->inputs.push_back(head_path);
  in->data.head = &in->head_file.head;
  in->data.intrinsics.assign(in->head_file.head.num_cameras(), CameraIntrinsics{});
  return in;
}

int RunIdentify() {
  if (FLAGS_dataset.empty() && FLAGS_poses.empty())
    throw std::runtime_error("--dataset (a capture) or --poses (pose measurements) is required");
  if (!FLAGS_dataset.empty() && !FLAGS_head.empty())
    throw std::runtime_error("--head: the head is the dataset's with --dataset (--head is for --poses alone)");
  if (FLAGS_out.empty()) throw std::runtime_error("--out (the as-built head file to write) is required");
  if (!FLAGS_poses.empty() && FLAGS_folds != 0)
    throw std::runtime_error("--folds: the k-fold repeatability takes corners only, not --poses");
  const auto input = FLAGS_dataset.empty() ? LoadPoseOnlyInput() : LoadDatasetCapture();
  const Head& head = input->head_file.head;
  std::optional<PoseMeasurementSet> poses;
  if (!FLAGS_poses.empty()) {
    poses = LoadPoseMeasurements(FLAGS_poses, head);
    input->inputs.insert(input->inputs.end(), poses->inputs.begin(), poses->inputs.end());
    const std::vector<int> frames = AddPoseFrames(*poses, &input->data);
    const int images = input->data.num_frames() - static_cast<int>(std::set<int>(frames.begin(), frames.end()).size());
    std::cout << "pose measurements: " << poses->num_measurements() << " from " << FLAGS_poses << " ("
              << input->data.num_frames() << " frames: " << images << " with images only)\n";
  }
  if (!FLAGS_overlay.empty() && input->data.observations.empty())
    throw std::runtime_error("--overlay: the capture has no corners (pose measurements only)");
  IdentifyOptions opt = IdentifyOptionsFromFlags(head);
  ReportContext ctx;
  ctx.head = &head;
  ctx.units = input->head_file.units;
  ctx.confidence = FLAGS_confidence;
  std::vector<std::string> inputs = input->inputs;
  std::optional<io::PlanFile> plans;
  const TolerancePlan* plan = nullptr;
  if (!FLAGS_plans.empty()) {
    plans = io::LoadPlanFile(FLAGS_plans, head);
    inputs.push_back(FLAGS_plans);
    if (FLAGS_plan.empty() && plans->plans.size() != 1)
      throw std::runtime_error("--plan: name one plan of " + FLAGS_plans + " for the tolerances");
    plan = FLAGS_plan.empty() ? &plans->plans[0] : plans->Find(FLAGS_plan);
    if (!plan) throw std::runtime_error("--plan: no plan '" + FLAGS_plan + "' in " + FLAGS_plans);
    ctx.tolerance = plan->ToleranceVector(head);
    ctx.plan_name = plan->name;
    opt.link_error_tolerance = ctx.tolerance;
  } else if (opt.gauge == GaugeMode::kPrior) {
    throw std::runtime_error("--gauge=prior needs --plans and --plan for the design tolerances");
  }
  io::OutputSet outputs(inputs);  // every output or none (model/io/atomic_file.h)
  outputs.Check(FLAGS_out);
  outputs.Check(FLAGS_json);
  if (FLAGS_folds != 0) FoldFrames(input->data.num_frames(), FLAGS_folds);  // a bad K fails before the solve
  const IdentificationResult r = poses ? IdentifyFromProblem(BuildIdentifyProblem(input->data, opt, *poses), opt)
                                       : IdentifyHead(input->data, opt);
  std::cout << FormatIdentificationReport(r, input->data, ctx);
  std::cout << "covariance: " << r.covariance_method << "\n";
  if (plan) {
    const CheckReport check = CheckAsBuilt(head, MakeAsBuiltBlock(r, "this run"), *plan, ctx.confidence);
    std::cout << "\npart verdicts (as `avs check` will give them):\n" << check.Format(head, ctx.units);
  }
  if (input->truth) std::cout << FormatTruthComparison(r, input->data, *input->truth, ctx);
  // Per-corner residuals at the solution and where corners were seen (calib/overlay.h).
  const bool corners = !input->data.observations.empty();
  const std::vector<calib::CornerResidual> corner_residuals =
      corners ? calib::IdentifiedCornerResiduals(input->data, opt, r) : std::vector<calib::CornerResidual>{};
  const std::vector<calib::CoverageMap> coverage =
      corners ? calib::CornerCoverage(input->data) : std::vector<calib::CoverageMap>{};
  if (corners) std::cout << "\n" << calib::FormatCoverage(head, coverage);
  if (!FLAGS_overlay.empty()) {
    if (!(FLAGS_overlay_scale > 0)) throw std::runtime_error("--overlay_scale must be > 0");
    const calib::Dataset dataset = calib::LoadDataset(FLAGS_dataset);
    const auto staged = calib::StageResidualOverlays(dataset, input->data, corner_residuals, FLAGS_overlay_scale,
                                                     FLAGS_overlay, &outputs);
    std::cout << staged.size() << " residual overlays in " << FLAGS_overlay << " (residuals x " << FLAGS_overlay_scale << ")\n";
  }
  std::optional<FoldsReport> folds;
  if (FLAGS_folds != 0) {
    ProgressBar fold_bar("folds", FLAGS_progress);
    folds = RunFolds(input->data, opt, FLAGS_folds, r, fold_bar.Callback());
    fold_bar.Finish();
    std::cout << folds->Format();
  }
  if (!FLAGS_json.empty()) {
    nlohmann::json j = nlohmann::json::parse(FormatIdentificationJson(r, input->data, ctx));
    if (input->detection) {
      const calib::DetectionSummary& d = *input->detection;
      j["detection"] = {{"images", d.images}, {"images_ok", d.images_ok}, {"images_skipped", d.images_skipped},
                        {"tags", d.tags}, {"dropped_unknown", d.dropped_unknown},
                        {"dropped_duplicate", d.dropped_duplicate}, {"dropped_unrefined", d.dropped_unrefined},
                        {"problems", d.problems}};
    }
    if (input->truth) {
      const TruthComparison t = CompareWithTruth(r, input->truth->link_errors);
      nlohmann::json lines = nlohmann::json::array();
      for (const auto& l : t.lines)
        lines.push_back({{"parameter", head.ErrorLabel(l.index)}, {"truth", l.truth}, {"estimate", l.estimate},
                         {"sigma", l.sigma}, {"z", l.z}, {"unit", DhIsAngular(l.index % 4) ? "rad" : "mm"}});
      j["truth_comparison"] = {{"lines", lines}, {"within_3_sigma", t.within_3_sigma},
                               {"measured", t.lines.size()}, {"max_abs_z", t.max_abs_z}, {"rms_z", t.rms_z}};
    }
    if (folds) j["folds"] = nlohmann::json::parse(folds->Json());
    nlohmann::json rows = nlohmann::json::array();
    for (const calib::CornerResidual& c : corner_residuals) {
      if (!c.ok) continue;
      rows.push_back({input->data.FrameName(c.frame), head.cameras()[c.camera].name, c.tag_id, c.corner, c.observed.x(),
                      c.observed.y(), c.residual.x(), c.residual.y()});
    }
    j["corner_residuals"] = {{"columns", {"frame", "camera", "tag", "corner", "u_px", "v_px", "du_px", "dv_px"}},
                             {"meaning", "residual = reprojected - observed at the solution (px, OpenCV pixel convention)"},
                             {"rows", rows}};
    nlohmann::json cov = nlohmann::json::array();
    for (size_t c = 0; c < coverage.size(); ++c)
      cov.push_back({{"camera", head.cameras()[c].name}, {"cols", coverage[c].cols}, {"rows", coverage[c].rows},
                     {"image_size", {coverage[c].width, coverage[c].height}}, {"counts", coverage[c].counts},
                     {"cells_covered", coverage[c].CellsCovered()}});
    j["coverage"] = cov;
    outputs.Stage(FLAGS_json, j.dump(2) + "\n");
  }
  if (!r.converged) {
    std::cerr << "avs identify: the solve did not converge (" << r.summary.termination << "); nothing written\n";
    return kExitNoConvergence;
  }
  WriteAsBuiltHead(r, *input, "identify", &outputs);
  return kExitOk;
}

}  // namespace

AVS_COMMAND("identify", "identify the as-built head (link errors, mounts, target) from a capture dataset",
            "avs identify --dataset=datasets/triclops-sim --plans=datasets/plans/triclops-table1.yaml "
            "--plan=1 --out=triclops-as-built.yaml --json=identify.json",
            {"dataset", "poses", "head", "out", "json", "plans", "plan", "threads", "progress", "overlay", "overlay_scale", "estimate_intrinsics", "loss", "loss_scale", "jacobian",
             "gauge", "assumed_pixel_noise", "joint_noise", "confidence", "max_iterations", "folds"},
            RunIdentify);

}  // namespace avs::app
