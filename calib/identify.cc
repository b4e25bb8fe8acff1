#include "calib/identify.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <exception>
#include <iomanip>
#include <map>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <sstream>
#include <tuple>

#include "calib/plausibility.h"
#include "model/kinematics.h"
#include "model/parallel.h"
#include "model/units.h"

namespace avs {

const char* LossKindName(LossKind kind) {
  switch (kind) {
    case LossKind::kNone: return "none";
    case LossKind::kHuber: return "huber";
    case LossKind::kCauchy: return "cauchy";
  }
  return "?";
}

const char* GaugeModeName(GaugeMode mode) { return mode == GaugeMode::kFix ? "fix" : "prior"; }

bool IdentifyOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (loss != LossKind::kNone && !(loss_scale > 0)) return fail("loss_scale must be > 0 px");
  if (!(assumed_pixel_noise > 0)) return fail("assumed_pixel_noise must be > 0 px");
  if (!(rank_tolerance > 0 && rank_tolerance < 1)) return fail("rank_tolerance must be in (0, 1)");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (joint_noise.size() && !(joint_noise.array() > 0).all()) return fail("joint_noise: every value must be > 0");
  if (!(min_redundancy > 0)) return fail("min_redundancy must be > 0");
  if (gauge == GaugeMode::kPrior) {
    if (link_error_tolerance.size() == 0) return fail("gauge 'prior' needs the link-error tolerances of a plan");
    if (!(link_error_tolerance.array() > 0).all()) return fail("gauge 'prior' needs every tolerance > 0");
  }
  return true;
}

int IdentifyProblem::LocalSize(int frame) const {
  return data->head->num_joints() + 6 * static_cast<int>(frame_free[frame].size());
}

int IdentifyProblem::LocalTargetOffset(int frame, int target) const {
  const std::vector<int>& f = frame_free[frame];
  for (size_t k = 0; k < f.size(); ++k)
    if (f[k] == target) return data->head->num_joints() + 6 * static_cast<int>(k);
  return -1;
}

std::vector<Eigen::VectorXd> IdentifyProblem::ZeroLocal() const {
  std::vector<Eigen::VectorXd> v(data->num_frames());
  for (int f = 0; f < data->num_frames(); ++f) v[f] = Eigen::VectorXd::Zero(LocalSize(f));
  return v;
}

namespace {

void CheckData(const CaptureData& data, const IdentifyOptions& options) {
  if (!data.head) throw IdentifyError("no head given");
  const Head& head = *data.head;
  const std::vector<TargetMount> targets = data.Targets();
  bool any_free = false;
  for (size_t t = 0; t < targets.size(); ++t) {
    const TargetMount& tm = targets[t];
    any_free |= tm.placement == TargetPlacement::kFree;
    if (tm.placement == TargetPlacement::kOnLink && (tm.link < 0 || tm.link >= head.num_links()))
      throw IdentifyError("target '" + tm.name + "': carried by link " + std::to_string(tm.link) + ", the head has " +
                          std::to_string(head.num_links()) + " links");
    if (tm.placement != TargetPlacement::kOnLink && tm.link != -1)
      throw IdentifyError("target '" + tm.name + "': a " + TargetPlacementName(tm.placement) +
                          " target hangs from no link (link must be -1)");
  }
  if (head.num_joints() < 1 && !any_free)
    throw IdentifyError("the head has no joints and no target moves: nothing changes between frames (a camera or "
                        "rig is calibrated with a moving target: avs calibrate)");
  if (static_cast<int>(data.intrinsics.size()) != head.num_cameras())
    throw IdentifyError("intrinsics: " + std::to_string(data.intrinsics.size()) + " given, the head has " +
                        std::to_string(head.num_cameras()) + " cameras");
  if (options.joint_noise.size() && options.joint_noise.size() != head.num_joints())
    throw IdentifyError("joint_noise: " + std::to_string(options.joint_noise.size()) + " values, the head has " +
                        std::to_string(head.num_joints()) + " joints");
  if (options.gauge == GaugeMode::kPrior && options.link_error_tolerance.size() != head.num_errors())
    throw IdentifyError("link_error_tolerance: " + std::to_string(options.link_error_tolerance.size()) +
                        " values, the head has " + std::to_string(head.num_errors()) + " link errors");
  for (int f = 0; f < data.num_frames(); ++f)
    if (data.frame_joints[f].size() != head.num_joints())
      throw IdentifyError("frame " + data.FrameName(f) + ": " + std::to_string(data.frame_joints[f].size()) +
                          " joint values, the head has " + std::to_string(head.num_joints()) +
                          (data.frame_joints[f].size() == 0 ? " (a frame without joint readings)" : ""));
  for (size_t i = 0; i < data.observations.size(); ++i) {
    const CornerObservation& o = data.observations[i];
    if (o.frame < 0 || o.frame >= data.num_frames() || o.camera < 0 || o.camera >= head.num_cameras())
      throw IdentifyError("observation " + std::to_string(i) + ": frame or camera index out of range");
    if (o.target < 0 || o.target >= static_cast<int>(targets.size()))
      throw IdentifyError("observation " + std::to_string(i) + ": target " + std::to_string(o.target) + ", the capture has " +
                          std::to_string(targets.size()) + " target(s)");
    if (!o.pixel.allFinite() || !o.target_point.allFinite())
      throw IdentifyError("observation " + std::to_string(i) + ": not a finite number");
  }
}

// Pointers for a residual's blocks into x and the frame's local vector.
std::vector<double*> Pointers(const std::vector<BlockRef>& refs, double* x, double* local) {
  std::vector<double*> b;
  for (const BlockRef& r : refs) {
    switch (r.where) {
      case BlockRef::Where::kGlobal: b.push_back(x + r.offset); break;
      case BlockRef::Where::kLocal: b.push_back(local ? local + r.offset : nullptr); break;
      case BlockRef::Where::kConstant: b.push_back(const_cast<double*>(r.constant)); break;
    }
  }
  return b;
}

}  // namespace

std::vector<BlockRef> CornerBlockRefs(const IdentifyProblem& p, int i) {
  const CornerObservation& o = p.data->observations[i];
  const Head& head = *p.data->head;
  const CornerResidualData& d = p.corners[i];
  std::vector<BlockRef> b;
  for (int link : ResidualLinks(head, head.cameras()[o.camera].link, d.target_link))
    b.push_back({BlockRef::Where::kGlobal, p.layout.LinkOffset(link), 4, nullptr});
  b.push_back({BlockRef::Where::kGlobal, p.layout.MountOffset(o.camera), 6, nullptr});
  if (p.layout.target_block[o.target] >= 0)
    b.push_back({BlockRef::Where::kGlobal, p.layout.TargetOffset(o.target), 6, nullptr});
  else
    b.push_back({BlockRef::Where::kLocal, p.LocalTargetOffset(o.frame, o.target), 6, nullptr});
  if (p.layout.intrinsics)
    b.push_back({BlockRef::Where::kGlobal, p.layout.IntrinsicsOffset(o.camera), kIntrinsicsSize, nullptr});
  else
    b.push_back({BlockRef::Where::kConstant, 0, kIntrinsicsSize, p.fixed_intrinsics[o.camera].data()});
  b.push_back({BlockRef::Where::kLocal, 0, head.num_joints(), nullptr});
  return b;
}

namespace {

// Per frame, the observations in the problem (p.use) and with include[i] (all when null).
std::vector<std::vector<int>> CornersByFrame(const IdentifyProblem& p, const std::vector<bool>* include) {
  std::vector<std::vector<int>> by(p.data->num_frames());
  for (size_t i = 0; i < p.data->observations.size(); ++i)
    if (p.use[i] && (!include || (*include)[i])) by[p.data->observations[i].frame].push_back(static_cast<int>(i));
  return by;
}

// Per frame, whether it has any residual (used corners or extra terms).
std::vector<bool> FramesInProblem(const IdentifyProblem& p, const std::vector<std::vector<int>>& by_frame) {
  std::vector<bool> in(p.data->num_frames(), false);
  for (int f = 0; f < p.data->num_frames(); ++f) in[f] = !by_frame[f].empty();
  for (const IdentifyProblem::ResidualTerm& t : p.extra_terms) in[t.frame] = true;
  return in;
}

// Per view (frame, camera, target), the observations in the problem (p.use) and with include[i]
// (all when null), views in order of their first corner; `frame` of each view.
struct Views {
  std::vector<std::vector<int>> corners;
  std::vector<int> frame;
};
Views ViewsOf(const IdentifyProblem& p, const std::vector<int>& idx) {
  Views v;
  std::map<std::tuple<int, int, int>, int> index;
  for (int i : idx) {
    const CornerObservation& o = p.data->observations[i];
    auto [it, added] = index.emplace(std::make_tuple(o.frame, o.camera, o.target), static_cast<int>(v.corners.size()));
    if (added) v.corners.emplace_back(), v.frame.push_back(o.frame);
    v.corners[it->second].push_back(i);
  }
  return v;
}

// Joint-noise start value for variance-component estimation: 0.01° or 0.01 mm.
Eigen::VectorXd DefaultJointSigma(const Head& head) {
  Eigen::VectorXd s(head.num_joints());
  for (int j = 0; j < head.num_joints(); ++j)
    s[j] = head.joints()[j].type == JointType::kRevolute ? DegToRad(0.01) : 0.01;
  return s;
}

}  // namespace

Eigen::VectorXd GaugeBound(const IdentifyLayout& layout) {
  Eigen::VectorXd b(layout.size());
  for (int i = 0; i < layout.size(); ++i) {
    const int k = i - layout.BlockStart(i);
    switch (layout.KindOf(i)) {
      case IdentifyLayout::Kind::kLinkError: b[i] = DhIsAngular(i % 4) ? DegToRad(5) : 10; break;
      case IdentifyLayout::Kind::kMount: b[i] = k < 3 ? 20 : DegToRad(10); break;
      case IdentifyLayout::Kind::kTarget: b[i] = k < 3 ? 200 : DegToRad(20); break;
      case IdentifyLayout::Kind::kIntrinsics: b[i] = k < 4 ? 100 : 1; break;
      case IdentifyLayout::Kind::kDevice: b[i] = k < 3 ? 200 : DegToRad(20); break;
      case IdentifyLayout::Kind::kTool: b[i] = k < 3 ? 20 : DegToRad(10); break;
    }
  }
  return b;
}

