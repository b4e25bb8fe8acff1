#include "calib/dataset.h"
#include "calib/observation.h"

#include <charconv>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "calib/camera_files.h"
#include "calib/lens.h"
#include "model/kinematics.h"
#include "model/io/yaml_node.h"

namespace avs::calib {
namespace fs = std::filesystem;

std::string Dataset::ImagePath(int frame, int camera) const {
  return (fs::path(dir) / frames[frame].images[camera]).string();
}

namespace {

std::vector<std::string> TargetPaths(const Dataset& d) {
  std::vector<std::string> paths;
  for (const Target& t : d.targets) paths.push_back(t.path);
  return paths;
}

std::string JointList(const Head& h) {
  std::string s;
  for (const Joint& j : h.joints()) s += (s.empty() ? "" : ", ") + j.name;
  return s;
}
std::string CameraList(const Head& h) {
  std::string s;
  for (const Camera& c : h.cameras()) s += (s.empty() ? "" : ", ") + c.name;
  return s;
}

// A map {joint: value} with every head joint exactly once, in file units.
Eigen::VectorXd ReadJoints(const io::YamlNode& n, const Head& head, const io::FileUnits& units,
                           const std::string& frame_id) {
  const std::string where = "frame '" + frame_id + "': ";
  Eigen::VectorXd q = Eigen::VectorXd::Constant(head.num_joints(), std::nan(""));
  for (const auto& [name, value] : n.Map()) {
    const int j = head.FindJoint(name);
    if (j < 0) value.Fail(where + "unknown joint '" + name + "' (the head has: " + JointList(head) + ")");
    q[j] = value.Quantity(units, head.joints()[j].type == JointType::kRevolute);
  }
  for (int j = 0; j < head.num_joints(); ++j)
    if (std::isnan(q[j])) n.Fail(where + "joint '" + head.joints()[j].name + "' is missing");
  return q;
}

}  // namespace

namespace {

// `target: file` (one target, as before) or `targets: [a, b, ...]`; refuses targets a detector
// could confuse, naming both files and the shared id.
template <typename Rel>
void LoadManifestTargets(const io::YamlNode& root, const Rel& rel, Dataset* d) {
  if (root.Has("target") == root.Has("targets"))
    root.Fail("give exactly one of target (a target file) or targets (a list of target files)");
  std::vector<io::YamlNode> nodes;
  if (auto one = root.Optional("target")) nodes.push_back(*one);
  if (auto many = root.Optional("targets")) {
    nodes = many->Sequence();
    if (nodes.empty()) many->Fail("expected at least one target file");
  }
  std::error_code ec;
  for (const io::YamlNode& tn : nodes) {
    const std::string tp = rel(tn);
    if (!fs::exists(tp, ec)) tn.Fail("target file '" + tp + "' does not exist");
    d->targets.push_back(LoadTargetFile(tp));
    for (size_t i = 0; i + 1 < d->targets.size(); ++i) {
      const std::string why = TargetConflict(d->targets[i], d->targets.back());
      if (!why.empty()) tn.Fail(why);
    }
  }
}

// ground_truth.base_from_target (one target) or base_from_targets (one pose per target) when
// every target is static; otherwise ground_truth.targets, one entry per target in order, naming
// it as the head file does and holding what its placement leaves unknown (docs/dataset-format.md).
void ReadTargetPoses(const io::YamlNode& gt, const io::FileUnits& units, const Dataset& d, GroundTruth* t) {
  const int nt = static_cast<int>(d.targets.size());
  if (const std::string why = TargetCountMismatch(d.model(), d.head.path, nt, "the dataset"); !why.empty()) gt.Fail(why);
  const std::vector<TargetMount> placements = DatasetTargetPlacements(d.model(), TargetPaths(d));
  t->base_from_targets.assign(nt, Eigen::Isometry3d::Identity());
  t->link_from_targets.assign(nt, Eigen::Isometry3d::Identity());
  bool all_static = true;
  for (const TargetMount& m : placements) all_static = all_static && m.placement == TargetPlacement::kStatic;
  if (all_static) {
    if (gt.Has("targets")) gt["targets"].Fail("every target is static (the head file places none on a link or moving): give base_from_target(s)");
    if (nt == 1) {
      t->base_from_targets = {io::ReadPose(gt["base_from_target"], units)};
      return;
    }
    const io::YamlNode list = gt["base_from_targets"];
    const std::vector<io::YamlNode> poses = list.Sequence();
    if (static_cast<int>(poses.size()) != nt)
      list.Fail("expected one pose per target (" + std::to_string(nt) + "), got " + std::to_string(poses.size()));
    for (int i = 0; i < nt; ++i) t->base_from_targets[i] = io::ReadPose(poses[i], units);
    return;
  }
  for (const char* key : {"base_from_target", "base_from_targets"})
    if (gt.Has(key))
      gt[key].Fail("the head file places targets on links or moves them: give ground_truth.targets (one entry per target)");
  const io::YamlNode list = gt["targets"];
  const std::vector<io::YamlNode> entries = list.Sequence();
  if (static_cast<int>(entries.size()) != nt)
    list.Fail("expected one entry per target (" + std::to_string(nt) + "), got " + std::to_string(entries.size()));
  for (int i = 0; i < nt; ++i) {
    const io::YamlNode& e = entries[i];
    const TargetMount& m = placements[i];
    e.CheckKeys({"name", "base_from_target", "link_from_target", "moving"});
    const std::string name = e["name"].String();
    if (name != m.name) e["name"].Fail("expected target '" + m.name + "' here (the head file's targets: order), got '" + name + "'");
    switch (m.placement) {
      case TargetPlacement::kStatic: t->base_from_targets[i] = io::ReadPose(e["base_from_target"], units); break;
      case TargetPlacement::kOnLink: t->link_from_targets[i] = io::ReadPose(e["link_from_target"], units); break;
      case TargetPlacement::kFree:
        if (!e["moving"].Bool()) e["moving"].Fail("target '" + name + "' is moved by hand in the head file: expected moving: true");
        break;
    }
  }
}

// ground_truth.frames[i].moving_targets: {name: base_from_target} of every moving target.
std::map<int, Eigen::Isometry3d> ReadMovingPoses(const io::YamlNode& frame, const io::FileUnits& units, const Dataset& d,
                                                 const std::string& id) {
  const std::vector<TargetMount> placements = DatasetTargetPlacements(d.model(), TargetPaths(d));
  std::map<int, Eigen::Isometry3d> out;
  bool any = false;
  for (const TargetMount& m : placements) any = any || m.placement == TargetPlacement::kFree;
  if (!any) {
    if (frame.Has("moving_targets")) frame["moving_targets"].Fail("frame '" + id + "': no target is moved by hand");
    return out;
  }
  const io::YamlNode mt = frame["moving_targets"];
  for (const auto& [name, pose] : mt.Map()) {
    int t = -1;
    for (size_t i = 0; i < placements.size(); ++i)
      if (placements[i].name == name && placements[i].placement == TargetPlacement::kFree) t = static_cast<int>(i);
    if (t < 0) pose.Fail("frame '" + id + "': '" + name + "' is not a target moved by hand (link: moving) of the head file");
    out[t] = io::ReadPose(pose, units);
  }
  for (size_t i = 0; i < placements.size(); ++i)
    if (placements[i].placement == TargetPlacement::kFree && !out.count(static_cast<int>(i)))
      mt.Fail("frame '" + id + "': the pose of moving target '" + placements[i].name + "' is missing");
  return out;
}

}  // namespace

std::vector<TargetMount> DatasetTargetPlacements(const Head& head, const std::vector<std::string>& target_paths) {
  const int nt = static_cast<int>(target_paths.size());
  std::vector<TargetMount> out = DeclaredOrStaticTargets(&head, nt);
  if (!head.targets().empty() || nt < 2) return out;
  std::set<std::string> names;
  for (int t = 0; t < nt; ++t) {
    TargetMount& m = out[t];
    m.name = fs::path(target_paths[t]).stem().string();
    if (m.name.empty() || !names.insert(m.name).second) m.name = "target" + std::to_string(t);
    names.insert(m.name);
  }
  return out;
}

std::string TargetCountMismatch(const Head& head, const std::string& head_path, int num_targets,
                                const std::string& capture) {
  const int declared = static_cast<int>(head.targets().size());
  if (declared == 0 || declared == num_targets) return "";
  return capture + " shows " + std::to_string(num_targets) + " target(s), the head file " + head_path + " declares " +
         std::to_string(declared) + " (its targets: list has one entry per target, in the same order)";
}


Eigen::Isometry3d TrueBaseFromTarget(const Dataset& d, int frame, int target) {
  const GroundTruth& t = *d.truth;
  const TargetMount m = DatasetTargetPlacements(d.model(), TargetPaths(d))[target];
  switch (m.placement) {
    case TargetPlacement::kStatic: return t.base_from_targets[target];
    case TargetPlacement::kFree: return t.moving_poses[frame].at(target);
    case TargetPlacement::kOnLink: break;
  }
  KinematicsData kin(d.model());
  ForwardKinematics(d.model(), t.true_joints[frame], &t.link_errors, &kin);
  return kin.base_from_link[m.link] * t.link_from_targets[target];
}

Dataset LoadDataset(const std::string& path, TrueCornerLoad true_corners) {
  std::string manifest = path;
  std::error_code ec;
  if (fs::is_directory(path, ec)) manifest = (fs::path(path) / kManifestName).string();
  if (!fs::exists(manifest, ec)) throw io::IoError(manifest + ": no such dataset manifest");
  const io::YamlNode root = io::YamlNode::LoadFile(manifest);
  root.CheckKeys({"format", "description", "head", "target", "targets", "units", "cameras", "frames", "ground_truth"});
  const std::string dir = fs::path(manifest).parent_path().empty() ? "." : fs::path(manifest).parent_path().string();
  const std::string format = root["format"].String();
  if (format != kManifestFormat)
    root["format"].Fail("expected '" + std::string(kManifestFormat) + "', got '" + format + "'");
  const io::FileUnits units = io::ReadUnits(root);
  const auto rel = [&](const io::YamlNode& n) {
    const std::string p = n.String();
    if (p.empty()) n.Fail("empty path");
    return (fs::path(dir) / p).string();
  };
  const io::YamlNode hn = root["head"];
  const std::string hp = rel(hn);
  if (!fs::exists(hp, ec)) hn.Fail("head file '" + hp + "' does not exist");
  Dataset d(io::LoadHeadFile(hp));
  d.manifest_path = manifest;
  d.dir = dir;
  if (auto desc = root.Optional("description")) d.description = desc->String();
  LoadManifestTargets(root, rel, &d);
  const Head& head = d.head.head;
  const int nc = head.num_cameras();
  d.image_size.assign(nc, {0, 0});
  d.intrinsics.assign(nc, std::nullopt);
  std::vector<bool> seen(nc, false);
  for (const io::YamlNode& cn : root["cameras"].Sequence()) {
    cn.CheckKeys({"name", "image_size", "intrinsics"});
    const std::string name = cn["name"].String();
    const int c = head.FindCamera(name);
    if (c < 0) cn["name"].Fail("unknown camera '" + name + "' (the head has: " + CameraList(head) + ")");
    if (seen[c]) cn["name"].Fail("camera '" + name + "' is listed twice");
    seen[c] = true;
    const std::vector<io::YamlNode> size = cn["image_size"].Sequence();
    if (size.size() != 2) cn["image_size"].Fail("expected [width, height] in px");
    for (int i = 0; i < 2; ++i) {
      d.image_size[c][i] = size[i].Int(1, 100000);
    }
    if (auto in = cn.Optional("intrinsics")) {
      if (in->IsMap() && in->Has("file")) {
        d.intrinsics[c] = ReadIntrinsicsFile(*in, rel((*in)["file"]), d.image_size[c][0], d.image_size[c][1]);
      } else {
        d.intrinsics[c] = ReadIntrinsics(*in, d.image_size[c][0], d.image_size[c][1]);
      }
    }
  }
  for (int c = 0; c < nc; ++c)
    if (!seen[c]) root["cameras"].Fail("camera '" + head.cameras()[c].name + "' of the head is not listed");

  std::map<std::string, int> frame_index;
  const io::YamlNode frames = root["frames"];
  for (const io::YamlNode& fn : frames.Sequence()) {
    fn.CheckKeys({"id", "joints", "images"});
    Frame f;
    f.id = fn["id"].String();
    if (f.id.empty()) fn["id"].Fail("empty frame id");
    if (frame_index.count(f.id)) fn["id"].Fail("duplicate frame id '" + f.id + "'");
    f.joints = ReadJoints(fn["joints"], head, units, f.id);
    f.images.assign(nc, "");
    for (const auto& [cname, img] : fn["images"].Map()) {
      const int c = head.FindCamera(cname);
      if (c < 0) img.Fail("frame '" + f.id + "': unknown camera '" + cname + "' (the head has: " + CameraList(head) + ")");
      f.images[c] = img.String();
      if (f.images[c].empty()) img.Fail("frame '" + f.id + "': empty image path");
    }
    for (int c = 0; c < nc; ++c)
      if (f.images[c].empty()) fn["images"].Fail("frame '" + f.id + "': no image of camera '" + head.cameras()[c].name + "'");
    frame_index[f.id] = static_cast<int>(d.frames.size());
    d.frames.push_back(std::move(f));
  }
  if (d.frames.empty()) frames.Fail("a dataset needs at least one frame");

  if (auto gt = root.Optional("ground_truth")) {
    gt->CheckKeys({"link_errors", "mounts", "base_from_target", "base_from_targets", "targets", "pixel_noise_sigma",
                   "encoder_noise_sigma", "frames"});
    GroundTruth t;
    t.link_errors = Eigen::VectorXd::Zero(head.num_errors());
    std::vector<bool> have_link(head.num_links(), false);
    for (const auto& [lname, errs] : (*gt)["link_errors"].Map()) {
      const int l = head.FindLink(lname);
      if (l < 0) errs.Fail("unknown link '" + lname + "'");
      have_link[l] = true;
      errs.CheckKeys({"dtheta", "dd", "dr", "dalpha"});
      for (int p = 0; p < 4; ++p)
        t.link_errors[4 * l + p] = errs[DhErrorName(p)].Quantity(units, DhIsAngular(p));
    }
    for (int l = 0; l < head.num_links(); ++l)
      if (!have_link[l]) (*gt)["link_errors"].Fail("link '" + head.links()[l].name + "' is missing");
    t.link_from_camera.resize(nc);
    std::vector<bool> have_mount(nc, false);
    for (const auto& [cname, mn] : (*gt)["mounts"].Map()) {
      const int c = head.FindCamera(cname);
      if (c < 0) mn.Fail("unknown camera '" + cname + "'");
      t.link_from_camera[c] = io::ReadPose(mn, units);
      have_mount[c] = true;
    }
    for (int c = 0; c < nc; ++c)
      if (!have_mount[c]) (*gt)["mounts"].Fail("camera '" + head.cameras()[c].name + "' is missing");
    ReadTargetPoses(*gt, units, d, &t);
    t.pixel_noise_sigma = (*gt)["pixel_noise_sigma"].NonNegative();
    t.encoder_noise_sigma = (*gt)["encoder_noise_sigma"].Angle(units, io::Sign::kNonNegative);
    const io::YamlNode gframes = (*gt)["frames"];
    const std::vector<io::YamlNode> gf = gframes.Sequence();
    if (gf.size() != d.frames.size())
      gframes.Fail("expected one entry per frame (" + std::to_string(d.frames.size()) + "), got " + std::to_string(gf.size()));
    for (size_t i = 0; i < gf.size(); ++i) {
      gf[i].CheckKeys({"id", "true_joints", "moving_targets", "corners"});
      const std::string id = gf[i]["id"].String();
      if (id != d.frames[i].id) gf[i]["id"].Fail("expected frame '" + d.frames[i].id + "' here, got '" + id + "'");
      t.true_joints.push_back(ReadJoints(gf[i]["true_joints"], head, units, id));
      t.moving_poses.push_back(ReadMovingPoses(gf[i], units, d, id));
      if (true_corners == TrueCornerLoad::kSkip) continue;
      std::vector<std::vector<TrueCorner>> per_cam(nc);
      for (const auto& [cname, list] : gf[i]["corners"].Map()) {
        const int c = head.FindCamera(cname);
        if (c < 0) list.Fail("frame '" + id + "': unknown camera '" + cname + "'");
        const bool several = d.targets.size() > 1;
        list.ForEachNumberRow(several ? 5 : 4, several ? "[target, id, corner, u, v]" : "[tag_id, corner, u, v]",
                              [&](const io::NumberRow& row) {
          TrueCorner tc;
          const int k = several ? 1 : 0;
          if (several) tc.target = row.Int(0, 0, static_cast<long>(d.targets.size()) - 1);
          const Target& target = d.targets[tc.target];
          tc.tag_id = row.Int(k, -2147483648L, 2147483647L);
          tc.corner = row.Int(k + 1, -2147483648L, 2147483647L);
          if (!target.HasFeature(tc.tag_id))
            row.Fail("frame '" + id + "': feature " + std::to_string(tc.tag_id) + " is not on " + target.path);
          if (tc.corner < 0 || tc.corner >= target.corners_per_feature())
            row.Fail("frame '" + id + "': corner must be 0 to " + std::to_string(target.corners_per_feature() - 1));
          tc.pixel = Eigen::Vector2d(row.Scaled(k + 2, 1, io::kMaxPixels, "px"), row.Scaled(k + 3, 1, io::kMaxPixels, "px"));
          per_cam[c].push_back(tc);
        });
      }
      t.corners.push_back(std::move(per_cam));
    }
    t.corners_read = true_corners == TrueCornerLoad::kRead;
    d.truth = std::move(t);
  }
  return d;
}

namespace {

void WritePose(std::ostringstream& s, const std::string& indent, const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d r = t.linear();
  s << indent << "rotation: {matrix: [";
  for (int i = 0; i < 3; ++i)
    s << (i ? ", " : "") << "[" << ExactNumber(r(i, 0)) << ", " << ExactNumber(r(i, 1)) << ", " << ExactNumber(r(i, 2)) << "]";
  s << "]}\n" << indent << "translation: [" << ExactNumber(t.translation().x()) << ", "
    << ExactNumber(t.translation().y()) << ", " << ExactNumber(t.translation().z()) << "]\n";
}

void WriteJoints(std::ostringstream& s, const Head& head, const Eigen::VectorXd& q) {
  s << "{";
  for (int j = 0; j < head.num_joints(); ++j) {
    const double v = head.joints()[j].type == JointType::kRevolute ? RadToDeg(q[j]) : q[j];
    s << (j ? ", " : "") << head.joints()[j].name << ": " << ExactNumber(v);
  }
  s << "}";
}


std::string JoinQuoted(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + io::YamlQuote(x);
  return s;
}

}  // namespace

std::string FormatManifest(const Dataset& d, const std::string& head_path, const std::vector<std::string>& target_paths,
                           const std::string& header_comment) {
  const Head& head = d.model();
  std::ostringstream s;
  s << header_comment;
  s << "format: " << kManifestFormat << "\n";
  if (!d.description.empty()) s << "description: " << io::YamlQuote(d.description) << "\n";
  s << "head: " << io::YamlQuote(head_path) << "\n"
    << (target_paths.size() == 1 ? "target: " + io::YamlQuote(target_paths[0]) : "targets: [" + JoinQuoted(target_paths) + "]")
    << "\n"
    << "# Joint readings and ground-truth poses: lengths in mm, angles in deg. Pixels: OpenCV's\n"
       "# convention (pixel centres at integer coordinates).\n"
    << "units: {length: mm, angle: deg}\n"
    << "cameras:\n";
  for (int c = 0; c < head.num_cameras(); ++c) {
    s << "  - name: " << io::YamlQuote(head.cameras()[c].name) << "\n"
      << "    image_size: [" << d.image_size[c][0] << ", " << d.image_size[c][1] << "]\n";
    if (d.intrinsics[c]) {
      const auto p = d.intrinsics[c]->ToArray();
      s << "    intrinsics: {";
      for (int i = 0; i < kIntrinsicsSize; ++i) s << (i ? ", " : "") << IntrinsicsParameterName(i) << ": " << ExactNumber(p[i]);
      s << "}\n";
    }
  }
  s << "frames:\n";
  for (const Frame& f : d.frames) {
    s << "  - id: " << io::YamlQuote(f.id) << "\n    joints: ";
    WriteJoints(s, head, f.joints);
    s << "\n    images: {";
    for (int c = 0; c < head.num_cameras(); ++c) s << (c ? ", " : "") << io::YamlQuote(head.cameras()[c].name) << ": " << io::YamlQuote(f.images[c]);
    s << "}\n";
  }
  if (d.truth) {
    const GroundTruth& t = *d.truth;
    s << "ground_truth:\n  link_errors:" << (head.num_links() == 0 ? " {}   # a head without links\n" : "\n");
    for (int l = 0; l < head.num_links(); ++l) {
      s << "    " << io::YamlQuote(head.links()[l].name) << ": {";
      for (int p = 0; p < 4; ++p) {
        const double v = t.link_errors[4 * l + p];
        s << (p ? ", " : "") << DhErrorName(p) << ": " << ExactNumber(DhIsAngular(p) ? RadToDeg(v) : v);
      }
      s << "}\n";
    }
    s << "  mounts:\n";
    for (int c = 0; c < head.num_cameras(); ++c) {
      s << "    " << io::YamlQuote(head.cameras()[c].name) << ":\n";
      WritePose(s, "      ", t.link_from_camera[c]);
    }
    const std::vector<TargetMount> placements = DatasetTargetPlacements(head, TargetPaths(d));
    bool all_static = true;
    for (const TargetMount& m : placements) all_static = all_static && m.placement == TargetPlacement::kStatic;
    if (all_static && t.base_from_targets.size() == 1) {
      s << "  base_from_target:\n";
      WritePose(s, "    ", t.base_from_targets[0]);
    } else if (all_static) {
      s << "  base_from_targets:   # per target, in the order of targets\n";
      for (const Eigen::Isometry3d& pose : t.base_from_targets) {
        s << "    -\n";
        WritePose(s, "      ", pose);
      }
    } else {
      s << "  targets:   # per target, in the order of targets, placed as the head file's targets: list\n";
      for (size_t i = 0; i < placements.size(); ++i) {
        const TargetMount& m = placements[i];
        s << "    - name: " << io::YamlQuote(m.name) << "\n";
        switch (m.placement) {
          case TargetPlacement::kStatic:
            s << "      base_from_target:\n";
            WritePose(s, "        ", t.base_from_targets[i]);
            break;
          case TargetPlacement::kOnLink:
            s << "      link_from_target:   # the true mount on link '" << head.links()[m.link].name << "'\n";
            WritePose(s, "        ", t.link_from_targets[i]);
            break;
          case TargetPlacement::kFree: s << "      moving: true   # its pose per frame: frames[i].moving_targets\n"; break;
        }
      }
    }
    s << "  pixel_noise_sigma: " << ExactNumber(t.pixel_noise_sigma) << "   # grey levels\n"
      << "  encoder_noise_sigma: " << ExactNumber(RadToDeg(t.encoder_noise_sigma)) << "   # deg\n"
      << "  frames:\n";
    for (size_t i = 0; i < d.frames.size(); ++i) {
      s << "    - id: " << io::YamlQuote(d.frames[i].id) << "\n      true_joints: ";
      WriteJoints(s, head, t.true_joints[i]);
      s << "\n";
      if (i < t.moving_poses.size() && !t.moving_poses[i].empty()) {
        s << "      moving_targets:   # base_from_target of each target moved by hand\n";
        for (const auto& [target, pose] : t.moving_poses[i]) {
          s << "        " << io::YamlQuote(placements[target].name) << ":\n";
          WritePose(s, "          ", pose);
        }
      }
      const bool several = d.targets.size() > 1;
      // A block of rows per camera (io::YamlNode::ForEachNumberRow): 5x faster to load than lists.
      s << (several ? "      corners:   # rows: target id corner u v\n" : "      corners:   # rows: tag_id corner u v\n");
      for (int c = 0; c < head.num_cameras(); ++c) {
        s << "        " << io::YamlQuote(head.cameras()[c].name) << ":" << (t.corners[i][c].empty() ? " []\n" : " |\n");
        for (const TrueCorner& tc : t.corners[i][c])
          s << "          " << (several ? std::to_string(tc.target) + " " : "") << tc.tag_id << " " << tc.corner << " "
            << ExactNumber(tc.pixel.x()) << " " << ExactNumber(tc.pixel.y()) << "\n";
      }
    }
  }
  return s.str();
}

}  // namespace avs::calib
