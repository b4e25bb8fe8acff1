#include "calib/simulate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>


#include "calib/detection.h"
#include "calib/image_io.h"
#include "calib/lens.h"
#include "calib/pose_measurements.h"
#include "model/io/atomic_file.h"
#include "model/io/input_file.h"
#include "model/io/plan_file.h"
#include "model/kinematics.h"
#include "model/parallel.h"
#include "model/random.h"

namespace avs::calib {
namespace fs = std::filesystem;

namespace {

// What a non-static target's pose is in a simulation, for the message refusing a base_from_target.
std::string PlacementNote(const Head& head, size_t index) {
  if (index >= head.targets().size()) return "target " + std::to_string(index + 1);
  const TargetMount& m = head.targets()[index];
  const std::string name = "target '" + m.name + "' (head file targets[" + std::to_string(index) + "])";
  if (m.placement == TargetPlacement::kOnLink)
    return name + " is carried by link '" + head.links()[m.link].name +
           "': its pose is the head's mount, offset by as_built.target_mount_rotation / target_mount_translation";
  return name + " is moved by hand: its pose is drawn per frame (moving_target)";
}

// more_targets: [{target: file, base_from_target: pose}, ...]; targets a detector could confuse
// are refused here as LoadDataset would refuse the dataset.
template <typename Existing>
void LoadMoreTargets(const io::YamlNode& root, const io::FileUnits& units, const Existing& existing, SimulationConfig* c) {
  const auto more = root.Optional("more_targets");
  if (!more) return;
  std::vector<const Target*> all = {&c->target};
  c->more_targets.reserve(more->Sequence().size());
  const std::vector<TargetMount> placements =
      DatasetTargetPlacements(c->head->head, std::vector<std::string>(1 + more->Sequence().size()));
  for (const io::YamlNode& n : more->Sequence()) {
    n.CheckKeys({"target", "base_from_target"});
    SimulationConfig::MoreTarget m;
    m.path = existing(n["target"]);
    m.target = LoadTargetFile(m.path);
    const size_t index = c->more_targets.size() + 1;  // in the dataset's target order
    // Placed by the one rule (calib/dataset.h; a count mismatch is refused after the list is read).
    const bool is_static = index < placements.size() && placements[index].placement == TargetPlacement::kStatic;
    if (is_static) {
      m.base_from_target = io::ReadPose(n["base_from_target"], units);
    } else if (n.Has("base_from_target")) {
      n["base_from_target"].Fail(PlacementNote(c->head->head, index) + ": remove its base_from_target");
    }
    for (const Target* t : all) {
      const std::string why = TargetConflict(*t, m.target);
      if (!why.empty()) n["target"].Fail(why);
    }
    c->more_targets.push_back(std::move(m));
    all.push_back(&c->more_targets.back().target);
  }
}

}  // namespace

SimulationConfig LoadSimulationConfig(const std::string& path) {
  const io::YamlNode root = io::YamlNode::LoadFile(path);
  root.CheckKeys({"description", "units", "head", "target", "as_built", "base_from_target", "cameras", "frames",
                  "joints", "selection", "encoder_noise_sigma", "render", "image", "more_targets", "moving_target",
                  "pose_measurements"});
  SimulationConfig c;
  c.path = path;
  const fs::path dir = fs::path(path).parent_path();
  const io::FileUnits units = io::ReadUnits(root);
  if (auto d = root.Optional("description")) c.description = d->String();
  const auto existing = [&](const io::YamlNode& n) {
    const std::string p = (dir / n.String()).string();
    std::error_code ec;
    if (!fs::exists(p, ec)) n.Fail("file '" + p + "' does not exist");
    return p;
  };
  c.head_path = existing(root["head"]);
  c.head = io::LoadHeadFile(c.head_path);
  const Head& head = c.head->head;
  c.target_path = existing(root["target"]);
  c.target = LoadTargetFile(c.target_path);

  // The head-file rule (io::HeadFile::ModelForUse): a head file with an as_built block is the
  // as-built head, so its link errors and mounts are the simulation's truth.
  if (c.head->as_built) {
    if (auto ab = root.Optional("as_built"))
      ab->Fail("the head file " + c.head_path + " is an as-built head (it has an as_built block): its link errors "
               "and mounts are the simulation's truth; remove this as_built block, or name the nominal head file");
    c.link_errors = c.head->as_built->link_errors;
    c.mounts = c.head->as_built->mounts;
  } else if (head.num_links() == 0 && !root.Has("as_built")) {
    c.link_errors = Eigen::VectorXd(0);  // a camera or a rig: no links, no link errors; nominal mounts
  } else {
    const io::YamlNode ab = root["as_built"];
    ab.CheckKeys({"plan_file", "plan", "head_file", "mount_rotation", "mount_translation", "target_mount_rotation",
                  "target_mount_translation"});
    if (ab.Has("plan_file") && ab.Has("head_file"))
      ab.Fail("give one of plan_file (errors drawn within a plan's tolerances) or head_file (an as_built block), not both");
    if (!ab.Has("plan_file") && !ab.Has("head_file")) {
      if (head.num_links() > 0)
        ab.Fail("give one of plan_file (errors drawn within a plan's tolerances) or head_file (an as_built block)");
      c.link_errors = Eigen::VectorXd(0);  // a head without links has no link errors
      if (ab.Has("plan")) ab["plan"].Fail("'plan' goes with plan_file");
    }
    if (auto pf = ab.Optional("plan_file")) {
      c.plan_path = existing(*pf);
      const io::PlanFile plans = io::LoadPlanFile(c.plan_path, head);
      c.plan_name = ab["plan"].String();
      const TolerancePlan* plan = plans.Find(c.plan_name);
      if (!plan) ab["plan"].Fail("no plan '" + c.plan_name + "' in " + c.plan_path);
      c.tolerances = plan->ToleranceVector(head);
    } else if (ab.Has("head_file")) {
      const io::YamlNode hf = ab["head_file"];
      const io::HeadFile as_built = io::LoadHeadFile(existing(hf));
      if (!as_built.as_built) hf.Fail("the head file has no as_built block");
      if (as_built.head.num_errors() != head.num_errors() || as_built.head.num_cameras() != head.num_cameras())
        hf.Fail("the head file describes a different head");
      c.link_errors = as_built.as_built->link_errors;
      c.mounts = as_built.as_built->mounts;
      if (ab.Has("plan")) ab["plan"].Fail("'plan' goes with plan_file");
    }
    if (auto m = ab.Optional("mount_rotation")) c.mount_rotation = m->Tolerance(units, true);
    if (auto m = ab.Optional("mount_translation")) c.mount_translation = m->Tolerance(units, false);
    if (auto m = ab.Optional("target_mount_rotation")) c.target_mount_rotation = m->Tolerance(units, true);
    if (auto m = ab.Optional("target_mount_translation")) c.target_mount_translation = m->Tolerance(units, false);
  }
  LoadMoreTargets(root, units, existing, &c);
  // Where each target hangs: the head file's targets: list (one per dataset target), else static.
  std::vector<std::string> target_paths = {c.target_path};
  for (const SimulationConfig::MoreTarget& m : c.more_targets) target_paths.push_back(m.path);
  if (const std::string why = TargetCountMismatch(head, c.head_path, static_cast<int>(target_paths.size()),
                                                  "this file (target, then more_targets)");
      !why.empty())
    root[root.Has("more_targets") ? "more_targets" : "target"].Fail(why);
  c.placements = DatasetTargetPlacements(head, target_paths);
  bool any_moving = false, any_on_link = false;
  for (const TargetMount& m : c.placements) {
    any_moving = any_moving || m.placement == TargetPlacement::kFree;
    any_on_link = any_on_link || m.placement == TargetPlacement::kOnLink;
  }
  if (c.placements[0].placement == TargetPlacement::kStatic)
    c.base_from_target = io::ReadPose(root["base_from_target"], units);
  else if (root.Has("base_from_target"))
    root["base_from_target"].Fail(PlacementNote(head, 0) + ": remove base_from_target");
  if (!any_on_link)
    for (const char* key : {"target_mount_rotation", "target_mount_translation"})
      if (auto ab = root.Optional("as_built"); ab && ab->Has(key)) (*ab)[key].Fail("no target of the head file is carried by a link");
  if (any_moving) {
    const io::YamlNode mt = root["moving_target"];
    mt.CheckKeys({"camera", "distance", "max_tilt", "max_roll", "centre_within"});
    SimulationConfig::MovingPoses mp;
    if (auto cn = mt.Optional("camera")) {
      mp.camera = head.FindCamera(cn->String());
      if (mp.camera < 0) cn->Fail("unknown camera '" + cn->String() + "'");
    }
    const std::vector<io::YamlNode> dist = mt["distance"].Sequence();
    if (dist.size() != 2) mt["distance"].Fail("expected [nearest, farthest] (length unit): the board centre's depth");
    mp.near_mm = dist[0].Quantity(units, false, io::Sign::kPositive);
    mp.far_mm = dist[1].Quantity(units, false, io::Sign::kPositive);
    if (!(mp.far_mm >= mp.near_mm)) dist[1].Fail("farthest must be at least nearest");
    if (auto v = mt.Optional("max_tilt")) {
      mp.max_tilt = v->Angle(units, io::Sign::kNonNegative);
      if (mp.max_tilt >= kPi / 2) v->Fail("less than 90 deg");
    }
    if (auto v = mt.Optional("max_roll")) {
      mp.max_roll = v->Angle(units, io::Sign::kNonNegative);
      if (mp.max_roll > kPi) v->Fail("at most 180 deg");
    }
    if (auto v = mt.Optional("centre_within")) mp.centre_within = v->InRange(0, 1);
    c.moving = mp;
  } else if (root.Has("moving_target")) {
    root["moving_target"].Fail("no target of the head file is moved by hand (link: moving)");
  }

  c.cameras.assign(head.num_cameras(), CameraIntrinsics{});
  std::vector<bool> seen(head.num_cameras(), false);
  for (const io::YamlNode& cn : root["cameras"].Sequence()) {
    cn.CheckKeys({"name", "image_size", "intrinsics"});
    const std::string name = cn["name"].String();
    const int cam = head.FindCamera(name);
    if (cam < 0) cn["name"].Fail("unknown camera '" + name + "'");
    if (seen[cam]) cn["name"].Fail("camera '" + name + "' is listed twice");
    seen[cam] = true;
    const std::vector<io::YamlNode> size = cn["image_size"].Sequence();
    if (size.size() != 2) cn["image_size"].Fail("expected [width, height] in px");
    const io::YamlNode in = cn["intrinsics"];
    c.cameras[cam] = ReadIntrinsics(in, size[0].Int(1, 100000), size[1].Int(1, 100000));
  }
  for (int cam = 0; cam < head.num_cameras(); ++cam)
    if (!seen[cam]) root["cameras"].Fail("camera '" + head.cameras()[cam].name + "' of the head is not listed");

  c.frames = root["frames"].Int(1, 10000);
  // Explicit joint positions (a plan of `avs plan-capture`): rendered as given, in order.
  if (auto js = root.Optional("joints")) {
    if (c.moving) js->Fail("a target moved by hand is drawn per frame candidate and selected; remove joints");
    if (root.Has("selection")) root["selection"].Fail("'selection' chooses drawn joint positions; remove it when 'joints' are given");
    const std::vector<io::YamlNode> rows = js->Sequence();
    if (static_cast<int>(rows.size()) != c.frames)
      js->Fail("frames is " + std::to_string(c.frames) + " but " + std::to_string(rows.size()) + " joint positions are listed");
    for (const io::YamlNode& row : rows) {
      const std::vector<io::YamlNode> v = row.Sequence();
      if (static_cast<int>(v.size()) != head.num_joints())
        row.Fail("expected " + std::to_string(head.num_joints()) + " joint values (one per joint of the head, in its order)");
      Eigen::VectorXd q(head.num_joints());
      for (int j = 0; j < head.num_joints(); ++j) {
        const Joint& joint = head.joints()[j];
        q[j] = v[j].Quantity(units, joint.type == JointType::kRevolute);
        if (q[j] < joint.lower - 1e-9 || q[j] > joint.upper + 1e-9) v[j].Fail("outside the limits of joint '" + joint.name + "'");
      }
      c.joints.push_back(q);
    }
  }
  if (auto sel = root.Optional("selection")) {
    sel->CheckKeys({"candidates", "min_tags", "min_tag_px", "max_tilt"});
    if (auto v = sel->Optional("candidates")) {
      const long n = v->Int();
      if (n < 1 || n > 10000000) v->Fail("expected 1 to 10000000");
      c.candidates = static_cast<int>(n);
    }
    if (auto v = sel->Optional("min_tags")) {
      const long n = v->Int();
      if (n < 1 || n > c.target.num_tags()) v->Fail("expected 1 to the number of tags (" + std::to_string(c.target.num_tags()) + ")");
      c.min_tags = static_cast<int>(n);
    }
    if (auto v = sel->Optional("min_tag_px")) c.min_tag_px = v->InRange(0, io::kMaxPixels);
    if (auto v = sel->Optional("max_tilt")) {
      c.max_tilt = v->Angle(units, io::Sign::kPositive);
      if (c.max_tilt > kPi / 2) v->Fail("at most 90 deg");
    }
  }
  if (c.min_tags > c.target.num_tags()) c.min_tags = c.target.num_tags();
  if (head.num_joints() == 0 && !c.moving)
    root["head"].Fail("the head has no joints and no target is moved by hand: every frame would be the same view "
                      "(declare the target with link: moving in the head file's targets: list)");
  if (auto e = root.Optional("encoder_noise_sigma")) c.encoder_noise_sigma = e->Tolerance(units, true);
  if (auto r = root.Optional("render")) {
    r->CheckKeys({"supersample", "blur_sigma_px", "noise_sigma", "lighting", "black", "white", "background"});
    RenderOptions& o = c.render;
    if (auto v = r->Optional("supersample")) o.supersample = v->Int(1, 16);
    if (auto v = r->Optional("blur_sigma_px")) o.blur_sigma_px = v->Double();
    if (auto v = r->Optional("noise_sigma")) o.noise_sigma = v->Double();
    if (auto v = r->Optional("lighting")) o.lighting = v->Double();
    if (auto v = r->Optional("black")) o.black = v->Double();
    if (auto v = r->Optional("white")) o.white = v->Double();
    if (auto v = r->Optional("background")) o.background = v->Double();
    const std::string why = ValidateRenderOptions(o);
    if (!why.empty()) r->Fail(why);
  }
  if (auto pm = root.Optional("pose_measurements")) {
    // device: {name, base_from_device, known}, tool: {name, link, link_from_tool, known}, sigma: {position, angle}
    pm->CheckKeys({"device", "tool", "sigma"});
    SimulationConfig::PoseMeasurements p;
    const io::YamlNode dev = (*pm)["device"], tool = (*pm)["tool"], sigma = (*pm)["sigma"];
    dev.CheckKeys({"name", "base_from_device", "known"});
    tool.CheckKeys({"name", "link", "link_from_tool", "known"});
    sigma.CheckKeys({"position", "angle"});
    if (auto n = dev.Optional("name")) p.device = n->String();
    if (auto n = tool.Optional("name")) p.tool = n->String();
    if (p.device.empty()) dev["name"].Fail("empty name");
    if (p.tool.empty()) tool["name"].Fail("empty name");
    p.base_from_device = io::ReadPose(dev["base_from_device"], units);
    if (auto k = dev.Optional("known")) p.device_known = k->Bool();
    const std::string link = tool["link"].String();
    p.tool_link = head.FindLink(link);
    if (p.tool_link < 0)
      tool["link"].Fail("expected a link of the head (the tool moves with it; the device stands on the base), got '" +
                        io::Excerpt(link) + "'");
    p.link_from_tool = io::ReadPose(tool["link_from_tool"], units);
    if (auto k = tool.Optional("known")) p.tool_known = k->Bool();
    p.sigma_position = sigma["position"].Length(units, io::Sign::kPositive);
    p.sigma_angle = sigma["angle"].Angle(units, io::Sign::kPositive);
    c.poses = p;
  }
  if (auto im = root.Optional("image")) {
    im->CheckKeys({"format", "quality"});
    c.image_format = (*im)["format"].String();
    if (c.image_format != "png" && c.image_format != "jpg") (*im)["format"].Fail("expected png or jpg");
    if (auto q = im->Optional("quality")) {
      if (c.image_format != "jpg") q->Fail("quality goes with format jpg");
      const long v = q->Int();
      if (v < 1 || v > 100) q->Fail("expected 1 to 100");
      c.jpeg_quality = static_cast<int>(v);
    }
  }
  return c;
}

WorkEstimate EstimateSimulation(const SimulationConfig& c) {
  long width = 0, height = 0;
  for (const CameraIntrinsics& k : c.cameras) width = std::max<long>(width, k.width), height = std::max<long>(height, k.height);
  return EstimateRendering(width, height, c.render.supersample, c.frames, static_cast<long>(c.cameras.size()), c.candidates,
                           "rendering " + c.path);
}

std::vector<int> VisibleTags(const Target& target, const CameraIntrinsics& k, const Eigen::Isometry3d& camera_from_target,
                             const VisibilityRule& rule) {
  std::vector<int> good;
  const Eigen::Vector3d normal = camera_from_target.linear().col(2);
  for (int id : target.TagIds()) {
    const auto corners = *FeatureQuad(target, id);
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    std::array<Eigen::Vector2d, 4> px;
    bool ok = true;
    for (int j = 0; j < 4 && ok; ++j) {
      const Eigen::Vector3d p = camera_from_target * corners[j];
      centre += p / 4;
      if (!(p.z() > 1)) ok = false;
      px[j] = Project(k, p);
      ok = ok && px[j].x() >= 1 && px[j].y() >= 1 && px[j].x() <= k.width - 2 && px[j].y() <= k.height - 2;
    }
    if (!ok) continue;
    if (!(centre.z() >= rule.near_mm && centre.z() <= rule.far_mm)) continue;
    // Facing the camera, within the tilt limit.
    const double cos_tilt = normal.dot(centre.normalized());  // normal points into the board
    if (!(cos_tilt >= std::cos(rule.max_tilt))) continue;
    double min_edge = 1e18;
    for (int j = 0; j < 4; ++j) min_edge = std::min(min_edge, (px[j] - px[(j + 1) % 4]).norm());
    if (min_edge >= rule.min_tag_px) good.push_back(id);
  }
  return good;
}

namespace {

// The dataset's targets: [target, more_targets...], their source files, the names of their
// copies in the dataset folder, and their poses in the base frame.
struct SimulatedTargets {
  std::vector<Target> targets;
  std::vector<std::string> paths, copies;
  std::vector<Eigen::Isometry3d> poses;
};

SimulatedTargets AllTargets(const SimulationConfig& c) {
  SimulatedTargets s{{c.target}, {c.target_path}, {"target.yaml"}, {c.base_from_target}};
  for (size_t i = 0; i < c.more_targets.size(); ++i) {
    s.targets.push_back(c.more_targets[i].target);
    s.paths.push_back(c.more_targets[i].path);
    s.copies.push_back("target-" + std::to_string(i + 2) + ".yaml");
    s.poses.push_back(c.more_targets[i].base_from_target);
  }
  return s;
}

// A uniform offset D: rotations about z, y, x of up to `rotation` rad and a translation of up to
// `translation` mm per axis, drawn from stream `stream`, item `index` (a camera's or a target's).
Eigen::Isometry3d DrawOffset(uint64_t seed, uint64_t stream, uint64_t index, double rotation, double translation) {
  double u[6];
  for (int i = 0; i < 6; ++i) u[i] = 2 * CounterUniform(seed, {stream, index, static_cast<uint64_t>(i)}) - 1;
  Eigen::Isometry3d offset = Eigen::Isometry3d::Identity();
  offset.linear() = (Eigen::AngleAxisd(rotation * u[2], Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(rotation * u[1], Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(rotation * u[0], Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
  offset.translation() = translation * Eigen::Vector3d(u[3], u[4], u[5]);
  return offset;
}

// The centre of a target's feature points (target frame, mm): what a moving pose places.
Eigen::Vector3d TargetCentre(const Target& t) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (int id : t.FeatureIds())
    for (int j = 0; j < t.corners_per_feature(); ++j) sum += *FeaturePoint(t, id, j), ++n;
  return n ? Eigen::Vector3d(sum / n) : Eigen::Vector3d::Zero();
}

// The camera_from_target of a moving target from six uniform draws u in [0, 1) (the
// SimulationConfig::MovingPoses distribution).
Eigen::Isometry3d MovingPose(const SimulationConfig::MovingPoses& m, const CameraIntrinsics& k, const Eigen::Vector3d& centre,
                             const double u[6]) {
  const double px = k.width * (0.5 + m.centre_within * (u[0] - 0.5)), py = k.height * (0.5 + m.centre_within * (u[1] - 0.5));
  const double depth = m.near_mm + (m.far_mm - m.near_mm) * u[2];
  const Eigen::Vector3d at = depth * Eigen::Vector3d((px - k.cx) / k.fx, (py - k.cy) / k.fy, 1);
  const double phi = 2 * kPi * u[3];
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(m.max_tilt * u[4], Eigen::Vector3d(std::cos(phi), std::sin(phi), 0)) *
                   Eigen::AngleAxisd(m.max_roll * (2 * u[5] - 1), Eigen::Vector3d::UnitZ()))
                      .toRotationMatrix();
  pose.translation() = at - pose.linear() * centre;
  return pose;
}

// Every feature corner of every target whose true pixel lies inside the image and in front of
// the camera.
std::vector<TrueCorner> TrueCorners(const SimulatedTargets& s, const CameraIntrinsics& k,
                                    const std::vector<Eigen::Isometry3d>& camera_from_targets) {
  std::vector<TrueCorner> out;
  for (size_t i = 0; i < s.targets.size(); ++i) {
    const Eigen::Isometry3d& camera_from_target = camera_from_targets[i];
    for (int id : s.targets[i].FeatureIds()) {
      for (int j = 0; j < s.targets[i].corners_per_feature(); ++j) {
        const Eigen::Vector3d p = camera_from_target * *FeaturePoint(s.targets[i], id, j);
        if (!(p.z() > 0)) continue;
        const Eigen::Vector2d px = Project(k, p);
        if (px.x() >= 0 && px.y() >= 0 && px.x() <= k.width - 1 && px.y() <= k.height - 1)
          out.push_back(TrueCorner{static_cast<int>(i), id, j, px});
      }
    }
  }
  return out;
}

int CountGoodTags(const SimulationConfig& c, const CameraIntrinsics& k, const Eigen::Isometry3d& camera_from_target) {
  return static_cast<int>(VisibleTags(c.target, k, camera_from_target, VisibilityRule{c.min_tag_px, c.max_tilt}).size());
}

}  // namespace

// The files of the dataset a simulation replaces (docs/limits.md, "Outputs"): its manifest, the
// images it names, and its detections cache. They are not carried into the new dataset; every
// other file of the folder is (a simulation file or notes kept there). A manifest that cannot be
// read names no images: its images are then carried over, unused.
namespace {
constexpr const char* kPosesName = "poses.yaml";

// The pose measurements of a simulated capture (SimulationConfig::PoseMeasurements): one per frame,
// its id and joint readings, the exact device_from_tool at the true joints and link errors, disturbed.
PoseMeasurementSet SimulatedPoses(const SimulationConfig& c, uint64_t seed, const Dataset& d) {
  const Head& head = c.head->head;
  const SimulationConfig::PoseMeasurements& p = *c.poses;
  const GroundTruth& truth = *d.truth;
  PoseMeasurementSet set;
  set.devices = {{p.device, -1, std::nullopt, p.device_known, 0}};
  if (p.device_known) set.devices[0].parent_from_frame = p.base_from_device;
  set.tools = {{p.tool, p.tool_link, p.link_from_tool, p.tool_known, 0}};
  KinematicsData kin(head);
  for (size_t f = 0; f < d.frames.size(); ++f) {
    ForwardKinematics(head, truth.true_joints[f], &truth.link_errors, &kin);
    const Eigen::Isometry3d exact = p.base_from_device.inverse() * kin.base_from_link[p.tool_link] * p.link_from_tool;
    Eigen::Vector3d eta, nu;
    for (int k = 0; k < 3; ++k) {
      eta[k] = CounterGaussian(seed, {kStreamPoseMeasurements, static_cast<uint64_t>(f), static_cast<uint64_t>(k)});
      nu[k] = CounterGaussian(seed, {kStreamPoseMeasurements, static_cast<uint64_t>(f), static_cast<uint64_t>(3 + k)});
    }
    PoseMeasurement m;
    m.id = d.frames[f].id;
    m.joints = d.frames[f].joints;
    m.device_from_tool = DisturbPose(exact, p.sigma_position, p.sigma_angle, eta, nu);
    m.sigma_position = p.sigma_position;
    m.sigma_angle = p.sigma_angle;
    set.measurements.push_back(m);
  }
  return set;
}

std::vector<std::string> OldDatasetFiles(const std::string& dir) {
  std::vector<std::string> files = {kManifestName, kDetectionsName, kPosesName};
  const std::string manifest = (fs::path(dir) / kManifestName).string();
  std::error_code ec;
  if (!fs::is_regular_file(manifest, ec)) return files;
  try {
    const io::YamlNode root = io::YamlNode::LoadFile(manifest);
    if (const auto frames = root.Optional("frames"); frames && frames->IsSequence())
      for (const io::YamlNode& f : frames->Sequence())
        if (const auto images = f.Optional("images"); images && images->IsMap())
          for (const auto& [camera, image] : images->Map())
            if (image.IsScalar()) files.push_back(image.String());
  } catch (const io::InputError&) {
  } catch (const io::IoError&) {
  }
  return files;
}
}  // namespace

SimulationResult Simulate(const SimulationConfig& c, uint64_t seed, const std::string& out_dir, int threads,
                          const ProgressFn& progress) {
  const Head& head = c.head->head;
  const int nc = head.num_cameras(), nj = head.num_joints();
  // Every output path is checked before any work, and the dataset is committed in one step at
  // the end (model/io/atomic_file.h): a failure or a signal leaves nothing new behind.
  std::vector<std::string> inputs = {c.path, c.head_path, c.target_path};
  if (!c.plan_path.empty()) inputs.push_back(c.plan_path);
  const SimulatedTargets targets = AllTargets(c);
  for (size_t i = 1; i < targets.paths.size(); ++i) inputs.push_back(targets.paths[i]);
  io::FolderCommit outputs(out_dir, inputs);  // made now: an unwritable folder fails before the work
  // As-built errors and mounts.
  Eigen::VectorXd errors(head.num_errors());
  if (c.link_errors) {
    errors = *c.link_errors;
  } else {
    for (int k = 0; k < head.num_errors(); ++k)
      errors[k] = c.tolerances[k] * (2 * CounterUniform(seed, {kStreamLinkErrors, static_cast<uint64_t>(k)}) - 1);
  }
  std::vector<Eigen::Isometry3d> mounts(nc);
  for (int cam = 0; cam < nc; ++cam)
    mounts[cam] = !c.mounts.empty() ? c.mounts[cam]
                                    : head.cameras()[cam].link_from_camera *
                                          DrawOffset(seed, kStreamMounts, cam, c.mount_rotation, c.mount_translation);
  // Targets: a static one's pose, a carried one's true mount (nominal, offset), a moving one's
  // feature centre (placed per candidate).
  const int nt = static_cast<int>(targets.targets.size());
  std::vector<Eigen::Isometry3d> link_from_targets(nt, Eigen::Isometry3d::Identity());
  std::vector<Eigen::Vector3d> centres(nt, Eigen::Vector3d::Zero());
  std::vector<int> moving;  // targets moved by hand
  for (int t = 0; t < nt; ++t) {
    const TargetMount& m = c.placements[t];
    if (m.placement == TargetPlacement::kOnLink)
      link_from_targets[t] = m.link_from_target * DrawOffset(seed, kStreamTargetMounts, t, c.target_mount_rotation,
                                                             c.target_mount_translation);
    if (m.placement == TargetPlacement::kFree) moving.push_back(t), centres[t] = TargetCentre(targets.targets[t]);
  }
  const auto base_from_camera = [&](const KinematicsData& data, int cam) {
    return BaseFromLink(data, head.cameras()[cam].link) * mounts[cam];
  };

  // Candidates: joint configurations uniform over the joint ranges and, per moving target, six
  // uniform draws of its pose. Each scored by the tags of `target` every camera sees; written by
  // index, so the thread count changes nothing.
  const auto candidate = [&](int i) {
    Eigen::VectorXd q(nj);
    for (int j = 0; j < nj; ++j) {
      const Joint& joint = head.joints()[j];
      q[j] = joint.lower + (joint.upper - joint.lower) *
                               CounterUniform(seed, {kStreamCandidates, static_cast<uint64_t>(i), static_cast<uint64_t>(j)});
    }
    return q;
  };
  const auto moving_draws = [&](int i, int t, double u[6]) {
    for (int k = 0; k < 6; ++k)
      u[k] = CounterUniform(seed, {kStreamMovingTargets, static_cast<uint64_t>(i), static_cast<uint64_t>(t), static_cast<uint64_t>(k)});
  };
  // Every target's base_from_target in candidate i (joints q, kinematics in data).
  const auto base_from_targets = [&](const KinematicsData& data, int i) {
    std::vector<Eigen::Isometry3d> out(nt);
    for (int t = 0; t < nt; ++t) {
      const TargetMount& m = c.placements[t];
      switch (m.placement) {
        case TargetPlacement::kStatic: out[t] = targets.poses[t]; break;
        case TargetPlacement::kOnLink: out[t] = data.base_from_link[m.link] * link_from_targets[t]; break;
        case TargetPlacement::kFree: {
          double u[6];
          moving_draws(i, t, u);
          out[t] = base_from_camera(data, c.moving->camera) *
                   MovingPose(*c.moving, c.cameras[c.moving->camera], centres[t], u);
          break;
        }
      }
    }
    return out;
  };
  const int num_candidates = c.joints.empty() ? c.candidates : 0;
  std::vector<int> score(num_candidates, 0);
  ParallelFor(num_candidates, threads, 1000, [&](size_t begin, size_t end, int) {
    KinematicsData data(head);
    for (size_t i = begin; i < end; ++i) {
      ForwardKinematics(head, candidate(static_cast<int>(i)), &errors, &data);
      const Eigen::Isometry3d base_from_first = base_from_targets(data, static_cast<int>(i))[0];
      int worst = c.target.num_tags();
      for (int cam = 0; cam < nc; ++cam)
        worst = std::min(worst, CountGoodTags(c, c.cameras[cam], base_from_camera(data, cam).inverse() * base_from_first));
      score[i] = worst;
    }
  });
  std::vector<int> accepted;
  for (int i = 0; i < num_candidates; ++i)
    if (score[i] >= c.min_tags) accepted.push_back(i);
  if (c.joints.empty() && static_cast<int>(accepted.size()) < c.frames) {
    throw std::runtime_error("only " + std::to_string(accepted.size()) + " of " + std::to_string(c.candidates) +
                             (moving.empty() ? " joint configurations" : " candidates (joints and moving-target poses)") +
                             " let every camera see " + std::to_string(c.min_tags) + " tags; " + std::to_string(c.frames) +
                             " are needed (move the target, lower selection.min_tags, or raise selection.candidates)");
  }
  // Farthest-point sampling in joint space scaled by each joint's range, and in the moving
  // targets' draws (each in [0, 1)): the first pick is the candidate that sees the most, then
  // each pick is the candidate farthest from all picked, so the extremes the target allows come
  // first and the rest fill in between.
  const int dims = nj + 6 * static_cast<int>(moving.size());
  std::vector<Eigen::VectorXd> qa;
  Eigen::VectorXd scale(nj);
  for (int j = 0; j < nj; ++j) scale[j] = 1.0 / std::max(1e-12, head.joints()[j].upper - head.joints()[j].lower);
  for (int i : accepted) {
    Eigen::VectorXd v(dims);
    v.head(nj) = candidate(i).cwiseProduct(scale);
    for (size_t m = 0; m < moving.size(); ++m) {
      double u[6];
      moving_draws(i, moving[m], u);
      for (int k = 0; k < 6; ++k) v[nj + 6 * static_cast<int>(m) + k] = u[k];
    }
    qa.push_back(v);
  }
  std::vector<int> picked;
  int first = 0;
  for (size_t a = 0; a < accepted.size(); ++a)
    if (score[accepted[a]] > score[accepted[first]]) first = static_cast<int>(a);
  if (!accepted.empty()) picked.push_back(first);
  std::vector<double> dist(accepted.size(), 1e300);
  while (c.joints.empty() && static_cast<int>(picked.size()) < c.frames) {
    const Eigen::VectorXd& last = qa[picked.back()];
    int best = -1;
    for (size_t a = 0; a < accepted.size(); ++a) {
      dist[a] = std::min(dist[a], (qa[a] - last).squaredNorm());
      if (best < 0 || dist[a] > dist[best]) best = static_cast<int>(a);
    }
    picked.push_back(best);
  }

  io::HeadFile head_copy = *c.head;
  Dataset d(head_copy);
  d.description = c.description;
  d.targets = targets.targets;
  d.image_size.resize(nc);
  d.intrinsics.resize(nc);
  for (int cam = 0; cam < nc; ++cam) {
    d.image_size[cam] = {c.cameras[cam].width, c.cameras[cam].height};
    d.intrinsics[cam] = c.cameras[cam];
  }
  GroundTruth t;
  t.link_errors = errors;
  t.link_from_camera = mounts;
  t.base_from_targets.assign(nt, Eigen::Isometry3d::Identity());
  for (int i = 0; i < nt; ++i)
    if (c.placements[i].placement == TargetPlacement::kStatic) t.base_from_targets[i] = targets.poses[i];
  t.link_from_targets = link_from_targets;
  t.pixel_noise_sigma = c.render.noise_sigma;
  t.encoder_noise_sigma = c.encoder_noise_sigma;
  // poses[f][cam][target]: camera_from_target of every target in every view.
  std::vector<std::vector<std::vector<Eigen::Isometry3d>>> poses(c.frames, std::vector<std::vector<Eigen::Isometry3d>>(nc));
  KinematicsData data(head);
  const std::string ext = c.image_format == "png" ? ".png" : ".jpg";
  for (int f = 0; f < c.frames; ++f) {
    Frame fr;
    char id[32];
    std::snprintf(id, sizeof id, "f%03d", f);
    fr.id = id;
    const int cand = c.joints.empty() ? accepted[picked[f]] : -1;
    const Eigen::VectorXd q = c.joints.empty() ? candidate(cand) : c.joints[f];
    fr.joints = q;
    for (int j = 0; j < nj; ++j)
      if (head.joints()[j].type == JointType::kRevolute)
        fr.joints[j] += c.encoder_noise_sigma * CounterGaussian(seed, {kStreamEncoder, static_cast<uint64_t>(f), static_cast<uint64_t>(j)});
    ForwardKinematics(head, q, &errors, &data);
    const std::vector<Eigen::Isometry3d> base_from_target = base_from_targets(data, cand);
    std::map<int, Eigen::Isometry3d> moved;
    for (int m : moving) moved[m] = base_from_target[m];
    t.moving_poses.push_back(moved);
    std::vector<std::vector<TrueCorner>> corners(nc);
    for (int cam = 0; cam < nc; ++cam) {
      fr.images.push_back("images/" + fr.id + "-" + head.cameras()[cam].name + ext);
      const Eigen::Isometry3d camera_from_base = base_from_camera(data, cam).inverse();
      for (int i = 0; i < nt; ++i) poses[f][cam].push_back(camera_from_base * base_from_target[i]);
      corners[cam] = TrueCorners(targets, c.cameras[cam], poses[f][cam]);
    }
    t.true_joints.push_back(q);
    t.corners.push_back(std::move(corners));
    d.frames.push_back(std::move(fr));
  }
  d.truth = t;

  // Render every image (in parallel; each image depends only on its own key).
  std::vector<BoardTexture> textures;
  for (const Target& target : targets.targets) textures.emplace_back(target, c.render.board_margin_mm);
  std::vector<const BoardTexture*> boards;
  for (const BoardTexture& b : textures) boards.push_back(&b);
  std::vector<std::vector<uchar>> encoded(static_cast<size_t>(c.frames) * nc);
  ParallelFor(
      encoded.size(), threads, 1,
      [&](size_t begin, size_t end, int) {
        for (size_t i = begin; i < end; ++i) {
          const int f = static_cast<int>(i / nc), cam = static_cast<int>(i % nc);
          const cv::Mat img = RenderView(boards, c.cameras[cam], poses[f][cam], c.render,
                                         RenderKey{seed, static_cast<uint64_t>(f), static_cast<uint64_t>(cam)});
          encoded[i] = c.image_format == "png" ? EncodePng(img, 6) : EncodeJpeg(img, c.jpeg_quality);
        }
      },
      progress);

  // Stage images, head and target copies, then the manifest last (committed in that order: a
  // reader never sees a manifest naming images that are not there yet).
  SimulationResult result{std::move(d), c.joints.empty() ? c.candidates : c.frames,
                          c.joints.empty() ? static_cast<int>(accepted.size()) : c.frames, {}};
  Dataset& ds = result.dataset;
  for (size_t i = 0; i < encoded.size(); ++i) {
    const int f = static_cast<int>(i / nc), cam = static_cast<int>(i % nc);
    outputs.Stage(ds.frames[f].images[cam], std::string(encoded[i].begin(), encoded[i].end()));
  }
  outputs.Stage("head.yaml", io::ReadInputFile(c.head_path));
  for (size_t i = 0; i < targets.paths.size(); ++i) outputs.Stage(targets.copies[i], io::ReadInputFile(targets.paths[i]));
  std::ostringstream header;
  header << "# Synthetic capture dataset written by `avs simulate` (docs/dataset-format.md).\n"
         << "# Simulation file: " << fs::path(c.path).filename().string() << ", seed " << seed << ".\n"
         << "# head.yaml and target.yaml are byte-for-byte copies of " << fs::path(c.head_path).filename().string()
         << " and " << fs::path(c.target_path).filename().string() << ".\n";
  if (!c.plan_name.empty())
    header << "# As-built link errors drawn uniformly within plan '" << c.plan_name << "' of "
           << fs::path(c.plan_path).filename().string() << ".\n";
  if (c.poses)
    header << "# poses.yaml: device '" << c.poses->device << "' measuring tool '" << c.poses->tool
           << "' in every frame (pose_measurements of the simulation file; docs/pose-measurements.md).\n";
  if (c.poses) outputs.Stage(kPosesName, FormatPoseMeasurements(SimulatedPoses(c, seed, ds), head, "head.yaml"));
  const std::string manifest = (fs::path(out_dir) / kManifestName).string();
  outputs.Stage(kManifestName, FormatManifest(ds, "head.yaml", targets.copies, header.str()));
  result.written = outputs.Commit(OldDatasetFiles(out_dir));
  ds.manifest_path = manifest;
  ds.dir = out_dir;
  return result;
}

}  // namespace avs::calib