namespace {

// The frame of a pose measurement: the data's frame with its id. Throws IdentifyError where none
// is, or where the frame's readings differ from the measurement's.
int PoseFrame(const CaptureData& data, const std::map<std::string, int>& by_id, const PoseMeasurement& m) {
  const Head& head = *data.head;
  const std::string where = m.file + ":" + std::to_string(m.line) + ": pose measurement '" + m.id + "'";
  auto it = by_id.find(m.id);
  if (it == by_id.end())
    throw IdentifyError(where + ": the capture has no frame with this id (AddPoseFrames appends the pose-only frames)");
  const Eigen::VectorXd& q = data.frame_joints[it->second];
  if (q.size() != m.joints.size())
    throw IdentifyError(where + ": " + std::to_string(m.joints.size()) + " joint readings, the frame has " +
                        std::to_string(q.size()));
  for (int j = 0; j < q.size(); ++j) {
    if (std::abs(q[j] - m.joints[j]) <= kPoseFrameJointTolerance) continue;
    const bool rev = head.joints()[j].type == JointType::kRevolute;
    char buf[200];
    std::snprintf(buf, sizeof buf, ": joint '%s' reads %.6f %s here and %.6f %s in the capture's frame of the same id",
                  head.joints()[j].name.c_str(), rev ? RadToDeg(m.joints[j]) : m.joints[j], rev ? "deg" : "mm",
                  rev ? RadToDeg(q[j]) : q[j], rev ? "deg" : "mm");
    throw IdentifyError(where + buf + " (a frame's pose and its images share one joint reading; a different reading is "
                                      "another frame and needs another id)");
  }
  return it->second;
}

std::map<std::string, int> FramesById(const CaptureData& data) {
  std::map<std::string, int> by_id;
  for (int f = 0; f < data.num_frames(); ++f) by_id.emplace(data.FrameName(f), f);
  return by_id;
}

IdentifyProblem BuildProblem(const CaptureData& data, const IdentifyOptions& options, const PoseMeasurementSet* poses) {
  std::string why;
  if (!options.IsValid(&why)) throw IdentifyError("identify options: " + why);
  CheckData(data, options);
  const Head& head = *data.head;
  const std::vector<TargetMount> targets = data.Targets();
  std::vector<std::string> warnings;
  const int m = static_cast<int>(data.observations.size());
  // Frames with a pose measurement, and the unknowns the pose blocks add.
  std::vector<bool> posed(data.num_frames(), false);
  int pose_rows = 0, pose_unknowns = 0;
  if (poses) {
    const std::map<std::string, int> by_id = FramesById(data);
    for (const PoseMeasurement& pm : poses->measurements) posed[PoseFrame(data, by_id, pm)] = true;
    pose_rows = kPoseResiduals * poses->num_measurements();
    for (const std::vector<PoseFrameMount>* v : {&poses->devices, &poses->tools})
      for (const PoseFrameMount& d : *v) pose_unknowns += d.known ? 0 : 6;
    if (poses->num_measurements() == 0) throw IdentifyError(poses->path + ": no pose measurements");
  }
  const bool pose_only = poses && m == 0;
  if (pose_only && options.estimate_intrinsics)
    throw IdentifyError("intrinsics cannot be estimated from pose measurements alone (the capture has no corners)");
  // Unknowns: without corners only the link errors and the pose blocks (the rest is held).
  const int n = (pose_only ? head.num_errors() : IdentifyLayout(head, targets, options.estimate_intrinsics).size()) +
                pose_unknowns;
  // Coverage: every camera must see a target somewhere; report views with no tag (not in
  // frames that have a pose measurement and no corner: those were taken for the poses).
  std::vector<std::vector<int>> per_view(data.num_frames(), std::vector<int>(head.num_cameras(), 0));
  std::vector<int> per_frame(data.num_frames(), 0);
  for (const CornerObservation& o : data.observations) ++per_view[o.frame][o.camera], ++per_frame[o.frame];
  std::vector<int> per_camera(head.num_cameras(), 0);
  for (int f = 0; f < data.num_frames(); ++f)
    for (int c = 0; c < head.num_cameras(); ++c) {
      per_camera[c] += per_view[f][c];
      if (per_view[f][c] == 0 && !(posed[f] && per_frame[f] == 0))
        warnings.push_back("frame " + data.FrameName(f) + ": camera '" + head.cameras()[c].name + "' sees no tag");
    }
  if (!pose_only)
    for (int c = 0; c < head.num_cameras(); ++c)
      if (per_camera[c] == 0)
        throw IdentifyError("camera '" + head.cameras()[c].name + "' sees no tag in any frame: mount[" +
                            head.cameras()[c].name + "] cannot be determined");
  if (2 * m + pose_rows < n)
    throw IdentifyError(std::to_string(m) + " corners" +
                        (poses ? " and " + std::to_string(pose_rows / kPoseResiduals) + " pose measurements" : "") +
                        " (" + std::to_string(2 * m + pose_rows) + " residuals) cannot determine " + std::to_string(n) +
                        " unknowns; add frames");
  // Start: nominal head, nominal mounts, the targets from solvePnP (nothing to start from, and
  // nothing that needs a start, without corners).
  TargetStarts starts;
  if (pose_only) {
    starts.pose.assign(targets.size(), Eigen::Isometry3d::Identity());
    starts.free.resize(targets.size());
  } else {
    starts = StartTargetPoses(data, targets);
  }
  IdentifyProblem p = BuildIdentifyProblemAt(data, options, starts);
  if (pose_only) {
    // The cameras and targets are not observed: held, their columns out of the information.
    p.reference.clear();
    for (int k = p.layout.MountOffset(0); k < p.layout.IntrinsicsOffset(0); ++k) p.reference.push_back(k);
    if (!p.reference.empty())
      p.reference_note = "pose measurements only (no corners): the camera mounts and target poses take no part and are "
                         "held at their nominal values (not identified)";
  }
  if (poses) AddPoseMeasurements(*poses, &p);
  warnings.insert(warnings.end(), p.skipped.begin(), p.skipped.end());
  p.warnings = std::move(warnings);
  return p;
}

}  // namespace

IdentifyProblem BuildIdentifyProblem(const CaptureData& data, const IdentifyOptions& options) {
  return BuildProblem(data, options, nullptr);
}

IdentifyProblem BuildIdentifyProblem(const CaptureData& data, const IdentifyOptions& options,
                                     const PoseMeasurementSet& poses) {
  return BuildProblem(data, options, &poses);
}

std::vector<int> AddPoseFrames(const PoseMeasurementSet& poses, CaptureData* data) {
  if (!data->head) throw IdentifyError("no head given");
  for (int f = static_cast<int>(data->frame_ids.size()); f < data->num_frames(); ++f)
    data->frame_ids.push_back(data->FrameName(f));
  std::map<std::string, int> by_id = FramesById(*data);
  std::vector<int> frame;
  for (const PoseMeasurement& m : poses.measurements) {
    if (!by_id.count(m.id)) {
      by_id[m.id] = data->num_frames();
      data->frame_joints.push_back(m.joints);
      data->frame_ids.push_back(m.id);
    }
    frame.push_back(PoseFrame(*data, by_id, m));
  }
  return frame;
}

void AddPoseMeasurements(const PoseMeasurementSet& set, IdentifyProblem* p) {
  const CaptureData& data = *p->data;
  const Head& head = *data.head;
  IdentifyProblem::PoseObservations& po = p->poses;
  if (!po.residuals.empty()) throw IdentifyError(set.path + ": the problem has pose measurements already");
  const std::map<std::string, int> by_id = FramesById(data);
  std::vector<int> frames;
  for (const PoseMeasurement& m : set.measurements) frames.push_back(PoseFrame(data, by_id, m));
  po.devices = set.devices;
  po.tools = set.tools;
  po.start = StartPoses(head, set);
  for (const PoseFrameMount& d : set.devices)
    po.device_block.push_back(d.known ? -1 : p->layout.AddPoseBlock(IdentifyLayout::Kind::kDevice, d.name, d.link));
  for (const PoseFrameMount& t : set.tools)
    po.tool_block.push_back(t.known ? -1 : p->layout.AddPoseBlock(IdentifyLayout::Kind::kTool, t.name, t.link));
  const int old = static_cast<int>(p->start.size());
  p->start.conservativeResize(p->layout.size());
  p->start.tail(p->layout.size() - old).setZero();
  const int nq = head.num_joints();
  for (int i = 0; i < set.num_measurements(); ++i) {
    const PoseMeasurement& m = set.measurements[i];
    const PoseResidualData d = PoseResidualFor(head, set, po.start, i);
    IdentifyProblem::ResidualTerm t;
    t.frame = frames[i];
    t.rows = kPoseResiduals;
    t.name = m.file + ":" + std::to_string(m.line) + ": pose measurement '" + m.id + "'";
    const std::vector<int> links = PoseCostLinks(head, d.device_link, d.tool_link);
    for (int l : links) t.blocks.push_back({BlockRef::Where::kGlobal, p->layout.LinkOffset(l), 4, nullptr});
    const int device = po.device_block[m.device], tool = po.tool_block[m.tool];
    if (device >= 0) t.blocks.push_back({BlockRef::Where::kGlobal, device, 6, nullptr});
    if (tool >= 0) t.blocks.push_back({BlockRef::Where::kGlobal, tool, 6, nullptr});
    t.blocks.push_back({BlockRef::Where::kLocal, 0, nq, nullptr});
    // A known device or tool has no block: its correction is held at 0 inside the term.
    const int nl = static_cast<int>(links.size());
    const bool has_device = device >= 0, has_tool = tool >= 0;
    t.evaluate = [d, nl, has_device, has_tool](double const* const* params, double* r, double** jac) {
      static const double kZero[6] = {0, 0, 0, 0, 0, 0};
      std::vector<const double*> full;
      std::vector<double*> fj;
      int k = 0;
      auto take = [&](bool present) {
        full.push_back(present ? params[k] : kZero);
        fj.push_back(present && jac ? jac[k] : nullptr);
        k += present;
      };
      for (int l = 0; l < nl; ++l) take(true);
      take(has_device);
      take(has_tool);
      take(true);
      EvaluatePoseAnalytic(d, full.data(), r, jac ? fj.data() : nullptr);
      for (int row = 0; row < kPoseResiduals; ++row)
        if (!std::isfinite(r[row])) return false;
      return true;
    };
    po.term.push_back(static_cast<int>(p->extra_terms.size()));
    p->extra_terms.push_back(std::move(t));
    po.residuals.push_back(d);
    po.device.push_back(m.device);
    po.frame.push_back(frames[i]);
  }
}

std::vector<Vector6d> EvaluatePoses(const IdentifyProblem& p, const Eigen::VectorXd& x0,
                                    const std::vector<Eigen::VectorXd>& dq0) {
  Eigen::VectorXd x = x0;
  std::vector<Eigen::VectorXd> dq = dq0;
  const IdentifyProblem::PoseObservations& po = p.poses;
  std::vector<Vector6d> out;
  for (size_t i = 0; i < po.residuals.size(); ++i) {
    const IdentifyProblem::ResidualTerm& t = p.extra_terms[po.term[i]];
    const std::vector<double*> blocks = Pointers(t.blocks, x.data(), dq[t.frame].data());
    std::vector<const double*> cb(blocks.begin(), blocks.end());
    Vector6d r;
    if (!t.evaluate(cb.data(), r.data(), nullptr)) r.setConstant(NAN);
    r.head<3>() *= po.residuals[i].sigma_position;
    r.tail<3>() *= po.residuals[i].sigma_angle;
    out.push_back(r);
  }
  return out;
}

IdentifyProblem BuildIdentifyProblemAt(const CaptureData& data, const IdentifyOptions& options,
                                       const Eigen::Isometry3d& start_base_from_target) {
  const std::vector<TargetMount> targets = data.Targets();
  if (targets.size() != 1 || targets[0].placement != TargetPlacement::kStatic)
    throw IdentifyError("a start pose for one static target was given, the capture has " +
                        std::to_string(targets.size()) + " target(s) (first: " +
                        TargetPlacementName(targets[0].placement) + ")");
  TargetStarts starts;
  starts.pose = {start_base_from_target};
  starts.free.resize(1);
  return BuildIdentifyProblemAt(data, options, starts);
}

IdentifyProblem BuildIdentifyProblemAt(const CaptureData& data, const IdentifyOptions& options,
                                       const TargetStarts& starts) {
  const Head& head = *data.head;
  IdentifyProblem p;
  p.data = &data;
  p.targets = data.Targets();
  const int nt = static_cast<int>(p.targets.size());
  if (static_cast<int>(starts.pose.size()) != nt || static_cast<int>(starts.free.size()) != nt)
    throw IdentifyError("target starts: " + std::to_string(starts.pose.size()) + " given for " + std::to_string(nt) +
                        " target(s)");
  p.layout = IdentifyLayout(head, p.targets, options.estimate_intrinsics);
  p.target_starts = starts;
  const int n = p.layout.size();
  const int m = static_cast<int>(data.observations.size());
  if (p.targets[0].placement == TargetPlacement::kStatic) p.start_base_from_target = starts.pose[0];
  p.start = Eigen::VectorXd::Zero(n);
  p.fixed_intrinsics.resize(head.num_cameras());
  for (int c = 0; c < head.num_cameras(); ++c) {
    p.fixed_intrinsics[c] = data.intrinsics[c].ToArray();
    if (p.layout.intrinsics)
      for (int k = 0; k < kIntrinsicsSize; ++k) p.start[p.layout.IntrinsicsOffset(c) + k] = p.fixed_intrinsics[c][k];
  }
  p.corners.resize(m);
  p.use.assign(m, true);
  p.frame_free.assign(data.num_frames(), {});
  std::map<std::pair<int, int>, int> dropped;  // (frame, free target) → corners left out
  for (int i = 0; i < m; ++i) {
    const CornerObservation& o = data.observations[i];
    const TargetMount& t = p.targets[o.target];
    CornerResidualData& c = p.corners[i];
    c.head = &head;
    c.camera = o.camera;
    c.joints = data.frame_joints[o.frame];
    c.pixel = o.pixel;
    switch (t.placement) {
      case TargetPlacement::kStatic: c.start_base_point = starts.pose[o.target] * o.target_point; break;
      case TargetPlacement::kOnLink:
        c.target_link = t.link;
        c.link_from_target = starts.pose[o.target];
        c.start_base_point = o.target_point;
        break;
      case TargetPlacement::kFree: {
        auto it = starts.free[o.target].find(o.frame);
        if (it == starts.free[o.target].end()) {
          p.use[i] = false;
          ++dropped[{o.frame, o.target}];
        } else {
          c.start_base_point = it->second * o.target_point;
          std::vector<int>& ff = p.frame_free[o.frame];
          if (std::find(ff.begin(), ff.end(), o.target) == ff.end()) ff.push_back(o.target);
        }
        break;
      }
    }
  }
  for (std::vector<int>& ff : p.frame_free) std::sort(ff.begin(), ff.end());
  for (const auto& [key, count] : dropped)
    p.skipped.push_back("frame " + data.FrameName(key.first) + ": target '" + p.targets[key.second].name +
                        "' moves between frames and no camera sees 4 of its corners there: its " + std::to_string(count) +
                        " corner(s) are left out");
  // Nothing but the cameras defines the world when every camera is on the base and every target
  // moves: the first camera's pose is the reference.
  bool all_static = true, all_free = true;
  for (const Camera& c : head.cameras()) all_static &= c.link < 0;
  for (const TargetMount& t : p.targets) all_free &= t.placement == TargetPlacement::kFree;
  if (all_static && all_free) {
    for (int k = 0; k < 6; ++k) p.reference.push_back(p.layout.MountOffset(0) + k);
    p.reference_note = "mount[" + head.cameras()[0].name + "] is the reference: every camera is static and every target "
                       "moves, so camera '" + head.cameras()[0].name + "' defines the world frame (held at its nominal pose)";
  }
  return p;
}

