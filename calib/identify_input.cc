#include "calib/identify_input.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <filesystem>
#include <set>
#include <fstream>
#include <sstream>

#include "calib/lens.h"
#include "calib/target.h"
#include "model/io/input_error.h"
#include "model/io/input_file.h"

namespace avs {

namespace {
std::string ReadText(const std::string& path) { return io::ReadInputFile(path); }

bool IsDataset(const std::string& path) {
  if (std::filesystem::is_directory(path)) return true;
  const io::YamlNode root = io::YamlNode::LoadFile(path);
  return root.Has("format");
}
}  // namespace

std::unique_ptr<IdentificationInput> ObservationsFromDetections(const calib::Dataset& ds,
                                                                const calib::DatasetDetections& det) {
  auto in = std::make_unique<IdentificationInput>(IdentificationInput{ds.head, ReadText(ds.head.path), {}, {}, std::nullopt, std::nullopt});
  in->inputs = {ds.manifest_path, ds.head.path};
  for (const calib::Target& t : ds.targets) in->inputs.push_back(t.path);
  const Head& head = in->head_file.head;
  CaptureData& d = in->data;
  d.head = &head;
  for (int c = 0; c < head.num_cameras(); ++c) {
    if (!ds.intrinsics[c])
      throw io::InputError(ds.manifest_path, 1, "cameras[" + std::to_string(c) + "].intrinsics",
                           "camera '" + head.cameras()[c].name +
                               "' has no intrinsics: the identification needs them (held, or as the start "
                               "of --estimate_intrinsics); calibrate the camera first");
    d.intrinsics.push_back(*ds.intrinsics[c]);
  }
  for (size_t f = 0; f < ds.frames.size(); ++f) {
    d.frame_ids.push_back(ds.frames[f].id);
    d.frame_joints.push_back(ds.frames[f].joints);
    for (int c = 0; c < head.num_cameras(); ++c) {
      in->inputs.push_back(ds.ImagePath(static_cast<int>(f), c));
      const calib::ImageDetections& img = det.images[f][c];
      if (img.status != calib::ImageStatus::kOk) continue;
      // Every kept feature corner of every target (DetectDataset already dropped ids off the targets).
      const auto add = [&](int target, int id, int corner, const Eigen::Vector2d& pixel) {
        const auto point = calib::FeaturePoint(ds.targets[target], id, corner);
        if (!point) return;
        CornerObservation o;
        o.frame = static_cast<int>(f);
        o.camera = c;
        o.target = target;
        o.tag_id = id;
        o.corner = corner;
        o.target_point = *point;
        o.pixel = pixel;
        d.observations.push_back(o);
      };
      for (const calib::TagDetection& tag : img.tags)
        for (int k = 0; k < 4; ++k) add(tag.target, tag.tag_id, k, tag.corners[k]);
      for (const calib::PointDetection& p : img.points) add(p.target, p.id, 0, p.pixel);
    }
  }
  // The targets the observations index (CornerObservation::target is the dataset's target
  // order), placed by the one rule of calib/dataset.h.
  const int nt = static_cast<int>(ds.targets.size());
  if (const std::string why = calib::TargetCountMismatch(head, ds.head.path, nt, "the dataset"); !why.empty())
    throw io::InputError(ds.manifest_path, 1, nt > 1 ? "targets" : "target", why);
  std::vector<std::string> target_paths;
  for (const calib::Target& t : ds.targets) target_paths.push_back(t.path);
  d.targets = calib::DatasetTargetPlacements(head, target_paths);
  in->detection = det.summary;
  in->truth = ds.truth;
  return in;
}

std::unique_ptr<IdentificationInput> LoadCaptureForIdentification(const std::string& path,
                                                                  const calib::DetectOptions& detect,
                                                                  calib::TrueCornerLoad true_corners) {
  if (IsDataset(path)) {
    const calib::Dataset ds = calib::LoadDataset(path, true_corners);
    const calib::DatasetDetections det = calib::DetectDataset(ds, detect);
    return ObservationsFromDetections(ds, det);
  }
  const io::YamlNode root = io::YamlNode::LoadFile(path);
  root.CheckKeys({"head", "units", "cameras", "frames", "observations"});
  std::string head_path = root["head"].String();
  if (!head_path.empty() && head_path[0] != '/') {
    const size_t slash = path.find_last_of('/');
    if (slash != std::string::npos) head_path = path.substr(0, slash + 1) + head_path;
  }
  auto in = std::make_unique<IdentificationInput>(IdentificationInput{io::LoadHeadFile(head_path), "", {}, {path}, std::nullopt, std::nullopt});
  in->head_text = ReadText(head_path);
  in->inputs.push_back(head_path);
  const Head& head = in->head_file.head;
  const io::FileUnits units = io::ReadUnits(root);
  CaptureData& d = in->data;
  d.head = &head;
  d.intrinsics.resize(head.num_cameras());
  std::vector<bool> have(head.num_cameras(), false);
  for (const auto& [name, cn] : root["cameras"].Map()) {
    const int c = head.FindCamera(name);
    if (c < 0) cn.Fail("unknown camera '" + name + "'");
    d.intrinsics[c] = calib::ReadIntrinsicsWithSize(cn);
    have[c] = true;
  }
  for (int c = 0; c < head.num_cameras(); ++c)
    if (!have[c]) root["cameras"].Fail("no intrinsics for camera '" + head.cameras()[c].name + "'");
  for (const io::YamlNode& fn : root["frames"].Sequence()) {
    fn.CheckKeys({"id", "joints"});
    const std::string id = fn["id"].String();
    for (const std::string& earlier : d.frame_ids)
      if (earlier == id) fn["id"].Fail("duplicate frame id '" + io::Excerpt(id) + "'");
    d.frame_ids.push_back(id);
    Eigen::VectorXd q = Eigen::VectorXd::Constant(head.num_joints(), NAN);
    for (const auto& [jn, v] : fn["joints"].Map()) {
      const int j = head.FindJoint(jn);
      if (j < 0) v.Fail("unknown joint '" + jn + "'");
      const bool rev = head.joints()[j].type == JointType::kRevolute;
      q[j] = v.Quantity(units, rev);
    }
    for (int j = 0; j < head.num_joints(); ++j)
      if (std::isnan(q[j])) fn["joints"].Fail("no value for joint '" + head.joints()[j].name + "'");
    d.frame_joints.push_back(q);
  }
  for (const io::YamlNode& on : root["observations"].Sequence()) {
    const std::vector<io::YamlNode> v = on.Sequence();
    if (v.size() != 9) on.Fail("expected [frame, camera, tag, corner, X, Y, Z, u, v]");
    CornerObservation o;
    if (d.num_frames() == 0) root["frames"].Fail("no frames for the observations");
    o.frame = v[0].Int(0, d.num_frames() - 1);
    o.camera = head.FindCamera(v[1].String());
    if (o.camera < 0) v[1].Fail("unknown camera '" + v[1].String() + "'");
    o.tag_id = v[2].Int(0, 2147483647);
    o.corner = v[3].Int(0, 3);
    o.target_point = Eigen::Vector3d(v[4].Length(units), v[5].Length(units), v[6].Length(units));
    o.pixel = Eigen::Vector2d(v[7].Scaled(1, io::kMaxPixels, "px"), v[8].Scaled(1, io::kMaxPixels, "px"));
    d.observations.push_back(o);
  }
  return in;
}

CaptureData SelectFrames(const CaptureData& data, const std::vector<int>& frames) {
  CaptureData out;
  out.head = data.head;
  out.intrinsics = data.intrinsics;
  out.targets = data.targets;  // observations keep their target index
  std::vector<int> index(data.num_frames(), -1);
  for (int f : frames) {
    if (f < 0 || f >= data.num_frames()) throw std::out_of_range("SelectFrames: frame index out of range");
    if (index[f] >= 0) throw std::invalid_argument("SelectFrames: frame " + data.FrameName(f) + " selected twice");
    index[f] = out.num_frames();
    out.frame_joints.push_back(data.frame_joints[f]);
    out.frame_ids.push_back(data.FrameName(f));
  }
  for (const CornerObservation& o : data.observations) {
    if (index[o.frame] < 0) continue;
    out.observations.push_back(o);
    out.observations.back().frame = index[o.frame];
  }
  // Keep frame order in the observation list (the identification does not need it; reports do).
  std::stable_sort(out.observations.begin(), out.observations.end(),
                   [](const CornerObservation& a, const CornerObservation& b) { return a.frame < b.frame; });
  return out;
}

std::string FormatObservationsFile(const CaptureData& d, const std::string& head_path) {
  // Names through io::YamlQuote (any name reads back), numbers with 17 significant digits.
  const Head& head = *d.head;
  std::ostringstream s;
  s.precision(17);
  s << "head: " << io::YamlQuote(head_path) << "\nunits: {length: mm, angle: rad}\ncameras:\n";
  for (int c = 0; c < head.num_cameras(); ++c) {
    const CameraIntrinsics& k = d.intrinsics[c];
    s << "  " << io::YamlQuote(head.cameras()[c].name) << ": {width: " << k.width << ", height: " << k.height
      << ", fx: " << k.fx << ", fy: " << k.fy << ", cx: " << k.cx << ", cy: " << k.cy << ", k1: " << k.k1
      << ", k2: " << k.k2 << ", p1: " << k.p1 << ", p2: " << k.p2 << ", k3: " << k.k3 << "}\n";
  }
  s << "frames:\n";
  for (int f = 0; f < d.num_frames(); ++f) {
    s << "  - {id: " << io::YamlQuote(d.FrameName(f)) << ", joints: {";
    for (int j = 0; j < head.num_joints(); ++j)
      s << (j ? ", " : "") << io::YamlQuote(head.joints()[j].name) << ": " << d.frame_joints[f][j];
    s << "}}\n";
  }
  s << "observations:\n";
  for (const CornerObservation& o : d.observations) {
    s << "  - [" << o.frame << ", " << io::YamlQuote(head.cameras()[o.camera].name) << ", " << o.tag_id << ", "
      << o.corner << ", " << o.target_point.x() << ", " << o.target_point.y() << ", " << o.target_point.z() << ", "
      << o.pixel.x() << ", " << o.pixel.y() << "]\n";
  }
  return s.str();
}

}  // namespace avs
