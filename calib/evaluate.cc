#include "calib/evaluate.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "calib/as_built_io.h"
#include "calib/identify_cost.h"
#include "calib/lens.h"
#include "model/kinematics.h"
#include "model/triangulation.h"

namespace avs {

namespace {

double Rms(double sum_sq, int corners) { return corners > 0 ? std::sqrt(sum_sq / (2.0 * corners)) : 0.0; }

// Least-squares triangulation (eq. 36) of every target corner seen by two or more cameras in a
// frame, through the model's camera poses, compared in the target frame with its known position.
TriangulationSummary TriangulateCorners(const CaptureData& data, const ModelToEvaluate& m,
                                        const Eigen::Isometry3d& base_from_target) {
  const Head& head = m.head;
  std::map<std::array<int, 3>, std::vector<int>> seen;  // (frame, tag, corner) -> observations
  for (size_t i = 0; i < data.observations.size(); ++i) {
    const CornerObservation& o = data.observations[i];
    seen[{o.frame, o.tag_id, o.corner}].push_back(static_cast<int>(i));
  }
  KinematicsData kin(head);
  int kin_frame = -1;
  const Eigen::Isometry3d target_from_base = base_from_target.inverse();
  std::vector<double> errors;
  std::vector<CameraView> views;
  for (const auto& [key, idx] : seen) {
    if (idx.size() < 2) continue;
    if (key[0] != kin_frame) {
      ForwardKinematics(head, data.frame_joints[key[0]], nullptr, &kin);
      kin_frame = key[0];
    }
    views.clear();
    for (int i : idx) {
      const CornerObservation& o = data.observations[i];
      CameraView v;
      Eigen::Vector2d n;
      if (!calib::Undistort(m.intrinsics[o.camera], o.pixel, &n)) continue;
      v.camera_from_base = CameraFromBase(BaseFromCamera(head, kin, o.camera));
      v.focal_length = 1.0;  // normalised image coordinates
      v.image_point = n;
      views.push_back(v);
    }
    if (views.size() < 2) continue;
    const Triangulation t = Triangulate(views.data(), static_cast<int>(views.size()));
    if (t.status != TriangulationStatus::kOk) continue;
    errors.push_back((target_from_base * t.point - data.observations[idx[0]].target_point).norm());
  }
  TriangulationSummary s;
  s.corners = static_cast<int>(errors.size());
  if (errors.empty()) return s;
  double sum = 0;
  for (double e : errors) sum += e * e, s.max = std::max(s.max, e);
  s.rms = std::sqrt(sum / errors.size());
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  s.median = errors[errors.size() / 2];
  return s;
}

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

ModelEvaluation EvaluateModel(const CaptureData& input, const ModelToEvaluate& m, const EvaluateOptions& options) {
  const Head& head = m.head;
  if (static_cast<int>(m.intrinsics.size()) != head.num_cameras())
    throw std::invalid_argument("EvaluateModel: one intrinsics per camera expected");
  CaptureData data = input;  // the same corners, seen through this model
  data.head = &head;
  data.intrinsics = m.intrinsics;
  const Eigen::Isometry3d start = StartTargetPose(data);

  // Parameter blocks: every link, mount and intrinsics block constant, the target's free.
  std::vector<std::array<double, 4>> links(head.num_links(), {0, 0, 0, 0});
  std::vector<std::array<double, kPoseBlockSize>> mounts(head.num_cameras());
  for (auto& b : mounts) b.fill(0);
  std::vector<std::array<double, kIntrinsicsSize>> intr(head.num_cameras());
  for (int c = 0; c < head.num_cameras(); ++c) intr[c] = m.intrinsics[c].ToArray();
  std::array<double, kPoseBlockSize> target{};
  target.fill(0);
  // The residual's joint-reading offsets (errors in variables, calib/identify_cost.h): held at 0,
  // a held-out frame is predicted from its readings.
  std::vector<double> joint_offsets(head.num_joints(), 0.0);

  ceres::Problem problem;
  std::vector<ceres::ResidualBlockId> ids;
  ids.reserve(data.observations.size());
  for (const CornerObservation& o : data.observations) {
    CornerResidualData rd;
    rd.head = &head;
    rd.camera = o.camera;
    rd.joints = data.frame_joints[o.frame];
    rd.start_base_point = start * o.target_point;
    rd.pixel = o.pixel;
    std::vector<double*> blocks;
    for (int link : head.chain(o.camera)) blocks.push_back(links[link].data());
    blocks.push_back(mounts[o.camera].data());
    blocks.push_back(target.data());
    blocks.push_back(intr[o.camera].data());
    blocks.push_back(joint_offsets.data());
    ceres::LossFunction* loss = nullptr;
    if (options.loss == LossKind::kHuber) loss = new ceres::HuberLoss(options.loss_scale);
    if (options.loss == LossKind::kCauchy) loss = new ceres::CauchyLoss(options.loss_scale);
    ids.push_back(problem.AddResidualBlock(MakeCornerCost(JacobianKind::kAnalytic, rd).release(), loss, blocks));
  }
  for (auto& b : links)
    if (problem.HasParameterBlock(b.data())) problem.SetParameterBlockConstant(b.data());
  if (problem.HasParameterBlock(joint_offsets.data())) problem.SetParameterBlockConstant(joint_offsets.data());
  for (int c = 0; c < head.num_cameras(); ++c) {
    if (problem.HasParameterBlock(mounts[c].data())) problem.SetParameterBlockConstant(mounts[c].data());
    if (problem.HasParameterBlock(intr[c].data())) problem.SetParameterBlockConstant(intr[c].data());
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;  // the outcome is reported in avs's words (converged or not)
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);

  ModelEvaluation e;
  e.name = m.name;
  e.note = m.note;
  e.converged = summary.termination_type == ceres::CONVERGENCE;
  e.message = summary.message;
  e.base_from_target = PoseFromBlock(target.data()) * start;
  ceres::Problem::EvaluateOptions eo;
  eo.residual_blocks = ids;
  eo.apply_loss_function = false;
  std::vector<double> r;
  if (!problem.Evaluate(eo, nullptr, &r, nullptr, nullptr))
    throw IdentifyError("model '" + m.name + "': a target corner falls behind a camera at the fitted pose");
  std::vector<double> cam_sq(head.num_cameras(), 0), frame_sq(data.num_frames(), 0);
  std::vector<int> cam_n(head.num_cameras(), 0), frame_n(data.num_frames(), 0);
  double sum = 0;
  for (size_t i = 0; i < data.observations.size(); ++i) {
    const CornerObservation& o = data.observations[i];
    const double sq = r[2 * i] * r[2 * i] + r[2 * i + 1] * r[2 * i + 1];
    sum += sq;
    cam_sq[o.camera] += sq, ++cam_n[o.camera];
    frame_sq[o.frame] += sq, ++frame_n[o.frame];
    e.max_residual = std::max(e.max_residual, std::sqrt(sq));
    if (std::sqrt(sq) > options.loss_scale) ++e.down_weighted;
  }
  e.corners = static_cast<int>(data.observations.size());
  e.rms = Rms(sum, e.corners);
  for (int c = 0; c < head.num_cameras(); ++c) e.per_camera.push_back({head.cameras()[c].name, cam_n[c], Rms(cam_sq[c], cam_n[c])});
  for (int f = 0; f < data.num_frames(); ++f) e.per_frame.push_back({data.FrameName(f), frame_n[f], Rms(frame_sq[f], frame_n[f])});
  e.triangulation = TriangulateCorners(data, m, e.base_from_target);
  return e;
}

HeldOutEvaluation EvaluateModels(const CaptureData& data, const std::vector<ModelToEvaluate>& models,
                                 const EvaluateOptions& options) {
  HeldOutEvaluation out;
  out.frames = data.num_frames();
  out.corners = static_cast<int>(data.observations.size());
  for (const ModelToEvaluate& m : models) out.models.push_back(EvaluateModel(data, m, options));
  return out;
}

std::vector<ModelToEvaluate> ModelsForEvaluation(const io::HeadFile& hf, const Head& dataset_head,
                                                 const std::vector<CameraIntrinsics>& dataset_intrinsics,
                                                 const std::optional<calib::GroundTruth>& truth) {
  const Head& nominal = hf.head;
  // Same structure: joints, links and cameras by name and order (the capture's joint readings
  // and camera indices must mean the same thing for both heads).
  auto mismatch = [&](const std::string& what) {
    throw std::runtime_error("the head file " + hf.path + " and the dataset's head differ in their " + what +
                             ": evaluate a head on a capture of the same head");
  };
  if (nominal.num_joints() != dataset_head.num_joints()) mismatch("number of joints");
  if (nominal.num_links() != dataset_head.num_links()) mismatch("number of links");
  if (nominal.num_cameras() != dataset_head.num_cameras()) mismatch("number of cameras");
  for (int j = 0; j < nominal.num_joints(); ++j)
    if (nominal.joints()[j].name != dataset_head.joints()[j].name) mismatch("joints ('" + nominal.joints()[j].name + "')");
  for (int l = 0; l < nominal.num_links(); ++l)
    if (nominal.links()[l].name != dataset_head.links()[l].name) mismatch("links ('" + nominal.links()[l].name + "')");
  for (int c = 0; c < nominal.num_cameras(); ++c)
    if (nominal.cameras()[c].name != dataset_head.cameras()[c].name || nominal.cameras()[c].link != dataset_head.cameras()[c].link)
      mismatch("cameras ('" + nominal.cameras()[c].name + "')");

  std::vector<ModelToEvaluate> models;
  models.push_back({"nominal", "the nominal head of " + hf.path + ", the dataset's intrinsics", nominal, dataset_intrinsics});
  if (hf.as_built) {
    std::vector<bool> own;
    std::vector<CameraIntrinsics> k = IntrinsicsForModel(*hf.as_built, dataset_intrinsics, &own);
    std::string which;
    for (int c = 0; c < nominal.num_cameras(); ++c)
      which += (c ? ", " : "") + nominal.cameras()[c].name + (own[c] ? ": as-built" : ": dataset");
    models.push_back({"as-built", "nominal + identified link errors and mounts; intrinsics " + which, hf.ModelForUse(), k});
  }
  if (truth) {
    models.push_back({"true", "the dataset's ground truth (link errors, mounts); the dataset's intrinsics",
                      dataset_head.WithErrors(truth->link_errors, truth->link_from_camera), dataset_intrinsics});
  }
  return models;
}

std::string HeldOutEvaluation::Format() const {
  std::ostringstream s;
  s << "held-out evaluation: " << frames << " frames, " << corners << " corners; per model only the target pose is fitted\n";
  for (const std::string& n : notes) s << "  " << n << "\n";
  for (const ModelEvaluation& m : models) s << "  " << m.name << ": " << m.note << "\n";
  auto header = [&](const char* first) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%-14s %7s", first, "corners");
    s << buf;
    for (const ModelEvaluation& m : models) {
      std::snprintf(buf, sizeof buf, " %10s", m.name.c_str());
      s << buf;
    }
    s << "\n";
  };
  auto rows = [&](std::vector<RmsLine> ModelEvaluation::*list) {
    if (models.empty()) return;
    for (size_t i = 0; i < (models[0].*list).size(); ++i) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%-14s %7d", (models[0].*list)[i].name.c_str(), (models[0].*list)[i].corners);
      s << buf;
      for (const ModelEvaluation& m : models) {
        std::snprintf(buf, sizeof buf, " %10.3f", (m.*list)[i].rms);
        s << buf;
      }
      s << "\n";
    }
  };
  s << "\nreprojection RMS, px per axis\n";
  header("camera");
  rows(&ModelEvaluation::per_camera);
  {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%-14s %7d", "all", corners);
    s << buf;
    for (const ModelEvaluation& m : models) {
      std::snprintf(buf, sizeof buf, " %10.3f", m.rms);
      s << buf;
    }
    s << "\n";
  }
  s << "\nper frame\n";
  header("frame");
  rows(&ModelEvaluation::per_frame);
  s << "\n";
  for (const ModelEvaluation& m : models) {
    s << m.name << ": RMS " << Fixed(m.rms, 3) << " px, max |r| " << Fixed(m.max_residual, 2) << " px, " << m.down_weighted
      << " corners down-weighted (|r| > loss scale)";
    if (!m.converged) s << "; target fit did NOT converge: " << m.message;
    s << "\n";
    const TriangulationSummary& t = m.triangulation;
    if (t.corners > 0)
      s << "  triangulation (" << t.corners << " corners seen by 2+ cameras, target frame): RMS " << Fixed(t.rms, 3)
        << " mm, median " << Fixed(t.median, 3) << " mm, max " << Fixed(t.max, 3) << " mm\n";
    else
      s << "  triangulation: no corner seen by two cameras in one frame\n";
  }
  return s.str();
}