namespace {

// Which parameters are the reference (their columns are left out of the information).
std::vector<bool> ReferenceMask(const IdentifyProblem& p) {
  std::vector<bool> is_reference(p.layout.size(), false);
  for (int i : p.reference) is_reference[i] = true;
  return is_reference;
}

// Buffers of AddTermRows, reused from one residual to the next.
struct TermScratch {
  std::vector<std::vector<double>> jac;
  std::vector<double*> jp;
  std::vector<const double*> cb;
  Eigen::VectorXd res;
};

// One residual's rows and Jacobian, divided by sigma (whitening), scattered into the frame's [local | global] matrix
// (columns of reference parameters, is_reference, left at 0). False when it cannot be evaluated.
bool AddTermRows(const std::vector<bool>& is_reference, const std::vector<BlockRef>& refs, int rows, double sigma,
                 const std::function<bool(double const* const*, double*, double**)>& evaluate, double* x, double* local,
                 int local_size, Eigen::MatrixXd* mtx, int row, double* square, Eigen::VectorXd* residual = nullptr,
                 TermScratch* scratch = nullptr) {
  TermScratch own;
  TermScratch& t = scratch ? *scratch : own;
  const int nb = static_cast<int>(refs.size());
  t.jac.resize(nb);
  t.jp.assign(nb, nullptr);
  for (int b = 0; b < nb; ++b)
    if (refs[b].where != BlockRef::Where::kConstant && refs[b].size > 0)
      t.jac[b].resize(rows * refs[b].size), t.jp[b] = t.jac[b].data();
  t.cb.clear();
  for (const BlockRef& r : refs) {
    switch (r.where) {
      case BlockRef::Where::kGlobal: t.cb.push_back(x + r.offset); break;
      case BlockRef::Where::kLocal: t.cb.push_back(local ? local + r.offset : nullptr); break;
      case BlockRef::Where::kConstant: t.cb.push_back(r.constant); break;
    }
  }
  t.res.resize(rows);
  if (!evaluate(t.cb.data(), t.res.data(), t.jp.data())) return false;
  *square += t.res.squaredNorm();
  if (residual) *residual = t.res;
  for (int rr = 0; rr < rows; ++rr)
    for (int b = 0; b < nb; ++b) {
      if (!t.jp[b]) continue;
      const BlockRef& r = refs[b];
      for (int k = 0; k < r.size; ++k) {
        if (r.where == BlockRef::Where::kGlobal && is_reference[r.offset + k]) continue;
        const int col = r.where == BlockRef::Where::kLocal ? r.offset + k : local_size + r.offset + k;
        (*mtx)(row + rr, col) += t.jac[b][rr * r.size + k] / sigma;
      }
    }
  return true;
}

// The views of corners idx (all of frame f) at x and the frame's local vector: one CornerView
// per (camera, target), and per corner of idx its view's index.
struct FrameViews {
  std::vector<CornerView> views;
  std::vector<std::vector<BlockRef>> refs;  // per view: its corners' blocks (CornerBlockRefs)
  std::vector<int> view_of;                 // per entry of idx
};
void ComputeFrameViews(const IdentifyProblem& p, const std::vector<int>& idx, double* x, double* local, bool jacobians,
                       FrameViews* out) {
  const Views v = ViewsOf(p, idx);
  out->views.clear();
  out->views.reserve(v.corners.size());
  out->refs.clear();
  std::map<int, int> of;  // observation → view
  for (size_t k = 0; k < v.corners.size(); ++k) {
    const int i = v.corners[k].front();
    out->refs.push_back(CornerBlockRefs(p, i));
    const std::vector<double*> b = Pointers(out->refs.back(), x, local);
    const std::vector<const double*> cb(b.begin(), b.end());
    out->views.emplace_back(*p.data->head);
    ComputeCornerView(p.corners[i], cb.data(), jacobians, &out->views.back());
    for (int c : v.corners[k]) of[c] = static_cast<int>(k);
  }
  out->view_of.clear();
  for (int i : idx) out->view_of.push_back(of.at(i));
}

// The re-weighted solves of x and the frames' local vectors dq (in place) with the gauge held by
// `resolved` (and the reference, p.reference): Levenberg-Marquardt with the frames' local blocks
// eliminated (Schur complement), written here rather than handed to Ceres so that every part of
// an iteration runs on options.num_threads threads with sums in frame order. Ceres 2.1's DENSE_SCHUR
// on this problem (9 888 two-row residual blocks on triclops-sim) was serial in ~20 % of its
// instructions (column norms, scaling and products of its Jacobian) and its threaded Schur
// elimination locks the shared reduced-matrix cells once per residual row: 2 threads took 25-40 %
// more CPU than one and were no faster (docs/performance.md). The algorithm is Ceres' (2.1,
// TrustRegionMinimizer + LevenbergMarquardtStrategy with its default options and the tolerances
// below), step for step, so the iterates and stopping points are Ceres' to rounding:
//  - Jacobi scaling: columns scaled by 1/(1 + |J_j|), |J_j| from the solve's first Jacobian;
//  - LM: (JᵀJ + D²)·y = Jᵀf in scaled columns, D² = clamp(diag JᵀJ, 1e-6, 1e32)/radius, step −y,
//    radius from 1e4, × 1/max(1/3, 1 − (2ρ − 1)³) on success (ρ > 1e-3), ÷ a factor doubling
//    with each consecutive rejection; a failed factorisation is an invalid step (5 in a row fail);
//  - stops at |Δcost| ≤ 1e-12·cost, |step| ≤ 1e-12·(|x| + 1e-12), max |gradient| ≤ 1e-12,
//    radius ≤ 1e-32 (converged) or max_iterations (not converged);
//  - the robust loss as Ceres applies it (Triggs' correction: rows scaled by √ρ′ for the Huber
//    and Cauchy losses, whose ρ″ ≤ 0), ½ρ(|r|²/σ²)·… with ρ scaled by 1/σ² (whitening);
//  - the gauge: held coordinates are not parameters (Ceres' SubsetManifold / constant blocks).
// The frames' parts (residuals, Jacobian, their products) are computed frame by frame in
// parallel and summed in frame order, so the result does not depend on the thread count.
class SchurSolves {
 public:
  SchurSolves(const IdentifyProblem& p, const IdentifyOptions& options, const std::vector<int>& resolved,
              Eigen::VectorXd* xp, std::vector<Eigen::VectorXd>* dq);
  SolverSummary Run(const NoiseModel& noise);
  // ½Σρ at the current point and its gradient (IdentifySolveCost).
  double CostAndGradient(const NoiseModel& noise, Eigen::VectorXd* gx, std::vector<Eigen::VectorXd>* gdq);

 private:
  void SetNoise(const NoiseModel& noise);
  // One frame's part at a point: ½Σ cost, and with the Jacobian J_f (rows × [local | free
  // globals], corrected by the loss) N = J_fᵀJ_f and g = J_fᵀf.
  struct FramePart {
    bool ok = true;
    double cost = 0;
    Eigen::MatrixXd j, n;
    Eigen::VectorXd r, g;
    // The frame's views (camera, target), kept from one evaluation to the next: the corners of
    // one view share its kinematics (ComputeCornerView once per view and evaluation).
    std::vector<CornerView> views;
    std::vector<std::vector<BlockRef>> view_refs;  // per view: its first corner's blocks
    std::vector<int> view_first, view_of;           // per view: a corner; per corner of the frame: its view
  };
  bool EvaluateFrame(int f, double* x, double* local, bool jacobians, FramePart* out) const;
  // Every frame's part at (x, dq); false when a residual cannot be evaluated.
  bool Evaluate(Eigen::VectorXd* x, std::vector<Eigen::VectorXd>* dq, bool jacobians, double* cost);

