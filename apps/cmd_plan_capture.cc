// avs plan-capture: which joint positions, how many frames, which tolerances a capture can
// verify, before the head is built (calib/capture_plan.h, docs/capture-planning.md).
#include <cmath>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/support_joint_noise.h"
#include "apps/terminal.h"
#include "calib/capture_plan.h"
#include "model/io/atomic_file.h"
#include "model/io/head_file.h"
#include "model/io/plan_file.h"
#include "model/statistics.h"
#include "model/units.h"

DEFINE_string(targets, "", "more target placements (simulation files, comma-separated) to choose from beside --target");
DEFINE_int32(frames, 0, "number of frames (joint positions) to plan; 0: the smallest capture deciding every decidable error");
DEFINE_string(candidates, "random:100000", "candidate positions: random:N (drawn over the joint ranges, --seed), a grid "
              "'7' (levels per joint) or 'pan=9,tilt=5:-30:10,...' (levels[:lo:hi], deg / mm)");
DEFINE_int32(max_candidates, 4000, "keep at most this many candidates the cameras see (memory grows with it)");
DEFINE_string(joints_file, "", "candidate joint positions: a joint list (calib/capture_plan.h format) instead of --candidates");
DEFINE_double(pixel_noise, 0.1, "px per axis: the corner noise the identification will see");
DEFINE_string(encoder_noise, "", "sigma of the joint readings: one value or 'pan=0.01,tilt=0.02' (deg revolute, mm "
                                 "prismatic); default the placement's encoder_noise_sigma");
DEFINE_bool(joint_noise_given, false, "the identification will be given --joint_noise (else it estimates the joint "
                                      "sigma, which needs enough frames to be trusted)");
// Shared with `avs identify` (same module): plan for the identification that will be run.
DECLARE_bool(estimate_intrinsics);
DEFINE_bool(smallest, true, "also answer the inverse question: the smallest capture deciding every decidable error");