std::string HeldOutEvaluation::Json() const {
  using nlohmann::json;
  json j;
  j["frames"] = frames;
  j["corners"] = corners;
  j["notes"] = notes;
  json ms = json::array();
  for (const ModelEvaluation& m : models) {
    auto lines = [](const std::vector<RmsLine>& v) {
      json a = json::array();
      for (const RmsLine& l : v) a.push_back({{"name", l.name}, {"corners", l.corners}, {"rms_px", l.rms}});
      return a;
    };
    const Eigen::Matrix3d r = m.base_from_target.linear();
    const Eigen::Vector3d t = m.base_from_target.translation();
    json rot = json::array();
    for (int i = 0; i < 3; ++i) rot.push_back({r(i, 0), r(i, 1), r(i, 2)});
    ms.push_back({{"name", m.name},
                  {"note", m.note},
                  {"converged", m.converged},
                  {"rms_px", m.rms},
                  {"max_residual_px", m.max_residual},
                  {"down_weighted", m.down_weighted},
                  {"base_from_target", {{"rotation", rot}, {"translation_mm", {t.x(), t.y(), t.z()}}}},
                  {"per_camera", lines(m.per_camera)},
                  {"per_frame", lines(m.per_frame)},
                  {"triangulation", {{"corners", m.triangulation.corners},
                                     {"rms_mm", m.triangulation.rms},
                                     {"median_mm", m.triangulation.median},
                                     {"max_mm", m.triangulation.max}}}});
  }
  j["models"] = ms;
  return j.dump(2) + "\n";
}

}  // namespace avs