  const IdentifyProblem& p_;
  const IdentifyOptions& options_;
  Eigen::VectorXd* x_;
  std::vector<Eigen::VectorXd>* dq_;
  std::vector<std::vector<int>> by_frame_;            // corners per frame (p.use)
  std::vector<int> frames_;                           // frames with residuals, in order
  std::vector<std::vector<const IdentifyProblem::ResidualTerm*>> extra_;  // per frame
  std::vector<std::unique_ptr<ceres::CostFunction>> corner_cost_;        // per corner, kinds but analytic
  std::vector<std::vector<BlockRef>> corner_refs_;    // per corner (used ones)
  std::vector<int> free_of_;                          // x index → free global column, −1: held / not a parameter
  std::vector<int> free_x_;                           // free global column → x index
  std::vector<bool> in_program_;                      // x index: in a block that is a parameter (held or not)
  int ng_ = 0;
  std::unique_ptr<ceres::LossFunction> robust_;       // the loss in px (Huber, Cauchy or none)
  std::unique_ptr<ceres::LossFunction> loss_;         // ρ/σ² (set by Run)
  Eigen::VectorXd prior_weight_;                      // 1/σ_j
  std::vector<FramePart> parts_;                      // per frame (frames_ only)
};

SchurSolves::SchurSolves(const IdentifyProblem& p, const IdentifyOptions& options, const std::vector<int>& resolved,
                         Eigen::VectorXd* xp, std::vector<Eigen::VectorXd>* dq)
    : p_(p), options_(options), x_(xp), dq_(dq) {
  const Head& head = *p.data->head;
  const IdentifyLayout& layout = p.layout;
  const int n = layout.size();
  by_frame_ = CornersByFrame(p, nullptr);
  const std::vector<bool> in_problem = FramesInProblem(p, by_frame_);
  extra_.resize(p.data->num_frames());
  for (const IdentifyProblem::ResidualTerm& t : p.extra_terms) extra_[t.frame].push_back(&t);
  for (int f = 0; f < p.data->num_frames(); ++f)
    if (in_problem[f]) frames_.push_back(f);
  // Which coordinates of x are parameters: those of blocks a residual uses, less the held ones
  // (the gauge and the reference); a block all held is a constant, as for Ceres.
  std::vector<bool> used(n, false);
  auto mark = [&](const std::vector<BlockRef>& refs) {
    for (const BlockRef& r : refs)
      if (r.where == BlockRef::Where::kGlobal)
        for (int k = 0; k < r.size; ++k) used[r.offset + k] = true;
  };
  corner_refs_.resize(p.corners.size());
  if (options.jacobian != JacobianKind::kAnalytic) corner_cost_.resize(p.corners.size());
  parts_.resize(p.data->num_frames());
  // Each frame's corners' blocks and views, frame by frame on the threads (profiled: serial, this
  // was ~1.5 % of an identification's instructions on the calling thread), each written by index.
  ParallelFor(frames_.size(), options.num_threads, 1, [&](size_t begin, size_t end, int) {
    for (size_t k = begin; k < end; ++k) {
      const int f = frames_[k];
      for (int i : by_frame_[f]) {
        corner_refs_[i] = CornerBlockRefs(p, i);
        if (options.jacobian != JacobianKind::kAnalytic) corner_cost_[i] = MakeCornerCost(options.jacobian, p.corners[i]);
      }
      if (options.jacobian != JacobianKind::kAnalytic) continue;
      FramePart& part = parts_[f];
      const Views v = ViewsOf(p, by_frame_[f]);
      std::map<int, int> view_of;
      for (size_t c = 0; c < v.corners.size(); ++c) {
        part.views.emplace_back(head);
        part.view_first.push_back(v.corners[c].front());
        part.view_refs.push_back(corner_refs_[v.corners[c].front()]);
        for (int i : v.corners[c]) view_of[i] = static_cast<int>(c);
      }
      for (int i : by_frame_[f]) part.view_of.push_back(view_of.at(i));
    }
  });
  for (int f : frames_)
    for (int i : by_frame_[f]) mark(corner_refs_[i]);
  for (const IdentifyProblem::ResidualTerm& t : p.extra_terms) mark(t.blocks);
  std::vector<bool> held(n, false);
  for (int i : resolved) held[i] = true;
  for (int i : p.reference) held[i] = true;
  in_program_.assign(n, false);
  free_of_.assign(n, -1);
  for (int b = 0; b < n; b += layout.BlockSize(b)) {
    const int size = layout.BlockSize(b);
    bool all_held = true;
    for (int k = 0; k < size; ++k) all_held = all_held && held[b + k];
    if (!used[b] || all_held) continue;
    for (int k = 0; k < size; ++k) {
      in_program_[b + k] = true;
      if (!held[b + k]) free_of_[b + k] = ng_++, free_x_.push_back(b + k);
    }
  }
  if (options.loss == LossKind::kHuber) robust_ = std::make_unique<ceres::HuberLoss>(options.loss_scale);
  if (options.loss == LossKind::kCauchy) robust_ = std::make_unique<ceres::CauchyLoss>(options.loss_scale);
  prior_weight_ = Eigen::VectorXd::Ones(head.num_joints());
}

bool SchurSolves::EvaluateFrame(int f, double* x, double* local, bool jacobians, FramePart* out) const {
  const IdentifyProblem& p = p_;
  const int nq = p.data->head->num_joints(), nl = p.LocalSize(f);
  const std::vector<int>& idx = by_frame_[f];
  int rows = 2 * static_cast<int>(idx.size()) + nq;
  for (const IdentifyProblem::ResidualTerm* t : extra_[f]) rows += t->rows;
  out->ok = true;
  out->cost = 0;
  out->r.resize(rows);
  if (jacobians) out->j.setZero(rows, nl + ng_);
  // One residual: rows r (row0..), its Jacobian blocks scattered into J's columns.
  std::vector<std::vector<double>> jac;
  std::vector<double*> jp;
  auto scatter = [&](const std::vector<BlockRef>& refs, int row0, int nrows, double scale) {
    for (size_t b = 0; b < refs.size(); ++b) {
      if (!jp[b]) continue;
      const BlockRef& br = refs[b];
      for (int rr = 0; rr < nrows; ++rr)
        for (int k = 0; k < br.size; ++k) {
          if (br.where == BlockRef::Where::kGlobal && free_of_[br.offset + k] < 0) continue;  // held
          const int col = br.where == BlockRef::Where::kLocal ? br.offset + k : nl + free_of_[br.offset + k];
          out->j(row0 + rr, col) = scale * jac[b][rr * br.size + k];
        }
    }
  };
  auto buffers = [&](const std::vector<BlockRef>& refs, int nrows) {
    jac.resize(refs.size());
    jp.assign(refs.size(), nullptr);
    if (!jacobians) return;
    for (size_t b = 0; b < refs.size(); ++b) {
      const BlockRef& br = refs[b];
      if (br.size == 0 || br.where == BlockRef::Where::kConstant) continue;
      if (br.where == BlockRef::Where::kGlobal && free_of_[br.offset] < 0) {
        bool any = false;  // a partly held block: some columns are parameters
        for (int k = 0; k < br.size; ++k) any = any || free_of_[br.offset + k] >= 0;
        if (!any) continue;
      }
      jac[b].resize(nrows * br.size);
      jp[b] = jac[b].data();
    }
  };
  int row = 0;
  const bool analytic = options_.jacobian == JacobianKind::kAnalytic;
  if (analytic)
    for (size_t v = 0; v < out->views.size(); ++v) {
      const std::vector<double*> b = Pointers(out->view_refs[v], x, local);
      const std::vector<const double*> cb(b.begin(), b.end());
      ComputeCornerView(p.corners[out->view_first[v]], cb.data(), jacobians, &out->views[v]);
    }
  for (size_t k = 0; k < idx.size(); ++k) {
    const int i = idx[k];
    const std::vector<BlockRef>& refs = corner_refs_[i];
    buffers(refs, 2);
    double res[2];
    bool ok;
    if (analytic) {
      const BlockRef& intr = refs[refs.size() - 2];
      const double* intrinsics = intr.where == BlockRef::Where::kConstant ? intr.constant : x + intr.offset;
      ok = EvaluateCornerInView(out->views[out->view_of[k]], p.corners[i], intrinsics, res,
                                jacobians ? jp.data() : nullptr);
    } else {
      const std::vector<double*> params = Pointers(refs, x, local);
      ok = corner_cost_[i]->Evaluate(params.data(), res, jacobians ? jp.data() : nullptr);
    }
    if (!ok) return out->ok = false;
    // The robust loss, as Ceres' Corrector applies it.
    const double s = res[0] * res[0] + res[1] * res[1];
    double rho[3];
    loss_->Evaluate(s, rho);
    out->cost += 0.5 * rho[0];
    const double sqrt_rho1 = std::sqrt(rho[1]);
    if (s == 0.0 || rho[2] <= 0.0) {
      if (jacobians) scatter(refs, row, 2, sqrt_rho1);
      out->r[row] = sqrt_rho1 * res[0], out->r[row + 1] = sqrt_rho1 * res[1];
    } else {
      const double alpha = 1.0 - std::sqrt(1.0 + 2.0 * s * rho[2] / rho[1]);
      const double alpha_sq_norm = alpha / s;
      if (jacobians)
        for (size_t b = 0; b < refs.size(); ++b) {
          if (!jp[b]) continue;
          const int cols = refs[b].size;
          for (int c = 0; c < cols; ++c) {
            const double rtj = jac[b][c] * res[0] + jac[b][cols + c] * res[1];
            for (int rr = 0; rr < 2; ++rr) jac[b][rr * cols + c] = sqrt_rho1 * (jac[b][rr * cols + c] - alpha_sq_norm * res[rr] * rtj);
          }
        }
      if (jacobians) scatter(refs, row, 2, 1.0);
      const double scaling = sqrt_rho1 / (1.0 - alpha);
      out->r[row] = scaling * res[0], out->r[row + 1] = scaling * res[1];
    }
    row += 2;
  }
  for (const IdentifyProblem::ResidualTerm* t : extra_[f]) {
    buffers(t->blocks, t->rows);
    const std::vector<double*> params = Pointers(t->blocks, x, local);
    std::vector<const double*> cparams(params.begin(), params.end());
    if (!t->evaluate(cparams.data(), out->r.data() + row, jacobians ? jp.data() : nullptr)) return out->ok = false;
    out->cost += 0.5 * out->r.segment(row, t->rows).squaredNorm();
    if (jacobians) scatter(t->blocks, row, t->rows, 1.0);
    row += t->rows;
  }
  // The joint-reading prior: w_j·δq_j.
  for (int j = 0; j < nq; ++j) {
    const double w = prior_weight_[j];
    out->r[row] = w * local[j];
    out->cost += 0.5 * out->r[row] * out->r[row];
    if (jacobians) out->j(row, j) = w;
    ++row;
  }
  if (jacobians) {
    const int m = nl + ng_;
    out->n.setZero(m, m);
    out->n.selfadjointView<Eigen::Lower>().rankUpdate(out->j.transpose());
    out->n.triangularView<Eigen::StrictlyUpper>() = out->n.transpose();
    out->g.noalias() = out->j.transpose() * out->r;
  }
  return true;
}

bool SchurSolves::Evaluate(Eigen::VectorXd* x, std::vector<Eigen::VectorXd>* dq, bool jacobians, double* cost) {
  ParallelFor(frames_.size(), options_.num_threads, 1, [&](size_t begin, size_t end, int) {
    for (size_t k = begin; k < end; ++k) {
      const int f = frames_[k];
      EvaluateFrame(f, x->data(), (*dq)[f].size() ? (*dq)[f].data() : nullptr, jacobians, &parts_[f]);
    }
  });
  *cost = 0;
  for (int f : frames_) {
    if (!parts_[f].ok) return false;
    *cost += parts_[f].cost;
  }
  return true;
}

void SchurSolves::SetNoise(const NoiseModel& noise) {
  loss_ = std::make_unique<ceres::ScaledLoss>(robust_.get(), 1.0 / (noise.pixel_sigma * noise.pixel_sigma),
                                              ceres::DO_NOT_TAKE_OWNERSHIP);
  prior_weight_ = noise.joint_sigma.cwiseInverse();
}

double SchurSolves::CostAndGradient(const NoiseModel& noise, Eigen::VectorXd* gx, std::vector<Eigen::VectorXd>* gdq) {
  SetNoise(noise);
  double cost = 0;
  if (!Evaluate(x_, dq_, true, &cost)) throw IdentifyError("the identification's cost cannot be evaluated here");
  if (gx) {
    gx->setZero(x_->size());
    for (int f : frames_)
      for (int c = 0; c < ng_; ++c) (*gx)[free_x_[c]] += parts_[f].g[p_.LocalSize(f) + c];
  }
  if (gdq) {
    *gdq = p_.ZeroLocal();
    for (int f : frames_) (*gdq)[f] = parts_[f].g.head(p_.LocalSize(f));
  }
  return cost;
}

SolverSummary SchurSolves::Run(const NoiseModel& noise) {
  const IdentifyProblem& p = p_;
  SetNoise(noise);
  Eigen::VectorXd& x = *x_;
  std::vector<Eigen::VectorXd>& dq = *dq_;
  // Tangent vector: the frames' local blocks in frame order, then the free globals.
  std::vector<int> local_start(p.data->num_frames(), 0);
  int nt = 0;
  for (int f : frames_) local_start[f] = nt, nt += p.LocalSize(f);
  const int ne = nt;
  nt += ng_;
  auto x_norm = [&](const Eigen::VectorXd& xv, const std::vector<Eigen::VectorXd>& dv) {
    double s = 0;
    for (int i = 0; i < xv.size(); ++i)
      if (in_program_[i]) s += xv[i] * xv[i];
    for (int f : frames_) s += dv[f].squaredNorm();
    return std::sqrt(s);
  };
  SolverSummary out;
  out.solves = 1;
  char msg[200];
  auto finish = [&](bool converged, bool usable, const char* m) {
    out.converged = converged, out.usable = usable, out.termination = m;
    return out;
  };
  double cost = 0;
  if (!Evaluate(&x, &dq, true, &cost)) return finish(false, false, "Residual and Jacobian evaluation failed.");
  out.initial_cost = out.final_cost = cost;
  // Gradient (tangent, unscaled), diag JᵀJ, and the Jacobi scaling from this first Jacobian.
  Eigen::VectorXd g(nt), diag(nt), scale(nt);
  auto gather = [&]() {
    g.tail(ng_).setZero();
    diag.tail(ng_).setZero();
    for (int f : frames_) {
      const FramePart& part = parts_[f];
      const int nl = p.LocalSize(f);
      g.segment(local_start[f], nl) = part.g.head(nl);
      diag.segment(local_start[f], nl) = part.n.diagonal().head(nl);
      g.tail(ng_) += part.g.tail(ng_);
      diag.tail(ng_) += part.n.diagonal().tail(ng_);
    }
  };
  gather();
  scale = (1.0 / (1.0 + diag.array().sqrt())).matrix();
  // max |x − Plus(x, −g)| over the parameters (Ceres' gradient norm).
  auto gradient_max_norm = [&]() {
    double m = 0;
    for (int f : frames_)
      for (int k = 0; k < p.LocalSize(f); ++k) {
        const double v = dq[f][k];
        m = std::max(m, std::abs(v - (v + -g[local_start[f] + k])));
      }
    for (int c = 0; c < ng_; ++c) {
      const double v = x[free_x_[c]];
      m = std::max(m, std::abs(v - (v + -g[ne + c])));
    }
    return m;
  };
  const double tolerance = 1e-12;  // function, gradient and parameter tolerances
  double radius = 1e4, decrease_factor = 2.0;
  int iteration = 0, invalid_in_a_row = 0;
  double gmax = gradient_max_norm();
  bool successful = true;
  Eigen::VectorXd xc = x;
  std::vector<Eigen::VectorXd> dqc = dq;
  Eigen::VectorXd lm_diag(nt), delta(nt);
  Eigen::MatrixXd s(ng_, ng_);
  Eigen::VectorXd rhs(ng_);
  // The frames' eliminations (written by the threads, frame by frame).
  std::vector<Eigen::LLT<Eigen::MatrixXd>> ete(p.data->num_frames());
  std::vector<Eigen::MatrixXd> b(p.data->num_frames()), btw(p.data->num_frames());
  std::vector<Eigen::VectorXd> wtg(p.data->num_frames());
  std::vector<char> ete_ok(p.data->num_frames(), 1);
  for (;;) {
    // Ceres' checks after each iteration; an iteration that ends the solve from within (a
    // tolerance, invalid steps) is not counted, as in Ceres' summary.
    out.iterations = iteration;
    if (iteration >= options_.max_iterations) {
      std::snprintf(msg, sizeof msg, "Maximum number of iterations reached. Number of iterations: %d.", iteration);
      return finish(false, true, msg);
    }
    if (successful && gmax <= tolerance) {
      std::snprintf(msg, sizeof msg, "Gradient tolerance reached. Gradient max norm: %e <= %e", gmax, tolerance);
      return finish(true, true, msg);
    }
    if (radius <= 1e-32) {
      std::snprintf(msg, sizeof msg, "Minimum trust region radius reached. Trust region radius: %e <= %e", radius, 1e-32);
      return finish(true, true, msg);
    }
    ++iteration;
    successful = false;
    // The step: scaled columns (J·S), D² = clamp(diag(SJᵀJS))/radius; frames' local blocks eliminated.
    for (int t = 0; t < nt; ++t)
      lm_diag[t] = std::min(std::max(diag[t] * scale[t] * scale[t], 1e-6), 1e32) / radius;
    const auto sf = scale.tail(ng_);
    s.setZero();
    for (int f : frames_) s += parts_[f].n.bottomRightCorner(ng_, ng_);
    s = sf.asDiagonal() * s * sf.asDiagonal();
    s.diagonal() += lm_diag.tail(ng_);
    rhs = sf.cwiseProduct(g.tail(ng_));
    // Each frame's elimination (its block's factorisation, B_f, W_f = E_f⁻¹B_f and the products
    // B_fᵀW_f, W_fᵀ(S_e g_e)) on the threads; subtracted from the reduced system in frame order.
    // (The back-substitution and the step's quadratic term below are ~5× less work, a few µs in
    // all, about what a ParallelFor hand-off costs (BM_ParallelForCall): they stay serial.)
    // A product computed apart and then subtracted is the same number as the product subtracted
    // in place (Eigen computes the sum, then adds it times −1).
    ParallelFor(frames_.size(), options_.num_threads, 1, [&](size_t begin, size_t end, int) {
      for (size_t k = begin; k < end; ++k) {
        const int f = frames_[k];
        const int nl = p.LocalSize(f);
        if (nl == 0) continue;
        const auto se = scale.segment(local_start[f], nl);
        Eigen::MatrixXd a = se.asDiagonal() * parts_[f].n.topLeftCorner(nl, nl) * se.asDiagonal();
        a.diagonal() += lm_diag.segment(local_start[f], nl);
        ete[f].compute(a);
        ete_ok[f] = ete[f].info() == Eigen::Success;
        if (!ete_ok[f]) continue;
        b[f] = se.asDiagonal() * parts_[f].n.topRightCorner(nl, ng_) * sf.asDiagonal();
        const Eigen::MatrixXd w = ete[f].solve(b[f]);
        btw[f].noalias() = b[f].transpose() * w;
        wtg[f].noalias() = w.transpose() * se.cwiseProduct(g.segment(local_start[f], nl));
      }
    });
    bool valid = true;
    for (int f : frames_) {
      if (p.LocalSize(f) == 0) continue;
      if (!ete_ok[f]) { valid = false; break; }
      s -= btw[f];
      rhs -= wtg[f];
    }
    Eigen::VectorXd y(nt);
    if (valid) {
      Eigen::LLT<Eigen::MatrixXd> llt(s);
      valid = llt.info() == Eigen::Success;
      if (valid) {
        y.tail(ng_) = llt.solve(rhs);
        for (int f : frames_) {
          const int nl = p.LocalSize(f);
          if (nl == 0) continue;
          const auto se = scale.segment(local_start[f], nl);
          y.segment(local_start[f], nl) = ete[f].solve(se.cwiseProduct(g.segment(local_start[f], nl)) - b[f] * y.tail(ng_));
        }
        valid = y.allFinite();
      }
    }
    double model_cost_change = 0;
    if (valid) {
      delta = -(y.cwiseProduct(scale));  // the step, unscaled
      // −(Jδ)ᵀ(f + Jδ/2) = −(δᵀg + ½ δᵀJᵀJδ), frame by frame.
      double quad = 0;
      Eigen::VectorXd u;
      for (int f : frames_) {
        const int nl = p.LocalSize(f);
        u.resize(nl + ng_);
        u.head(nl) = delta.segment(local_start[f], nl);
        u.tail(ng_) = delta.tail(ng_);
        quad += u.dot(parts_[f].n * u);
      }
      model_cost_change = -(delta.dot(g) + 0.5 * quad);
      valid = model_cost_change > 0.0;
    }
    if (!valid) {
      if (++invalid_in_a_row >= 5)
        return finish(false, false, "Number of consecutive invalid steps more than Solver::Options::max_num_consecutive_invalid_steps: 5");
      radius /= decrease_factor;
      continue;
    }
    invalid_in_a_row = 0;
    // The candidate point and its cost.
    xc = x;
    for (int c = 0; c < ng_; ++c) xc[free_x_[c]] += delta[ne + c];
    double step_square = 0;
    for (int c = 0; c < ng_; ++c) step_square += (x[free_x_[c]] - xc[free_x_[c]]) * (x[free_x_[c]] - xc[free_x_[c]]);
    for (int f : frames_) {
      dqc[f] = dq[f] + delta.segment(local_start[f], p.LocalSize(f));
      step_square += (dq[f] - dqc[f]).squaredNorm();
    }
    double candidate_cost = 0;
    if (!Evaluate(&xc, &dqc, false, &candidate_cost)) candidate_cost = std::numeric_limits<double>::max();
    const double xn = x_norm(x, dq), step_norm = std::sqrt(step_square);
    if (step_norm <= tolerance * (xn + tolerance)) {
      std::snprintf(msg, sizeof msg, "Parameter tolerance reached. Relative step_norm: %e <= %e.",
                    step_norm / (xn + tolerance), tolerance);
      return finish(true, true, msg);
    }
    const double cost_change = cost - candidate_cost;
    if (std::abs(cost_change) <= tolerance * cost) {
      std::snprintf(msg, sizeof msg, "Function tolerance reached. |cost_change|/cost: %e <= %e",
                    std::abs(cost_change) / cost, tolerance);
      return finish(true, true, msg);
    }
    const double relative_decrease = candidate_cost >= std::numeric_limits<double>::max()
                                         ? std::numeric_limits<double>::lowest()
                                         : cost_change / model_cost_change;
    if (relative_decrease > 1e-3) {
      x = xc;
      dq = dqc;
      if (!Evaluate(&x, &dq, true, &cost)) return finish(false, false, "Residual and Jacobian evaluation failed.");
      out.final_cost = cost;
      gather();
      gmax = gradient_max_norm();
      successful = true;
      radius = std::min(1e16, radius / std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * relative_decrease - 1.0, 3)));
      decrease_factor = 2.0;
    } else {
      radius /= decrease_factor;
      decrease_factor *= 2.0;
    }
  }
}

}  // namespace