namespace avs::app {
namespace {

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

// --candidates: "random:N" (avs simulate's draws for --seed), "7" (levels for every joint over its
// range) or "pan=9,tilt=5:-30:10,..." (levels per joint, optionally over [lo, hi] in deg / mm).
std::vector<Eigen::VectorXd> ParseCandidates(const std::string& text, const Head& head, std::string* source) {
  auto integer = [&](const std::string& v, long hi) {
    size_t used = 0;
    long x = 0;
    try { x = std::stol(v, &used); } catch (const std::exception&) { used = 0; }
    if (used != v.size() || x < 1 || x > hi)
      throw std::runtime_error("--candidates: expected a whole number from 1 to " + std::to_string(hi) + ", got '" + v + "'");
    return static_cast<int>(x);
  };
  auto number = [&](const std::string& v) {
    size_t used = 0;
    double x = NAN;
    try { x = std::stod(v, &used); } catch (const std::exception&) { used = 0; }
    if (used != v.size() || !std::isfinite(x)) throw std::runtime_error("--candidates: expected a number, got '" + v + "'");
    return x;
  };
  if (text.rfind("random:", 0) == 0) {
    const int n = integer(text.substr(7), 10000000);
    *source = std::to_string(n) + " drawn uniformly over the joint ranges (seed " + std::to_string(FLAGS_seed) + ")";
    return calib::RandomCandidates(head, n, FLAGS_seed);
  }
  const int nj = head.num_joints();
  std::vector<int> levels(nj, 0);
  Eigen::VectorXd lo(nj), hi(nj);
  for (int j = 0; j < nj; ++j) lo[j] = head.joints()[j].lower, hi[j] = head.joints()[j].upper;
  if (text.find('=') == std::string::npos) {
    levels.assign(nj, integer(text, 1000));
  } else {
    for (const std::string& item : SplitList(text)) {
      const size_t eq = item.find('=');
      const int j = eq == std::string::npos ? -1 : head.FindJoint(item.substr(0, eq));
      if (j < 0) throw std::runtime_error("--candidates: expected joint=levels[:lo:hi] with a joint of the head, got '" + item + "'");
      std::vector<std::string> f;
      std::stringstream in(item.substr(eq + 1));
      for (std::string t; std::getline(in, t, ':');) f.push_back(t);
      if (f.size() != 1 && f.size() != 3) throw std::runtime_error("--candidates: expected levels or levels:lo:hi, got '" + item + "'");
      levels[j] = integer(f[0], 1000);
      if (f.size() == 3) {
        const Joint& joint = head.joints()[j];
        const double s = joint.type == JointType::kRevolute ? DegToRad(1) : 1;
        lo[j] = number(f[1]) * s, hi[j] = number(f[2]) * s;
        if (!(lo[j] <= hi[j]) || lo[j] < joint.lower - 1e-9 || hi[j] > joint.upper + 1e-9)
          throw std::runtime_error("--candidates: the range of '" + joint.name + "' must lie inside its limits, lo <= hi");
      }
    }
    for (int j = 0; j < nj; ++j)
      if (!levels[j]) throw std::runtime_error("--candidates: no levels for joint '" + head.joints()[j].name + "'");
  }
  *source = "a grid of";
  for (int j = 0; j < nj; ++j) *source += (j ? " x " : " ") + std::to_string(levels[j]);
  return calib::GridCandidates(head, levels, lo, hi);
}

// Same joints and cameras, by name and type: a placement written for another head is an error.
void CheckSameHead(const Head& a, const Head& b, const std::string& where) {
  bool same = a.num_joints() == b.num_joints() && a.num_cameras() == b.num_cameras() && a.num_links() == b.num_links();
  for (int j = 0; same && j < a.num_joints(); ++j)
    same = a.joints()[j].name == b.joints()[j].name && a.joints()[j].type == b.joints()[j].type;
  for (int c = 0; same && c < a.num_cameras(); ++c) same = a.cameras()[c].name == b.cameras()[c].name;
  if (!same) throw std::runtime_error(where + " describes the head '" + b.name() + "', not the --head '" + a.name() + "'");
}

struct PlacementPlan {
  std::string path;
  calib::SimulationConfig config;
  calib::CandidateInformation info;
  calib::Reach reach;
  calib::Selection selection;
  calib::CapturePrediction prediction, farthest, grid;
  calib::SmallestCapture smallest;
  int frames = 0;
};

std::string Ratio(double r) {
  char buf[32];
  if (!std::isfinite(r)) return "unmeasured";
  std::snprintf(buf, sizeof buf, "%.3g", r);
  return buf;
}

int RunPlanCapture() {
  if (FLAGS_head.empty() || FLAGS_plans.empty() || FLAGS_plan.empty())
    throw std::runtime_error("--head, --plans and --plan (the tolerances to verify) are required");
  if (FLAGS_target.empty())
    throw std::runtime_error("--target is required: a target placement, written as a simulation file (the board, "
                             "base_from_target, the cameras, the selection rule), e.g. datasets/triclops-sim/simulation.yaml");
  if (FLAGS_frames < 0) throw std::runtime_error("--frames: expected the number of frames to plan (>= 1, or 0: the smallest deciding capture)");
  if (FLAGS_frames == 0 && !FLAGS_smallest) throw std::runtime_error("--frames=0 plans the smallest deciding capture: it needs --smallest");
  const io::HeadFile hf = io::LoadHeadFile(FLAGS_head);
  const Head& head = hf.head;  // the nominal head: the planner designs before anything is built
  const io::PlanFile plans = io::LoadPlanFile(FLAGS_plans, head);
  const TolerancePlan* plan = plans.Find(FLAGS_plan);
  if (!plan) throw std::runtime_error("--plan: no plan '" + FLAGS_plan + "' in " + FLAGS_plans);
  if (!(FLAGS_pixel_noise > 0) || !std::isfinite(FLAGS_pixel_noise))
    throw std::runtime_error("--pixel_noise: expected a positive number of px");
  if (!(FLAGS_confidence > 0 && FLAGS_confidence < 1)) throw std::runtime_error("--confidence: expected a number in (0, 1)");
  std::vector<std::string> paths = {FLAGS_target};
  for (const std::string& p : SplitList(FLAGS_targets)) paths.push_back(p);

  std::vector<Eigen::VectorXd> candidates;
  std::string candidate_source;
  if (!FLAGS_joints_file.empty()) {
    candidates = calib::LoadJointList(FLAGS_joints_file, head);
    candidate_source = FLAGS_joints_file;
  } else {
    candidates = ParseCandidates(FLAGS_candidates, head, &candidate_source);
  }
  // Every output checked before any work (model/io/atomic_file.h).
  std::vector<std::string> inputs = {FLAGS_head, FLAGS_plans};
  inputs.insert(inputs.end(), paths.begin(), paths.end());
  if (!FLAGS_joints_file.empty()) inputs.push_back(FLAGS_joints_file);
  io::OutputSet outputs(inputs);
  namespace fs = std::filesystem;
  const std::string joints_out = FLAGS_out.empty() ? "" : (fs::path(FLAGS_out) / "joints.txt").string();
  const std::string sim_out = FLAGS_out.empty() ? "" : (fs::path(FLAGS_out) / "simulation.yaml").string();
  outputs.Check(joints_out), outputs.Check(sim_out), outputs.Check(FLAGS_json);

  calib::PlanOptions options;
  options.confidence = FLAGS_confidence;
  options.joint_noise_given = FLAGS_joint_noise_given;
  const double k = TwoSidedNormalQuantile(FLAGS_confidence);
  const Eigen::VectorXd tol = plan->ToleranceVector(head);
  std::vector<PlacementPlan> placed;
  for (const std::string& path : paths) {
    PlacementPlan pp;
    pp.path = path;
    pp.config = calib::LoadSimulationConfig(path);
    CheckSameHead(head, pp.config.head->head, path);
    calib::PlanScene scene = calib::SceneFromSimulation(pp.config);
    scene.head = &head;
    calib::PlanNoise noise;
    noise.pixel_sigma = FLAGS_pixel_noise;
    if (!FLAGS_encoder_noise.empty()) {
      noise.joint_sigma = ParseJointNoise(FLAGS_encoder_noise, head, "--encoder_noise");
    } else if (pp.config.encoder_noise_sigma > 0) {
      noise.joint_sigma = Eigen::VectorXd::Constant(head.num_joints(), pp.config.encoder_noise_sigma);
      for (int j = 0; j < head.num_joints(); ++j)
        if (head.joints()[j].type == JointType::kPrismatic)
          throw std::runtime_error(path + ": encoder_noise_sigma is for revolute joints; give --encoder_noise for the prismatic ones");
    } else {
      throw std::runtime_error("--encoder_noise: the placement " + path + " gives no encoder_noise_sigma; say how noisy the joint readings are");
    }
    {
      ProgressBar bar("candidates", FLAGS_progress);
      pp.info = calib::EvaluateCandidates(scene, candidates, noise, FLAGS_estimate_intrinsics, {}, bar.Callback(), FLAGS_max_candidates);
    }
    if (pp.info.size() < std::max(1, FLAGS_frames))
      throw std::runtime_error(path + ": only " + std::to_string(pp.info.size()) + " of " + std::to_string(candidates.size()) +
                               " candidate positions let every camera see " + std::to_string(scene.min_tags) + " tags; " +
                               std::to_string(FLAGS_frames) + " frames are asked for (more candidates, or lower selection.min_tags)");
    pp.reach = calib::AnalyseReach(pp.info, tol, options);
    if (pp.reach.targets.empty())
      throw std::runtime_error("no toleranced error of plan '" + plan->name + "' can be measured on its own from " + path);
    if (FLAGS_smallest) {
      ProgressBar bar("smallest capture", FLAGS_progress);
      pp.smallest = calib::FindSmallestCapture(pp.info, head, *plan, options, {}, bar.Callback());
    }
    if (FLAGS_frames == 0 && !pp.smallest.possible) {
      if (paths.size() == 1) throw std::runtime_error("--frames=0: no capture from these candidates decides every measurable error: " + pp.smallest.why);
      continue;  // another placement may
    }
    pp.frames = FLAGS_frames ? FLAGS_frames : pp.smallest.frames;
    pp.selection = FLAGS_frames ? calib::SelectFrames(pp.info, tol, pp.reach.targets, pp.frames, options) : pp.smallest.plan;
    pp.prediction = calib::PredictCapture(pp.info, pp.selection.chosen, head, plan, options, pp.reach.targets);
    pp.farthest = calib::PredictCapture(pp.info, calib::FarthestPointSubset(pp.info, head, pp.frames), head, plan, options,
                                        pp.reach.targets);
    {  // A regular grid of the same size, as a naive capture would take it.
      const calib::CandidateInformation grid =
          calib::EvaluateCandidates(scene, calib::RegularGridPositions(scene, pp.frames), noise, FLAGS_estimate_intrinsics);
      std::vector<int> all(grid.size());
      for (int f = 0; f < grid.size(); ++f) all[f] = f;
      pp.grid = calib::PredictCapture(grid, all, head, plan, options, pp.reach.targets);
    }
    placed.push_back(std::move(pp));
  }
  if (placed.empty()) throw std::runtime_error("--frames=0: no placement allows a capture that decides every measurable error");
  // The placement of the best plan: the fewest frames when planning the smallest capture, else
  // the lowest max sigma/tol.
  size_t best = 0;
  for (size_t i = 1; i < placed.size(); ++i)
    if (FLAGS_frames ? placed[i].selection.achieved < placed[best].selection.achieved : placed[i].frames < placed[best].frames)
      best = i;
  const int frames = placed[best].frames;
  const PlacementPlan& pb = placed[best];

  // The report.
  const io::FileUnits& units = hf.units;
  auto in_units = [&](int i, double v) {
    char buf[48];
    const bool ang = DhIsAngular(i % 4);
    std::snprintf(buf, sizeof buf, "%.3g %s", v / (ang ? units.angle.radians : units.length.millimetres),
                  (ang ? units.angle.name : units.length.name).c_str());
    return std::string(buf);
  };
  std::ostringstream out;
  out << "avs plan-capture: " << head.name() << ", plan '" << plan->name << "' of " << FLAGS_plans << ", confidence "
      << FLAGS_confidence << " (k = " << Ratio(k) << ")\n";
  out << "decidable: measured on its own and k*sigma < tol, i.e. sigma/tol < " << Ratio(1 / k)
      << " (a PASS is reachable; a FAIL always is). One model: avs identify's residual and Jacobian.\n";
  out << "noise: pixel " << FLAGS_pixel_noise << " px per axis; joint readings";
  for (int j = 0; j < head.num_joints(); ++j) {
    const bool rev = head.joints()[j].type == JointType::kRevolute;
    out << " " << head.joints()[j].name << " " << Ratio(rev ? RadToDeg(pb.info.noise.joint_sigma[j]) : pb.info.noise.joint_sigma[j])
        << (rev ? " deg" : " mm");
  }
  out << (FLAGS_joint_noise_given ? " (to be given to identify)\n" : " (identify estimates them)\n");
  out << "intrinsics: " << (FLAGS_estimate_intrinsics ? "estimated by identify (--estimate_intrinsics)" : "held at the placement's")
      << "\n";
  out << "candidates: " << candidates.size() << " (" << candidate_source << ")\n";
  for (const PlacementPlan& pp : placed) {
    out << "placement " << pp.path << ": " << pp.info.size() << " candidates let every camera see the target; max sigma/tol at "
        << pp.frames << " frames " << Ratio(pp.selection.achieved);
    if (pp.smallest.possible) out << "; smallest deciding capture " << pp.smallest.frames << " frames";
    out << "\n";
  }
  if (placed.size() > 1) out << "chosen placement: " << pb.path << " (one placement per capture: identify has one target pose)\n";
  if (!pb.reach.never.empty()) {
    out << "never decidable from this placement (no subset of the candidates measures them on their own, or the "
           "plan tolerances them at 0):\n";
    for (size_t i = 0; i < pb.reach.never.size(); ++i)
      out << "  " << head.ErrorLabel(pb.reach.never[i]) << ": " << pb.reach.never_why[i] << "\n";
  }
  const calib::Selection& s = pb.selection;
  out << "plan: " << frames << " frames, " << pb.prediction.corners << " corners; max sigma/tol " << Ratio(s.achieved)
      << " over the " << pb.reach.targets.size() << " errors a capture can measure; relaxation bound " << Ratio(s.bound)
      << " (no " << frames << " of these candidates do better), achieved/bound " << Ratio(s.achieved / s.bound) << "\n";
  out << "beside it: avs simulate's farthest-point choice of " << frames << " of the same candidates: max sigma/tol "
      << Ratio(pb.farthest.max_ratio) << "; a regular grid of " << frames << " positions: " << Ratio(pb.grid.max_ratio)
      << "\n";
  char line[256];
  std::snprintf(line, sizeof line, "%-16s %12s %12s %10s %10s %10s  %s\n", "error", "tolerance", "sigma", "sigma/tol", "farthest",
                "grid", "decidable");
  out << line;
  for (int i : pb.reach.targets) {
    const calib::ErrorPrediction& e = pb.prediction.errors[i];
    std::snprintf(line, sizeof line, "%-16s %12s %12s %10s %10s %10s  %s\n", e.label.c_str(), in_units(i, e.tolerance).c_str(),
                  e.measured ? in_units(i, e.sigma).c_str() : "-", Ratio(e.ratio).c_str(),
                  Ratio(pb.farthest.errors[i].ratio).c_str(), Ratio(pb.grid.errors[i].ratio).c_str(), e.decidable ? "yes" : "no");
    out << line;
  }
  if (!pb.prediction.combinations.empty()) {
    out << "estimable combinations of the unmeasured errors (sigma predicted):\n";
    for (const EstimableCombination& c : pb.prediction.combinations)
      out << "  " << c.Describe(pb.info.layout.labels) << ": sigma " << Ratio(c.sigma) << " (internal units, rad/mm)\n";
  }
  out << "parts (" << pb.prediction.decidable_parts << " of " << pb.prediction.parts.size() << " decidable):\n";
  for (const calib::PartPrediction& p : pb.prediction.parts)
    out << "  " << p.name << ": " << (p.decidable ? "decidable" : "not decidable: " + p.reason) << "\n";
  if (!pb.prediction.trusted) out << "warning: identify would not trust its noise model: " << pb.prediction.noise.note << "\n";
  if (FLAGS_smallest) {
    if (pb.smallest.possible)
      out << "smallest capture deciding every decidable error: " << pb.smallest.frames << " frames (max sigma/tol "
          << Ratio(pb.smallest.plan.achieved) << "); no capture of fewer than " << pb.smallest.lower_bound
          << " of these candidates can (relaxation bound)\n";
    else
      out << "no capture from these candidates decides every measurable error: " << pb.smallest.why << "\n";
  }
  std::cout << out.str();

  std::vector<Eigen::VectorXd> joints;
  for (int f : s.chosen) joints.push_back(pb.info.joints[f]);
  std::ostringstream comment;
  comment << "avs plan-capture: " << frames << " frames for " << head.name() << ", plan '" << plan->name
          << "', placement " << pb.path << "\nmax sigma/tol " << Ratio(s.achieved) << " (bound " << Ratio(s.bound)
          << "), pixel noise " << FLAGS_pixel_noise << " px";
  if (!joints_out.empty()) {
    outputs.Stage(joints_out, calib::FormatJointList(head, joints, comment.str()));
    double encoder = pb.config.encoder_noise_sigma;
    for (int j = 0; j < head.num_joints(); ++j)
      if (head.joints()[j].type == JointType::kRevolute) encoder = pb.info.noise.joint_sigma[j];
    outputs.Stage(sim_out, calib::FormatSimulationSkeleton(pb.config, FLAGS_head, FLAGS_plans, plan->name, joints, encoder,
                                                           FLAGS_out, comment.str().substr(0, comment.str().find('\n'))));
  }
  if (!FLAGS_json.empty()) {
    nlohmann::json j;
    j["schema_version"] = 1;
    j["head"] = head.name(), j["plan"] = plan->name, j["placement"] = pb.path, j["frames"] = frames;
    j["confidence"] = FLAGS_confidence, j["k"] = k, j["pixel_noise_px"] = FLAGS_pixel_noise;
    j["estimate_intrinsics"] = FLAGS_estimate_intrinsics;
    j["max_sigma_over_tol"] = s.achieved, j["bound"] = s.bound, j["farthest_point_max_sigma_over_tol"] = pb.farthest.max_ratio;
    j["grid_max_sigma_over_tol"] = pb.grid.max_ratio;
    j["decidable_below"] = 1 / k;
    for (const calib::ErrorPrediction& e : pb.prediction.errors) {
      nlohmann::json o = {{"error", e.label}, {"tolerance", e.tolerance}, {"measured", e.measured}, {"decidable", e.decidable}};
      if (e.measured) o["sigma"] = e.sigma;
      if (e.measured && e.tolerance > 0) o["sigma_over_tol"] = e.ratio;
      for (const auto& [key, pred] : {std::pair<const char*, const calib::CapturePrediction*>{"farthest_sigma_over_tol", &pb.farthest},
                                      {"grid_sigma_over_tol", &pb.grid}})
        if (pred->errors[e.index].measured && e.tolerance > 0) o[key] = pred->errors[e.index].ratio;
      if (!e.measured) o["weak"] = e.weak;
      j["errors"].push_back(o);
    }
    for (const calib::PartPrediction& p : pb.prediction.parts)
      j["parts"].push_back({{"part", p.name}, {"decidable", p.decidable}, {"reason", p.reason}});
    if (FLAGS_smallest) {
      j["smallest"] = {{"possible", pb.smallest.possible}, {"frames", pb.smallest.frames},
                       {"lower_bound", pb.smallest.lower_bound}, {"why", pb.smallest.why}};
    }
    for (const Eigen::VectorXd& q : joints) j["joints_rad_mm"].push_back(std::vector<double>(q.data(), q.data() + q.size()));
    outputs.Stage(FLAGS_json, j.dump(2) + "\n");
  }
  for (const std::string& p : outputs.Commit()) std::cout << "wrote " << p << "\n";
  return kExitOk;
}

}  // namespace

AVS_COMMAND("plan-capture", "plan a capture: joint positions that make the tolerances decidable, before the head is built",
            "avs plan-capture --head=datasets/heads/triclops.yaml --plans=datasets/plans/triclops-table1.yaml --plan=1 "
            "--target=datasets/triclops-sim/simulation.yaml --frames=45 --out=my-plan",
            {"head", "plans", "plan", "target", "targets", "frames", "candidates", "max_candidates", "seed", "joints_file", "pixel_noise",
             "encoder_noise", "joint_noise_given", "estimate_intrinsics", "confidence", "smallest", "out", "json", "progress"},
            RunPlanCapture);

}  // namespace avs::app