SolverSummary SolveIdentifyProblem(const IdentifyProblem& p, const IdentifyOptions& options, const std::vector<int>& held,
                                   const NoiseModel& noise, Eigen::VectorXd* x, std::vector<Eigen::VectorXd>* dq) {
  return SchurSolves(p, options, held, x, dq).Run(noise);
}

double IdentifySolveCost(const IdentifyProblem& p, const IdentifyOptions& options, const std::vector<int>& held,
                         const NoiseModel& noise, const Eigen::VectorXd& x, const std::vector<Eigen::VectorXd>& dq,
                         Eigen::VectorXd* gradient_x, std::vector<Eigen::VectorXd>* gradient_dq) {
  Eigen::VectorXd xc = x;
  std::vector<Eigen::VectorXd> dqc = dq;
  return SchurSolves(p, options, held, &xc, &dqc).CostAndGradient(noise, gradient_x, gradient_dq);
}

namespace {

// EvaluateCorners on `threads` threads (frames in parallel, each corner written by index).
CornerResiduals CornersAt(const IdentifyProblem& p, const Eigen::VectorXd& x0, const std::vector<Eigen::VectorXd>& dq0,
                          int threads) {
  Eigen::VectorXd x = x0;
  std::vector<Eigen::VectorXd> dq = dq0;
  CornerResiduals e;
  const int m = static_cast<int>(p.corners.size());
  e.residuals.assign(m, Eigen::Vector2d::Zero());
  std::vector<char> ok(m, 0);  // written by index from the threads (vector<bool> packs bits)
  // Frame by frame, each view computed once (no Jacobian blocks), frames in parallel.
  const std::vector<std::vector<int>> by_frame = CornersByFrame(p, nullptr);
  ParallelFor(by_frame.size(), threads, 1, [&](size_t begin, size_t end, int) {
    FrameViews views;
    for (size_t f = begin; f < end; ++f) {
      const std::vector<int>& idx = by_frame[f];
      if (idx.empty()) continue;
      double* local = dq[f].size() ? dq[f].data() : nullptr;
      ComputeFrameViews(p, idx, x.data(), local, false, &views);
      for (size_t k = 0; k < idx.size(); ++k) {
        const int i = idx[k];
        const std::vector<BlockRef>& refs = views.refs[views.view_of[k]];
        const BlockRef& intr = refs[refs.size() - 2];
        const double* intrinsics = intr.where == BlockRef::Where::kConstant ? intr.constant : x.data() + intr.offset;
        ok[i] = EvaluateCornerInView(views.views[views.view_of[k]], p.corners[i], intrinsics, e.residuals[i].data(), nullptr);
      }
    }
  });
  e.ok.assign(ok.begin(), ok.end());
  return e;
}

}  // namespace

CornerResiduals EvaluateCorners(const IdentifyProblem& p, const Eigen::VectorXd& x, const std::vector<Eigen::VectorXd>& dq) {
  return CornersAt(p, x, dq, 1);
}

FrameInformation ComputeFrameInformation(const IdentifyProblem& p, int f, const std::vector<int>& idx,
                                         const Eigen::VectorXd& x0, const Eigen::VectorXd& dq0, double pixel_sigma,
                                         const Eigen::VectorXd& joint_sigma) {
  const Head& head = *p.data->head;
  const int n = p.layout.size(), nq = head.num_joints(), nl = p.LocalSize(f);
  if (dq0.size() != nl)
    throw IdentifyError("frame " + p.data->FrameName(f) + ": a local vector of " + std::to_string(dq0.size()) +
                        " values, the frame has " + std::to_string(nl) + " (joint offsets, free-target poses)");
  Eigen::VectorXd x = x0, dq = dq0;
  FrameInformation out;
  // [J_l | J_g] of the frame's corners (whitened) and extra terms over the prior rows [I/σ | 0],
  // QR'd with the local columns ([δq; free poses]) first; the rows below the first nl of R are
  // the frame's contribution to the reduced (Schur-complement) system in square-root form, R_ll
  // and R_lg what VCE needs.
  std::vector<const IdentifyProblem::ResidualTerm*> extra;
  for (const IdentifyProblem::ResidualTerm& t : p.extra_terms)
    if (t.frame == f) extra.push_back(&t), out.extra_rows += t.rows;
  const int rows = 2 * static_cast<int>(idx.size()) + out.extra_rows + nq;
  Eigen::MatrixXd mtx = Eigen::MatrixXd::Zero(rows, nl + n);
  int r = 0;
  const std::vector<bool> is_reference = ReferenceMask(p);
  FrameViews views;
  ComputeFrameViews(p, idx, x.data(), dq.data(), true, &views);
  TermScratch scratch;
  for (size_t k = 0; k < idx.size(); ++k) {
    const int i = idx[k];
    const CornerResidualData& cd = p.corners[i];
    const CornerView& view = views.views[views.view_of[k]];
    const std::vector<BlockRef>& refs = views.refs[views.view_of[k]];
    const int intrinsics = static_cast<int>(refs.size()) - 2;
    auto evaluate = [&cd, &view, intrinsics](double const* const* params, double* res, double** jac) {
      return EvaluateCornerInView(view, cd, params[intrinsics], res, jac);
    };
    if (!AddTermRows(is_reference, refs, 2, pixel_sigma, evaluate, x.data(), dq.data(), nl, &mtx, r,
                     &out.pixel_square, nullptr, &scratch))
      throw IdentifyError("observation " + std::to_string(i) + " (frame " + p.data->FrameName(f) +
                          "): the corner is behind the camera");
    r += 2;
  }
  for (const IdentifyProblem::ResidualTerm* t : extra) {
    if (!AddTermRows(is_reference, t->blocks, t->rows, 1.0, t->evaluate, x.data(), dq.data(), nl, &mtx, r, &out.extra_square))
      throw IdentifyError(t->name + " (frame " + p.data->FrameName(f) + "): cannot be evaluated");
    r += t->rows;
  }
  for (int j = 0; j < nq; ++j) mtx(r + j, j) = 1.0 / joint_sigma[j];
  out.pixel_rows = 2 * static_cast<int>(idx.size());
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(mtx);
  const int top = std::min(rows, nl + n);
  Eigen::MatrixXd rf = Eigen::MatrixXd::Zero(nl + n, nl + n);
  rf.topRows(top) = qr.matrixQR().topRows(top).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd rll = rf.topLeftCorner(nl, nl);
  out.a = rll.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(nl, nl));
  out.x = out.a * rf.topRightCorner(nl, n);
  out.r = rf.bottomRightCorner(n, n);
  return out;
}

WhitenedInformation ComputeWhitenedInformation(const IdentifyProblem& p, const Eigen::VectorXd& x,
                                               const std::vector<Eigen::VectorXd>& dq, double pixel_sigma,
                                               const Eigen::VectorXd& joint_sigma, const std::vector<bool>* include,
                                               int threads) {
  const Head& head = *p.data->head;
  const int n = p.layout.size(), nq = head.num_joints();
  WhitenedInformation info;
  info.joint_square = Eigen::VectorXd::Zero(nq);
  JacobianAccumulator acc(n);
  const std::vector<std::vector<int>> by_frame = CornersByFrame(p, include);
  const std::vector<bool> in_problem = FramesInProblem(p, by_frame);
  // The frames' eliminations are independent: computed in parallel, each written by index, then
  // folded in frame order. The thread count changes only rounding (Eigen's kernels take other
  // paths on differently aligned buffers: 1e-10 relative on triclops-sim, IdentifyThreads.*).
  // A frame that fails (a corner behind its camera) fails the call with the first such frame's
  // error, whichever thread met it first.
  std::vector<FrameInformation> frames(p.data->num_frames());
  std::vector<std::exception_ptr> failed(frames.size());
  ParallelFor(frames.size(), threads, 1, [&](size_t begin, size_t end, int) {
    for (size_t f = begin; f < end; ++f) {
      if (!in_problem[f]) continue;
      try {
        frames[f] = ComputeFrameInformation(p, static_cast<int>(f), by_frame[f], x, dq[f], pixel_sigma, joint_sigma);
      } catch (...) {
        failed[f] = std::current_exception();
      }
    }
  });
  for (const std::exception_ptr& e : failed)
    if (e) std::rethrow_exception(e);
  for (int f = 0; f < p.data->num_frames(); ++f) {
    if (!in_problem[f]) continue;
    FrameInformation& fi = frames[f];
    for (int j = 0; j < nq; ++j) info.joint_square[j] += dq[f][j] * dq[f][j];
    info.pixel_square += fi.pixel_square;
    info.pixel_rows += fi.pixel_rows;
    info.extra_rows += fi.extra_rows;
    info.extra_square += fi.extra_square;
    info.local_parameters += p.LocalSize(f) - nq;
    ++info.joint_rows_per_joint;
    info.frame_a.push_back(std::move(fi.a));
    info.frame_x.push_back(std::move(fi.x));
    for (int k = 0; k < n; ++k) acc.NewRow() = fi.r.row(k);
  }
  info.rows = info.pixel_rows + info.extra_rows + nq * info.joint_rows_per_joint;
  info.r_factor = acc.Finish();
  return info;
}

Eigen::MatrixXd ClusterRobustCovariance(const IdentifyProblem& p, const Eigen::VectorXd& x0,
                                        const std::vector<Eigen::VectorXd>& dq0, double pixel_sigma,
                                        const Eigen::VectorXd& joint_sigma, const std::vector<bool>* include,
                                        const Eigen::MatrixXd& covariance) {
  const int n = p.layout.size(), nq = p.data->head->num_joints();
  Eigen::VectorXd x = x0;
  std::vector<Eigen::VectorXd> dq = dq0;
  const std::vector<std::vector<int>> by_frame = CornersByFrame(p, include);
  const std::vector<bool> in_problem = FramesInProblem(p, by_frame);
  Eigen::MatrixXd meat = Eigen::MatrixXd::Zero(n, n);
  int clusters = 0;
  for (int f = 0; f < p.data->num_frames(); ++f) {
    if (!in_problem[f]) continue;
    const int nl = p.LocalSize(f);
    // X = R_ll⁻¹·R_lg: a cluster's profiled Jacobian is J_g − J_l·X (the frame's local
    // parameters re-fitted to what the cluster moves).
    const Eigen::MatrixXd xf = ComputeFrameInformation(p, f, by_frame[f], x, dq[f], pixel_sigma, joint_sigma).x;
    std::map<std::tuple<int, int, int>, Eigen::VectorXd> score;  // (camera, target, feature) -> s_c
    const auto add = [&](const Eigen::MatrixXd& rows, const Eigen::VectorXd& r, Eigen::VectorXd* s) {
      const Eigen::MatrixXd j = rows.rightCols(n) - rows.leftCols(nl) * xf;
      if (s->size() == 0) *s = Eigen::VectorXd::Zero(n);
      *s += j.transpose() * r;
    };
    for (int i : by_frame[f]) {
      const CornerResidualData& cd = p.corners[i];
      auto evaluate = [&cd](double const* const* params, double* res, double** jac) {
        return EvaluateCornerAnalytic(cd, params, res, jac);
      };
      Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(2, nl + n);
      Eigen::VectorXd r;
      double square = 0;
      if (!AddTermRows(ReferenceMask(p), CornerBlockRefs(p, i), 2, pixel_sigma, evaluate, x.data(), dq[f].data(), nl, &rows, 0, &square, &r))
        throw IdentifyError("observation " + std::to_string(i) + " (frame " + p.data->FrameName(f) +
                            "): the corner is behind the camera");
      const CornerObservation& o = p.data->observations[i];
      add(rows, r / pixel_sigma, &score[{o.camera, o.target, o.tag_id}]);
    }
    std::vector<Eigen::VectorXd> own;  // clusters of their own: each extra term, the frame's joint priors
    for (const IdentifyProblem::ResidualTerm& t : p.extra_terms) {
      if (t.frame != f) continue;
      Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(t.rows, nl + n);
      Eigen::VectorXd r;
      double square = 0;
      if (!AddTermRows(ReferenceMask(p), t.blocks, t.rows, 1.0, t.evaluate, x.data(), dq[f].data(), nl, &rows, 0, &square, &r))
        throw IdentifyError(t.name + " (frame " + p.data->FrameName(f) + "): cannot be evaluated");
      own.emplace_back();
      add(rows, r, &own.back());
    }
    if (nq > 0) {
      Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(nq, nl + n);
      Eigen::VectorXd r(nq);
      for (int j = 0; j < nq; ++j) rows(j, j) = 1.0 / joint_sigma[j], r[j] = dq[f][j] / joint_sigma[j];
      own.emplace_back();
      add(rows, r, &own.back());
    }
    for (const auto& [key, s] : score) meat += s * s.transpose(), ++clusters;
    for (const Eigen::VectorXd& s : own) meat += s * s.transpose(), ++clusters;
  }
  if (clusters < 2) throw IdentifyError("a cluster-robust covariance needs at least 2 clusters");
  return covariance * (static_cast<double>(clusters) / (clusters - 1) * meat) * covariance;
}

double UpdateNoise(const WhitenedInformation& info, const Estimability& est, const IdentifyOptions& options,
                   NoiseModel* noise) {
  const int nq = static_cast<int>(noise->joint_sigma.size());
  // tr(N⁻¹ N_prior_j) = Σ_f [(A Aᵀ)_jj + (X Σ Xᵀ)_jj] / σ_j², N⁻¹'s δq_f block being
  // R_qq⁻¹R_qq⁻ᵀ + X Σ Xᵀ (X = R_qq⁻¹R_qg, Σ the reduced system's pseudo-inverse).
  Eigen::VectorXd trace = Eigen::VectorXd::Zero(nq), lambda_sq = Eigen::VectorXd::Zero(nq);  // Σ_f λ_f² (plausibility.h)
  for (size_t f = 0; f < info.frame_a.size(); ++f) {
    const Eigen::MatrixXd& a = info.frame_a[f];
    const Eigen::MatrixXd& xf = info.frame_x[f];
    const Eigen::MatrixXd xs = xf * est.covariance;
    for (int j = 0; j < nq; ++j) {
      const double t = a.row(j).squaredNorm() + xs.row(j).dot(xf.row(j));
      trace[j] += t;
      lambda_sq[j] += std::pow(1 - t / (noise->joint_sigma[j] * noise->joint_sigma[j]), 2);
    }
  }
  for (int j = 0; j < nq; ++j) trace[j] /= noise->joint_sigma[j] * noise->joint_sigma[j];
  const int frames = info.joint_rows_per_joint;
  noise->joint_redundancy = Eigen::VectorXd::Constant(nq, frames) - trace;
  // The total redundancy is rows − (frames·nq + rank); the priors take Σ_j (frames − trace_j).
  // Free-target poses take their own parameters; rows of extra terms (given σ) share the rest with
  // the corners in proportion to their rows.
  noise->pixel_redundancy = info.pixel_rows + info.extra_rows -
                            (frames * nq + info.local_parameters + est.rank - trace.sum());
  const double extra_redundancy =
      info.extra_rows > 0 ? noise->pixel_redundancy * info.extra_rows / (info.pixel_rows + info.extra_rows) : 0;
  if (info.extra_rows > 0)
    noise->pixel_redundancy *= static_cast<double>(info.pixel_rows) / (info.pixel_rows + info.extra_rows);
  double change = 0;
  noise->trusted = true;
  std::ostringstream note;
  // Extra terms (pose measurements) are whitened by their stated σ: their residuals must not
  // scatter more than it allows (calib/plausibility.h GivenSigmaLimit).
  if (info.extra_rows > 0 && info.extra_square > calib::GivenSigmaLimit(extra_redundancy)) {
    noise->trusted = false;
    note << "the pose measurements scatter about " << std::setprecision(2)
         << std::sqrt(info.extra_square / std::max(extra_redundancy, 1e-9)) << std::setprecision(6)
         << " times their stated sigma (sum of squared whitened residuals " << info.extra_square << " > "
         << calib::GivenSigmaLimit(extra_redundancy)
         << "): give each measurement's real sigma in the pose file; ";
  }
  if (info.pixel_rows == 0) {
    noise->pixel_redundancy = 0;  // no corners (pose measurements only): no pixel σ to estimate
  } else if (!(noise->pixel_redundancy >= options.min_redundancy)) {
    noise->trusted = false;
    note << "the corners have a redundancy of " << noise->pixel_redundancy << ": the pixel sigma cannot be estimated; ";
  } else {
    double s = std::sqrt(info.pixel_square / noise->pixel_redundancy);
    // The inliers are the corners with |r| <= loss_scale: a truncated sample (calib/plausibility.h).
    if (options.loss != LossKind::kNone) {
      const double untruncated = calib::UntruncatedPixelSigma(s, options.loss_scale);
      if (std::isnan(untruncated)) {
        noise->trusted = false;
        note << "the inlier residuals (" << s << " px per axis) are as large as the robust loss's scale ("
             << options.loss_scale << " px) allows: the pixel noise is not below it, raise --loss_scale; ";
      } else {
        s = untruncated;
      }
    }
    change = std::max(change, std::abs(s / noise->pixel_sigma - 1));
    noise->pixel_sigma = s;
  }
  noise->joint_sigma_estimated.assign(nq, options.joint_noise.size() == 0);
  for (int j = 0; j < nq; ++j) {
    const double red = noise->joint_redundancy[j];
    if (!noise->joint_sigma_estimated[j]) {
      // A given σ the joint offsets contradict (calib/plausibility.h): no PASS/FAIL on it.
      const double t = info.joint_square[j] / (noise->joint_sigma[j] * noise->joint_sigma[j]);
      if (t > calib::GivenJointNoiseLimit(red, lambda_sq[j])) {
        noise->trusted = false;
        note << "joint " << j << "'s readings scatter about " << std::setprecision(2) << std::sqrt(t / red)
             << std::setprecision(6) << " times the given --joint_noise (test statistic " << t << " > "
             << calib::GivenJointNoiseLimit(red, lambda_sq[j])
             << "): give its real reading sigma, or leave --joint_noise out to have it estimated; ";
      }
      continue;
    }
    // When the prior supplies most of the offsets' information (redundancy share below 15 %),
    // the reading noise is below what the data resolve: the estimate keeps shrinking towards 0
    // (the classic behaviour of variance components near 0), the covariance hardly changes, and
    // a larger true σ would have shown in the residuals. Its change then does not hold the loop.
    const bool unresolved = frames > 0 && red < 0.15 * frames;
    if (!unresolved && !(red >= options.min_redundancy)) {
      noise->trusted = false;
      note << "joint " << j << "'s reading sigma rests on a redundancy of " << red << " only (add frames or give --joint_noise); ";
      continue;
    }
    // Floor 1e-9 rad or mm: no detectable reading noise (keeps the prior weight finite).
    const double s = std::max(std::sqrt(info.joint_square[j] / std::max(red, 1e-3)), 1e-9);
    if (!unresolved) change = std::max(change, std::abs(s / noise->joint_sigma[j] - 1));
    noise->joint_sigma[j] = s;
  }
  noise->note = note.str();
  return change;
}

namespace {

// base_from_target through the nominal kinematics from cv::solvePnP in one view (its corners idx).
Eigen::Isometry3d ViewPose(const CaptureData& data, const std::vector<int>& idx, int frame, int camera) {
  const Head& head = *data.head;
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (int i : idx) {
    const CornerObservation& o = data.observations[i];
    object.emplace_back(o.target_point.x(), o.target_point.y(), o.target_point.z());
    image.emplace_back(o.pixel.x(), o.pixel.y());
  }
  const CameraIntrinsics& c = data.intrinsics[camera];
  const cv::Matx33d k(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  const std::vector<double> dist = {c.k1, c.k2, c.p1, c.p2, c.k3};
  cv::Vec3d rvec, tvec;
  if (!cv::solvePnP(object, image, k, dist, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE))
    throw IdentifyError("cv::solvePnP failed for frame " + data.FrameName(frame) + ", camera '" +
                        head.cameras()[camera].name + "'");
  Eigen::Isometry3d camera_from_target = Eigen::Isometry3d::Identity();
  camera_from_target.linear() = AngleAxisToMatrix(Eigen::Vector3d(rvec[0], rvec[1], rvec[2]));
  camera_from_target.translation() = Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
  KinematicsData kin(head);
  ForwardKinematics(head, data.frame_joints[frame], nullptr, &kin);
  return BaseFromCamera(head, kin, camera) * camera_from_target;
}

// Views (frame, camera) → corners of one target.
std::map<std::pair<int, int>, std::vector<int>> TargetViews(const CaptureData& data, int target) {
  std::map<std::pair<int, int>, std::vector<int>> views;
  for (size_t i = 0; i < data.observations.size(); ++i)
    if (data.observations[i].target == target)
      views[{data.observations[i].frame, data.observations[i].camera}].push_back(static_cast<int>(i));
  return views;
}

}  // namespace

Eigen::Isometry3d StartTargetPose(const CaptureData& data) {
  const std::map<std::pair<int, int>, std::vector<int>> views = TargetViews(data, 0);
  const std::vector<int>* best = nullptr;
  std::pair<int, int> best_key;
  for (const auto& [key, idx] : views)
    if (!best || idx.size() > best->size()) best = &idx, best_key = key;
  if (!best || best->size() < 4) throw IdentifyError("no frame has 4 corners in one camera: the target's start pose cannot be found");
  return ViewPose(data, *best, best_key.first, best_key.second);
}

TargetStarts StartTargetPoses(const CaptureData& data, const std::vector<TargetMount>& targets) {
  const Head& head = *data.head;
  TargetStarts s;
  s.pose.assign(targets.size(), Eigen::Isometry3d::Identity());
  s.free.resize(targets.size());
  for (size_t t = 0; t < targets.size(); ++t) {
    const int ti = static_cast<int>(t);
    const std::map<std::pair<int, int>, std::vector<int>> views = TargetViews(data, ti);
    if (targets[t].placement == TargetPlacement::kFree) {
      std::map<int, std::pair<int, const std::vector<int>*>> best;  // frame → (camera, corners)
      for (const auto& [key, idx] : views) {
        auto it = best.find(key.first);
        if (idx.size() >= 4 && (it == best.end() || idx.size() > it->second.second->size())) best[key.first] = {key.second, &idx};
      }
      for (const auto& [frame, view] : best) s.free[t][frame] = ViewPose(data, *view.second, frame, view.first);
      continue;
    }
    const std::vector<int>* best = nullptr;
    std::pair<int, int> best_key;
    for (const auto& [key, idx] : views)
      if (!best || idx.size() > best->size()) best = &idx, best_key = key;
    if (!best || best->size() < 4)
      throw IdentifyError("target '" + targets[t].name + "': no frame has 4 of its corners in one camera: its start pose "
                          "cannot be found");
    const Eigen::Isometry3d base_from_target = ViewPose(data, *best, best_key.first, best_key.second);
    if (targets[t].placement == TargetPlacement::kStatic) {
      s.pose[t] = base_from_target;
    } else {  // on a link: the mount that puts it there at that frame's nominal joints
      KinematicsData kin(head);
      ForwardKinematics(head, data.frame_joints[best_key.first], nullptr, &kin);
      s.pose[t] = BaseFromLink(kin, targets[t].link).inverse() * base_from_target;
    }
  }
  return s;
}


namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Reprojection statistics: RMS before and after (all, per camera, per frame) and the corners the
// robust loss down-weights (|r| > loss_scale at the solution).
void Statistics(const IdentifyProblem& p, const IdentifyOptions& options, const CornerResiduals& before,
                const CornerResiduals& after, IdentificationResult* res, std::vector<bool>* inlier) {
  const CaptureData& data = *p.data;
  const Head& head = *data.head;
  const int m = static_cast<int>(p.corners.size());
  inlier->assign(m, true);
  res->down_weighted.clear();
  double sum_b = 0, sum_a = 0;
  std::vector<ReprojectionRms> cams(head.num_cameras()), frames(data.num_frames());
  for (int c = 0; c < head.num_cameras(); ++c) cams[c].name = head.cameras()[c].name;
  for (int f = 0; f < data.num_frames(); ++f) frames[f].name = data.FrameName(f);
  int used = 0;
  for (int i = 0; i < m; ++i) {
    if (!p.use[i]) {
      (*inlier)[i] = false;  // not in the problem (listed in res->skipped)
      continue;
    }
    ++used;
    const CornerObservation& o = data.observations[i];
    const double rb = before.ok[i] ? before.residuals[i].squaredNorm() : NAN;
    const double ra = after.ok[i] ? after.residuals[i].squaredNorm() : NAN;
    sum_b += rb, sum_a += ra;
    for (ReprojectionRms* r : {&cams[o.camera], &frames[o.frame]}) r->corners++, r->before += rb, r->after += ra;
    if (!after.ok[i] || (options.loss != LossKind::kNone && !(std::sqrt(ra) <= options.loss_scale))) {
      (*inlier)[i] = false;
      res->down_weighted.push_back({i, o.frame, o.camera, o.tag_id, o.corner, std::sqrt(ra)});
    }
  }
  for (std::vector<ReprojectionRms>* v : {&cams, &frames})
    for (ReprojectionRms& r : *v)
      if (r.corners > 0) r.before = std::sqrt(r.before / (2 * r.corners)), r.after = std::sqrt(r.after / (2 * r.corners));
  res->rms_per_camera = cams;
  res->rms_per_frame = frames;
  res->rms_before = used ? std::sqrt(sum_b / (2.0 * used)) : 0.0;
  res->rms_after = used ? std::sqrt(sum_a / (2.0 * used)) : 0.0;
}

// What each non-link block is to a reader: "the pose of static camera 'cam' (mount[cam])".
std::string BlockDescription(const Head& head, const std::vector<TargetMount>& targets, const IdentifyLayout& layout,
                             int i) {
  switch (layout.KindOf(i)) {
    case IdentifyLayout::Kind::kMount: {
      const Camera& c = head.cameras()[(i - layout.MountOffset(0)) / 6];
      return c.link < 0 ? "the pose of static camera '" + c.name + "' (mount[" + c.name + "])"
                        : "the mount of camera '" + c.name + "' on link '" + head.links()[c.link].name + "' (mount[" +
                              c.name + "])";
    }
    case IdentifyLayout::Kind::kTarget: {
      const TargetMount& t = targets[layout.TargetOf(i)];
      const std::string label = layout.labels[layout.BlockStart(i)];
      const std::string block = label.substr(0, label.rfind('.'));
      return t.placement == TargetPlacement::kOnLink
                 ? "the mount of target '" + t.name + "' on link '" + head.links()[t.link].name + "' (" + block + ")"
                 : "the pose of static target '" + t.name + "' (" + block + ")";
    }
    case IdentifyLayout::Kind::kIntrinsics: return "the intrinsics (" + layout.labels[layout.BlockStart(i)] + "...)";
    case IdentifyLayout::Kind::kDevice:
    case IdentifyLayout::Kind::kTool: {
      const IdentifyLayout::PoseBlock& b = layout.pose_blocks[layout.PoseBlockOf(i)];
      const bool device = b.kind == IdentifyLayout::Kind::kDevice;
      const std::string label = (device ? "device[" : "tool[") + b.name + "]";
      const std::string what = device ? "device '" : "tool '";
      return b.link < 0 ? "the pose of " + what + b.name + "' in the base frame (" + label + ")"
                        : "the mount of " + what + b.name + "' on link '" + head.links()[b.link].name + "' (" + label + ")";
    }
    case IdentifyLayout::Kind::kLinkError: break;
  }
  return layout.labels[i];
}

}  // namespace

std::vector<std::string> DescribeAbsorption(const Head& head, const std::vector<TargetMount>& targets,
                                            const IdentifyLayout& layout, const IdentifiabilityAnalysis& a) {
  // Per absorbing block (in layout order): the link errors whose null directions it takes up.
  std::map<int, std::vector<int>> by_block;
  for (const NullDirection& d : a.null_directions) {
    std::vector<int> blocks, links;
    for (const auto& [i, c] : d.components) {
      if (layout.IsLinkError(i)) links.push_back(i);
      else blocks.push_back(layout.BlockStart(i));
    }
    std::sort(blocks.begin(), blocks.end());
    blocks.erase(std::unique(blocks.begin(), blocks.end()), blocks.end());
    for (int b : blocks) by_block[b].insert(by_block[b].end(), links.begin(), links.end());
  }
  std::vector<std::string> out;
  for (auto& [b, links] : by_block) {
    if (links.empty()) continue;
    std::sort(links.begin(), links.end());
    links.erase(std::unique(links.begin(), links.end()), links.end());
    std::string s = BlockDescription(head, targets, layout, b) + " absorbs ";
    for (size_t k = 0; k < links.size(); ++k) s += (k ? ", " : "") + layout.labels[links[k]];
    out.push_back(s);
  }
  return out;
}

namespace {

// kPrior: move x along the weak directions (only) to the representative of least
// Σ_links (x/tol)² (+ 1e-6·Σ_others (x/b)², so directions without link errors are defined too).
Eigen::VectorXd PriorGaugeRepresentative(const Estimability& e, const IdentifyLayout& layout,
                                         const Eigen::VectorXd& tolerance, const Eigen::VectorXd& x) {
  const int w = e.weak_dimension();
  if (w == 0) return x;
  const Eigen::MatrixXd dirs = e.scale.cwiseInverse().asDiagonal() * e.weak;  // n × w physical
  Eigen::VectorXd weight(layout.size());
  for (int i = 0; i < layout.size(); ++i)
    weight[i] = layout.IsLinkError(i) ? 1.0 / tolerance[i] : 1e-3 / e.gauge_bound[i];
  const Eigen::MatrixXd a = weight.asDiagonal() * dirs;
  const Eigen::VectorXd b = -weight.cwiseProduct(x);
  const Eigen::VectorXd step = a.colPivHouseholderQr().solve(b);
  return x + dirs * step;
}

}  // namespace

IdentificationResult IdentifyHead(const CaptureData& data, const IdentifyOptions& options) {
  return IdentifyFromProblem(BuildIdentifyProblem(data, options), options);
}

IdentificationResult IdentifyFromProblem(const IdentifyProblem& p, const IdentifyOptions& options) {
  const CaptureData& data = *p.data;
  const Head& head = *data.head;
  IdentificationResult res;
  res.layout = p.layout;
  res.warnings = p.warnings;
  res.start = p.start;
  res.start_base_from_target = p.start_base_from_target;
  res.num_corners = static_cast<int>(std::count(p.use.begin(), p.use.end(), true));
  res.targets = p.targets;
  res.skipped = p.skipped;
  res.reference = p.reference_note;
  const IdentifyLayout& layout = res.layout;
  const int n = layout.size(), nq = head.num_joints();
  std::vector<bool> prefer(n, false);
  for (int i = 0; i < n; ++i) prefer[i] = layout.IsLinkError(i);

  NoiseModel& noise = res.noise;
  noise.pixel_sigma = options.assumed_pixel_noise;
  noise.joint_sigma = options.joint_noise.size() ? options.joint_noise : DefaultJointSigma(head);
  noise.joint_sigma_estimated.assign(nq, options.joint_noise.size() == 0);
  Eigen::VectorXd x = p.start;
  std::vector<Eigen::VectorXd> dq = p.ZeroLocal();

  // Identifiability at the start, from the model and the views alone (pixels do not enter): which
  // parameters the fix gauge holds, and whether anything but link errors is undetermined.
  auto t0 = std::chrono::steady_clock::now();
  std::vector<std::string> cannot;
  {
    const WhitenedInformation info =
        ComputeWhitenedInformation(p, x, dq, noise.pixel_sigma, noise.joint_sigma, nullptr, options.num_threads);
    res.before = AnalyseIdentifiability(info.r_factor, prefer, options.rank_tolerance, 1.0, info.rows);
    // A null direction is a failure of the data only when it remains with every link error held
    // (e.g. the mounts trading with the target): one that needs a link error is that error
    // absorbed by a pose (a static camera's pose takes the first link's dθ), reported as such.
    // Judged on the information of the other parameters alone, not on the components a null
    // direction lists: a link error's share of it may be small in column-scaled units (a
    // tracker 2.5 m away turns the tool by the same angle as dθ with a 10x larger column)
    // and still be what makes it null. The reference is no failure.
    std::vector<int> others;
    std::vector<std::string> labels;
    for (int i = 0; i < n; ++i)
      if (!layout.IsLinkError(i) && std::find(p.reference.begin(), p.reference.end(), i) == p.reference.end())
        others.push_back(i), labels.push_back(layout.labels[i]);
    Eigen::MatrixXd sub(info.r_factor.rows(), others.size());
    for (size_t k = 0; k < others.size(); ++k) sub.col(k) = info.r_factor.col(others[k]);
    const IdentifiabilityAnalysis held = AnalyseIdentifiability(sub, std::vector<bool>(others.size(), false),
                                                                options.rank_tolerance, 1.0, info.rows);
    for (const NullDirection& d : held.null_directions) cannot.push_back(d.Describe(labels));
  }
  if (!cannot.empty()) {
    std::ostringstream s;
    s << "the data (" << data.num_frames() << " frames, " << res.num_corners << " corners";
    if (!p.poses.residuals.empty()) s << ", " << p.poses.residuals.size() << " pose measurements";
    s << ") cannot determine ";
    for (size_t i = 0; i < cannot.size(); ++i) s << (i ? "; " : "") << cannot[i];
    s << " — add frames that move the joints and show the target to every camera";
    throw IdentifyError(s.str());
  }
  res.analysis_seconds += Seconds(t0);

  const CornerResiduals before = CornersAt(p, x, dq, options.num_threads);
  const std::vector<Vector6d> poses_before = EvaluatePoses(p, x, dq);
  // Solve, re-estimate the variance components, re-solve while they move by more than 2 %.
  const int max_solves = options.joint_noise.size() ? 3 : 8;
  std::vector<bool> inlier;
  WhitenedInformation info;
  Estimability est;
  const Eigen::VectorXd bound = GaugeBound(layout);
  t0 = std::chrono::steady_clock::now();
  SchurSolves solves(p, options, res.before.resolved, &x, &dq);
  res.solve_seconds += Seconds(t0);
  for (int solve = 0;; ++solve) {
    t0 = std::chrono::steady_clock::now();
    const SolverSummary s = solves.Run(noise);
    res.solve_seconds += Seconds(t0);
    if (solve == 0) res.summary = s;
    res.summary.iterations += solve ? s.iterations : 0;
    res.summary.termination = s.termination;
    res.summary.final_cost = s.final_cost;
    res.summary.converged = s.converged;
    res.summary.usable = s.usable;
    res.summary.solves = solve + 1;
    if (!s.usable) break;
    t0 = std::chrono::steady_clock::now();
    const CornerResiduals after = CornersAt(p, x, dq, options.num_threads);
    Statistics(p, options, before, after, &res, &inlier);
    info = ComputeWhitenedInformation(p, x, dq, noise.pixel_sigma, noise.joint_sigma, &inlier, options.num_threads);
    est = AnalyseEstimability(info.r_factor, bound, options.rank_tolerance);
    const double change = UpdateNoise(info, est, options, &noise);
    res.analysis_seconds += Seconds(t0);
    if (change < 0.02 || solve + 1 >= max_solves) {
      if (change >= 0.02)
        res.warnings.push_back("the variance components were still changing after " + std::to_string(solve + 1) + " solves");
      break;
    }
  }
  if (res.num_corners > 0 && res.down_weighted.size() > kDownWeightedShareWarning * res.num_corners) {
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "%zu of %d corners (%.1f %%) are down-weighted by the robust loss (|r| > %g px), more than the %.0f %% "
                  "at which avs warns: the fit rests on the others; check the data for wrong tag ids, a board that "
                  "moved, or bad detections (the corners are listed in the report)",
                  res.down_weighted.size(), res.num_corners, 100.0 * res.down_weighted.size() / res.num_corners,
                  options.loss_scale, 100 * kDownWeightedShareWarning);
    res.warnings.push_back(buf);
  }
  res.converged = res.summary.converged;
  res.cost_before = res.summary.initial_cost / std::max(1, res.num_corners);
  res.cost_after = res.summary.final_cost / std::max(1, res.num_corners);
  res.frame_local = dq;
  for (const Eigen::VectorXd& l : dq) res.joint_offsets.push_back(l.head(nq));

  res.sigma = Eigen::VectorXd::Constant(n, NAN);
  res.measured.assign(n, false);
  Eigen::VectorXd presented = x;
  if (res.summary.usable && options.compute_covariance) {
    // The covariance at the final variance components.
    t0 = std::chrono::steady_clock::now();
    info = ComputeWhitenedInformation(p, x, dq, noise.pixel_sigma, noise.joint_sigma, &inlier, options.num_threads);
    est = AnalyseEstimability(info.r_factor, bound, options.rank_tolerance);
    res.after = AnalyseIdentifiability(info.r_factor, prefer, options.rank_tolerance, 1.0, info.rows);
    res.estimability = est;
    res.covariance = est.covariance;
    if (options.cluster_robust_covariance)
      res.covariance = ClusterRobustCovariance(p, x, dq, noise.pixel_sigma, noise.joint_sigma, &inlier, est.covariance);
    std::vector<int> unmeasured_links;
    for (int i = 0; i < n; ++i) {
      double sigma = 0;
      res.measured[i] = est.IsEstimable(Eigen::VectorXd::Unit(n, i), &sigma);
      if (res.measured[i]) res.sigma[i] = options.cluster_robust_covariance ? std::sqrt(res.covariance(i, i)) : sigma;
      else if (layout.IsLinkError(i)) unmeasured_links.push_back(i);
    }
    res.combinations = EstimableCombinations(est, unmeasured_links, x);
    res.correlation = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        if (res.measured[i] && res.measured[j])
          res.correlation(i, j) = res.covariance(i, j) / (res.sigma[i] * res.sigma[j]);
    if (options.gauge == GaugeMode::kPrior) {
      presented = PriorGaugeRepresentative(est, layout, options.link_error_tolerance, x);
      // A measured value does not depend on the gauge (it moves by rounding only): keep it exact.
      for (int i = 0; i < n; ++i)
        if (res.measured[i]) presented[i] = x[i];
    }
    res.analysis_seconds += Seconds(t0);
    res.covariance_method = "errors in variables: per-frame joint-reading offsets with a prior, corners whitened by "
                            "the pixel sigma; (J'WJ)+ with the offsets eliminated";
    if (options.cluster_robust_covariance)
      res.covariance_method += "; cluster-robust (sandwich) by tag: corners of one tag in one image may be correlated";
    if (!p.poses.residuals.empty()) res.covariance_method += "; pose measurements whitened by their stated sigma";
    if (!noise.trusted) res.warnings.push_back("the noise model cannot be trusted: " + noise.note + "no PASS/FAIL");
  } else if (!res.summary.usable) {
    res.warnings.push_back("the solve produced no usable solution: no covariance");
  }
  res.residual_sigma = noise.pixel_sigma;

  std::ostringstream gauge;
  if (res.before.resolved.empty()) {
    gauge << "nothing to resolve: every parameter is determined";
  } else {
    gauge << (options.gauge == GaugeMode::kPrior
                  ? "prior gauge: solved with one parameter per null direction held, then moved along the weak directions to the least "
                    "tolerance-weighted norm; the data cannot determine:"
                  : "held at 0 (one per direction the data cannot determine):");
    for (int i : res.before.resolved) gauge << " " << layout.labels[i];
  }
  res.gauge_resolution = gauge.str();

  // Identified quantities, as presented.
  res.estimate = presented;
  res.link_errors = presented.head(head.num_errors());
  for (int c = 0; c < head.num_cameras(); ++c)
    res.link_from_camera.push_back(head.cameras()[c].link_from_camera * PoseFromBlock(presented.data() + layout.MountOffset(c)));
  res.target_poses.assign(p.targets.size(), Eigen::Isometry3d::Identity());
  res.free_target_poses.resize(p.targets.size());
  for (size_t t = 0; t < p.targets.size(); ++t) {
    const int ti = static_cast<int>(t);
    switch (p.targets[t].placement) {
      case TargetPlacement::kStatic:
        res.target_poses[t] = PoseFromBlock(presented.data() + layout.TargetOffset(ti)) * p.target_starts.pose[t];
        break;
      case TargetPlacement::kOnLink:
        res.target_poses[t] = p.target_starts.pose[t] * PoseFromBlock(presented.data() + layout.TargetOffset(ti));
        break;
      case TargetPlacement::kFree:
        for (const auto& [f, start] : p.target_starts.free[t]) {
          const int off = p.LocalTargetOffset(f, ti);
          if (off >= 0) res.free_target_poses[t][f] = PoseFromBlock(dq[f].data() + off) * start;
        }
        break;
    }
  }
  if (p.targets[0].placement == TargetPlacement::kStatic) res.base_from_target = res.target_poses[0];
  // Pose measurements: the identified device and tool poses, and each device's error RMS.
  const IdentifyProblem::PoseObservations& po = p.poses;
  res.num_poses = static_cast<int>(po.residuals.size());
  auto identified = [&](const Eigen::Isometry3d& start, int block, bool left) {
    if (block < 0) return start;
    const Eigen::Isometry3d d = PoseFromBlock(presented.data() + block);
    return left ? d * start : start * d;
  };
  for (size_t k = 0; k < po.devices.size(); ++k)
    res.parent_from_device.push_back(identified(po.start.parent_from_device[k], po.device_block[k], po.devices[k].link < 0));
  for (size_t k = 0; k < po.tools.size(); ++k)
    res.parent_from_tool.push_back(identified(po.start.parent_from_tool[k], po.tool_block[k], po.tools[k].link < 0));
  if (res.num_poses > 0) {
    const std::vector<Vector6d> poses_after = EvaluatePoses(p, x, dq);  // the solution itself (any gauge)
    res.pose_rms.resize(po.devices.size());
    for (size_t k = 0; k < po.devices.size(); ++k) res.pose_rms[k].device = po.devices[k].name;
    for (int i = 0; i < res.num_poses; ++i) {
      PoseRms& r = res.pose_rms[po.device[i]];
      ++r.measurements;
      r.position_before += poses_before[i].head<3>().squaredNorm(), r.angle_before += poses_before[i].tail<3>().squaredNorm();
      r.position_after += poses_after[i].head<3>().squaredNorm(), r.angle_after += poses_after[i].tail<3>().squaredNorm();
    }
    for (PoseRms& r : res.pose_rms) {
      const double d = 3.0 * std::max(1, r.measurements);
      r.position_before = std::sqrt(r.position_before / d), r.position_after = std::sqrt(r.position_after / d);
      r.angle_before = std::sqrt(r.angle_before / d), r.angle_after = std::sqrt(r.angle_after / d);
    }
  }
  res.absorbed = DescribeAbsorption(head, p.targets, layout, res.before);
  for (int c = 0; c < head.num_cameras(); ++c)
    res.intrinsics.push_back(layout.intrinsics ? CameraIntrinsics::FromArray(presented.data() + layout.IntrinsicsOffset(c),
                                                                             data.intrinsics[c].width, data.intrinsics[c].height)
                                               : data.intrinsics[c]);
  for (std::string& w : calib::ImplausibleSizeWarnings(head, res.link_errors, res.link_from_camera, res.base_from_target))
    res.warnings.push_back(std::move(w));  // lengths 1000x off (issue 16; calib/plausibility.h)
  std::ostringstream msg;
  msg << (res.converged ? "converged" : "did not converge") << " after " << res.summary.iterations << " iterations in "
      << res.summary.solves << " re-weighted solve(s) (" << res.summary.termination << ")";
  if (res.num_corners > 0) msg << "; reprojection RMS " << res.rms_before << " -> " << res.rms_after << " px";
  for (const PoseRms& r : res.pose_rms)
    if (r.measurements > 0)
      msg << "; pose RMS of '" << r.device << "' " << r.position_before << " -> " << r.position_after << " mm, "
          << RadToDeg(r.angle_before) << " -> " << RadToDeg(r.angle_after) << " deg";
  res.message = msg.str();
  return res;
}

}  // namespace avs
