// The shipped datasets of the issue-13 arrangements (datasets/camera-sim, stereo-rig-sim,
// eye-to-hand-sim, eye-to-hand-poses-sim) run through `avs calibrate` / `avs identify` (with
// --poses) as a user runs them: every quantity the run reports as measured lies within 3σ of the
// dataset's ground truth, read from its manifest (LoadDataset), never from the code under test.
// And the as-built file records every target's identified pose, read back by the head-file
// loader and `avs check`.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "calib/dataset.h"
#include "calib/lens.h"
#include "model/io/head_file.h"
#include "model/io/head_writer.h"
#include "model/io/input_error.h"
#include "model/io/yaml_node.h"
#include "model/units.h"
#include "temp_dir.h"

namespace avs::calib {
namespace {
namespace fs = std::filesystem;

// A copy of a shipped dataset in a fresh folder (avs detect writes its cache beside the images).
std::string CopyShipped(const std::string& name) {
  const std::string dir = avs::testing::UniqueTempDir(name);
  fs::copy(std::string(AVS_SOURCE_DIR) + "/datasets/" + name, dir, fs::copy_options::recursive);
  fs::remove(dir + "/detections.yaml");
  return dir;
}

std::string RunAvs(const std::string& args, const std::string& log) {
  const std::string cmd = std::string(AVS_BINARY) + " " + args + " > " + log + " 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream in(log);
  std::stringstream s;
  s << in.rdbuf();
  EXPECT_EQ(rc, 0) << cmd << "\n" << s.str();
  return s.str();
}

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// δ = (t; ω) with D(δ) = [R(ω) | t] = pose (calib/identify_cost.h PoseFromBlock's inverse).
Eigen::Matrix<double, 6, 1> BlockOf(const Eigen::Isometry3d& pose) {
  const Eigen::AngleAxisd aa(pose.linear());
  Eigen::Matrix<double, 6, 1> d;
  d.head<3>() = pose.translation();
  d.tail<3>() = aa.angle() * aa.axis();
  return d;
}

// Every measured parameter of a report with a true value in `truth` (label → internal units):
// |value − truth| < 3σ. Returns how many were compared; fills the normalised errors.
int ExpectWithin3Sigma(const nlohmann::json& report, const std::map<std::string, double>& truth, std::vector<double>* z) {
  int n = 0;
  for (const auto& p : report["parameters"]) {
    if (!p["measured"].get<bool>()) continue;
    const std::string name = p["name"];
    const auto it = truth.find(name);
    if (it == truth.end()) continue;
    const double v = p["value"], s = p["sigma"];
    const double e = (v - it->second) / s;
    z->push_back(e);
    EXPECT_LT(std::abs(e), 3) << name << ": " << v << " truth " << it->second << " sigma " << s;
    ++n;
  }
  for (const auto& c : report["combinations"]) {
    double t = 0;
    bool known = true;
    for (const auto& term : c["terms"]) {
      const auto it = truth.find(term["parameter"].get<std::string>());
      if (it == truth.end()) known = false;
      else t += term["coefficient"].get<double>() * it->second;
    }
    if (!known) continue;
    const double e = (c["value"].get<double>() - t) / c["sigma"].get<double>();
    z->push_back(e);
    EXPECT_LT(std::abs(e), 3) << c["description"] << ": truth " << t;
    ++n;
  }
  return n;
}

void AddIntrinsics(const Dataset& d, std::map<std::string, double>* truth) {
  for (int c = 0; c < d.model().num_cameras(); ++c) {
    const auto k = d.intrinsics[c]->ToArray();  // the intrinsics the images were rendered with
    for (int i = 0; i < kIntrinsicsSize; ++i)
      (*truth)["intrinsics[" + d.model().cameras()[c].name + "]." + IntrinsicsParameterName(i)] = k[i];
  }
}

constexpr const char* kAxes[6] = {"tx", "ty", "tz", "rx", "ry", "rz"};  // a pose block's labels

void AddPoseBlock(const std::string& block, const Eigen::Matrix<double, 6, 1>& d, std::map<std::string, double>* truth) {
  for (int i = 0; i < 6; ++i) (*truth)[block + "." + kAxes[i]] = d[i];
}

void Summarise(const std::string& name, const std::vector<double>& z) {
  double sq = 0;
  for (double e : z) sq += e * e;
  std::printf("%s: %zu measured values against the ground truth, normalised-error RMS %.2f\n", name.c_str(), z.size(),
              z.empty() ? 0.0 : std::sqrt(sq / z.size()));
}

// The truth of the eye-to-hand datasets' parameters: every link error and the static camera's
// pose, as its correction of the nominal mount (the start), right-multiplied.
std::map<std::string, double> EyeToHandTruth(const Dataset& d) {
  const Head& h = d.model();
  std::map<std::string, double> truth;
  for (int k = 0; k < h.num_errors(); ++k) truth[h.ErrorLabel(k)] = d.truth->link_errors[k];
  AddPoseBlock("mount[cam]", BlockOf(h.cameras()[0].link_from_camera.inverse() * d.truth->link_from_camera[0]), &truth);
  return truth;
}

// `avs calibrate` (or identify) on a copy of datasets/<name>: the copy's folder, its dataset (the
// truth) and the JSON report.
struct ShippedRun {
  std::string dir;
  Dataset dataset;
  nlohmann::json report;
};
ShippedRun RunShipped(const std::string& name, const std::string& command, const std::string& out) {
  const std::string dir = CopyShipped(name);
  ShippedRun run{dir, LoadDataset(dir), {}};
  EXPECT_TRUE(run.dataset.truth);
  RunAvs(command + " --dataset=" + dir + " --out=" + dir + "/" + out + " --json=" + dir + "/report.json --progress=never",
         dir + "/log.txt");
  run.report = ReadJson(dir + "/report.json");
  EXPECT_TRUE(run.report["converged"].get<bool>());
  return run;
}

// One camera, a chessboard moved by hand: every intrinsic within 3σ of the rendered ones.
TEST(ShippedArrangements, CameraSimCalibrateWithin3SigmaOfTheTruth) {
  const ShippedRun run = RunShipped("camera-sim", "calibrate", "cal.yaml");
  ASSERT_EQ(run.dataset.truth->moving_poses.size(), run.dataset.frames.size());
  std::map<std::string, double> truth;
  AddIntrinsics(run.dataset, &truth);
  std::vector<double> z;
  EXPECT_EQ(ExpectWithin3Sigma(run.report, truth, &z), 9);
  Summarise("camera-sim", z);
  fs::remove_all(run.dir);
}

// Two cameras on the base: intrinsics of both and right_from_left within 3σ.
TEST(ShippedArrangements, StereoRigSimCalibrateWithin3SigmaOfTheTruth) {
  const ShippedRun run = RunShipped("stereo-rig-sim", "calibrate", "cal.yaml");
  const Dataset& d = run.dataset;
  std::map<std::string, double> truth;
  AddIntrinsics(d, &truth);
  // The left camera is held at its nominal pose (the reference); the right mount's correction
  // is then D = N_r⁻¹ · N_l · (T_l⁻¹ · T_r), T the true poses of the ground truth.
  const Head& h = d.model();
  const Eigen::Isometry3d rel = d.truth->link_from_camera[0].inverse() * d.truth->link_from_camera[1];
  const Eigen::Matrix<double, 6, 1> m =
      BlockOf(h.cameras()[1].link_from_camera.inverse() * h.cameras()[0].link_from_camera * rel);
  AddPoseBlock("mount[right]", m, &truth);
  std::vector<double> z;
  EXPECT_EQ(ExpectWithin3Sigma(run.report, truth, &z), 24);
  Summarise("stereo-rig-sim", z);
  fs::remove_all(run.dir);
}

// A positioner carrying the board before a static camera: every estimable link error (single or
// combination) within 3σ; the report names what the static camera's pose absorbs; the as-built
// file records the board's identified mount on 'tilt' and reads back (loader, avs check).
TEST(ShippedArrangements, EyeToHandSimIdentifyWithin3SigmaAndTheCameraPoseAbsorbsThePan) {
  const ShippedRun run = RunShipped("eye-to-hand-sim", "identify", "as-built.yaml");
  const std::string& dir = run.dir;
  const Dataset& d = run.dataset;
  const nlohmann::json& r = run.report;
  const Head& h = d.model();
  const std::map<std::string, double> truth = EyeToHandTruth(d);
  std::vector<double> z;
  EXPECT_GE(ExpectWithin3Sigma(r, truth, &z), 2);
  Summarise("eye-to-hand-sim", z);
  bool camera = false;
  for (const auto& a : r["absorbed"]) {
    const std::string s = a;
    if (s.find("static camera 'cam'") != std::string::npos && s.find("dtheta[pan]") != std::string::npos &&
        s.find("dd[pan]") != std::string::npos)
      camera = true;
  }
  EXPECT_TRUE(camera) << r["absorbed"].dump();

  // The as-built file: the board's mount on 'tilt' as identified, with the σ the report gives.
  const io::HeadFile ab = io::LoadHeadFile(dir + "/as-built.yaml");
  ASSERT_TRUE(ab.as_built);
  ASSERT_EQ(ab.as_built->targets.size(), 1u);
  const io::AsBuiltTargetPose& t = ab.as_built->targets[0];
  EXPECT_EQ(t.name, "board");
  EXPECT_EQ(t.link, h.FindLink("tilt"));
  // Near the true mount (the mount absorbs the tilt link's errors: within a few mm and 1 deg).
  const Eigen::Isometry3d err = t.pose.inverse() * d.truth->link_from_targets[0];
  EXPECT_LT(err.translation().norm(), 5);
  EXPECT_LT(Eigen::AngleAxisd(err.linear()).angle(), DegToRad(1));
  for (const auto& p : r["parameters"]) {
    const std::string name = p["name"];
    if (name.rfind("target[board].", 0) != 0) continue;
    const int i = static_cast<int>(std::find(kAxes, kAxes + 6, name.substr(name.size() - 2)) - kAxes);
    ASSERT_LT(i, 6) << name;
    if (p["measured"].get<bool>()) EXPECT_NEAR(t.sigma[i], p["sigma"].get<double>(), 1e-9 * p["sigma"].get<double>()) << name;
    else EXPECT_TRUE(std::isnan(t.sigma[i])) << name;
  }
  // avs check reads the file (the targets block included) and judges it against the plan.
  const std::string out = RunAvs("check --as_built=" + dir + "/as-built.yaml --plans=" + std::string(AVS_SOURCE_DIR) +
                                  "/datasets/plans/eye-to-hand-positioner.yaml --plan=build",
                              dir + "/check.txt");
  EXPECT_NE(out.find("against plan 'build'"), std::string::npos) << out;
  fs::remove_all(dir);
}

// Corners and pose measurements in one problem, end to end through the command line:
// datasets/eye-to-hand-poses-sim (the eye-to-hand-sim capture plus a tracker measuring a known probe
// on the tilt link, both written by avs simulate) through `avs detect` and `avs identify --poses`.
// Every estimable link error (alone or in a combination) within 3σ of the manifest's truth; the
// tilt link's four errors, which the board's mount absorbs in the images, are measured; the
// pan's dθ and dd stay absorbed (by the camera's and the tracker's poses); the report shows the
// pose residuals, and the frames' corners and poses share their frames.
TEST(ShippedArrangements, EyeToHandPosesSimCornersAndPosesWithin3Sigma) {
  const std::string dir = CopyShipped("eye-to-hand-poses-sim");
  const Dataset d = LoadDataset(dir);
  ASSERT_TRUE(d.truth);
  const std::string detect = RunAvs("detect --dataset=" + dir + " --progress=never", dir + "/detect.txt");
  EXPECT_TRUE(fs::exists(dir + "/detections.yaml")) << detect;
  const std::string log = RunAvs("identify --dataset=" + dir + " --poses=" + dir + "/poses.yaml --out=" + dir +
                                     "/as-built.yaml --json=" + dir + "/report.json --progress=never",
                                 dir + "/identify.txt");
  const nlohmann::json r = ReadJson(dir + "/report.json");
  EXPECT_TRUE(r["converged"].get<bool>());
  EXPECT_GT(r["corners"].get<int>(), 1000);
  ASSERT_TRUE(r.contains("pose_measurements")) << log;
  EXPECT_EQ(r["pose_measurements"]["count"].get<int>(), static_cast<int>(d.frames.size()));
  // Every measurement belongs to a frame with images (same ids): no frame of its own.
  EXPECT_EQ(r["frames"].get<int>(), static_cast<int>(d.frames.size()));
  EXPECT_NE(log.find("(" + std::to_string(d.frames.size()) + " frames: 0 with images only)"), std::string::npos) << log;
  EXPECT_NE(log.find("pose measurements, RMS per axis of the error in the measured tool frame"), std::string::npos) << log;
  EXPECT_NE(log.find("device tracker"), std::string::npos) << log;
  const auto& pd = r["pose_measurements"]["per_device"][0];
  EXPECT_EQ(pd["device"], "tracker");
  // After the solve the errors are the noise the simulation put in (0.02 mm, 0.005 deg per axis).
  EXPECT_LT(pd["position_rms_after_mm"].get<double>(), 2 * 0.02);
  EXPECT_LT(pd["angle_rms_after_rad"].get<double>(), 2 * DegToRad(0.005));

  std::vector<double> z;
  EXPECT_GE(ExpectWithin3Sigma(r, EyeToHandTruth(d), &z), 6);
  Summarise("eye-to-hand-poses-sim", z);
  std::map<std::string, bool> measured;
  for (const auto& p : r["parameters"]) measured[p["name"]] = p["measured"].get<bool>();
  for (const char* e : {"dtheta[tilt]", "dd[tilt]", "dr[tilt]", "dalpha[tilt]", "dr[pan]", "dalpha[pan]"})
    EXPECT_TRUE(measured[e]) << e << " not measured:\n" << log;
  for (const char* e : {"dtheta[pan]", "dd[pan]"}) EXPECT_FALSE(measured[e]) << e;
  bool camera = false, tracker = false;
  for (const auto& a : r["absorbed"]) {
    const std::string s = a;
    camera = camera || s.find("static camera 'cam'") != std::string::npos;
    tracker = tracker || s.find("device 'tracker'") != std::string::npos;
  }
  EXPECT_TRUE(camera && tracker) << r["absorbed"].dump();
  fs::remove_all(dir);
}

// Bad input in a mixed capture: a chessboard not fully visible (frame f000's image shifted so
// that part of the board leaves it) is a listed skip of `avs detect` (image, frame, camera,
// reason), never a partial grid; `avs identify --poses` then uses that frame's pose measurement
// alone, names it among the frames without corners, and still measures the tilt link.
TEST(ShippedArrangements, EyeToHandPosesSimABoardNotFullyVisibleIsAListedSkip) {
  const std::string dir = CopyShipped("eye-to-hand-poses-sim");
  const std::string image = dir + "/images/f000-cam.png";
  const cv::Mat in = cv::imread(image, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(in.empty());
  cv::Mat out;
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 300, 0, 1, 0);
  cv::warpAffine(in, out, shift, in.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(90));
  ASSERT_TRUE(cv::imwrite(image, out));
  const std::string detect = RunAvs("detect --dataset=" + dir + " --progress=never", dir + "/detect.txt");
  EXPECT_NE(detect.find("skipped chessboard"), std::string::npos) << detect;
  EXPECT_NE(detect.find("in frame 'f000', camera 'cam'"), std::string::npos) << detect;
  EXPECT_NE(detect.find("every inner corner must be visible"), std::string::npos) << detect;
  const std::string log = RunAvs("identify --dataset=" + dir + " --poses=" + dir + "/poses.yaml --out=" + dir +
                                     "/as-built.yaml --json=" + dir + "/report.json --progress=never",
                                 dir + "/identify.txt");
  EXPECT_NE(log.find("1 frame(s) without corners (pose measurements only, or no tag seen): f000"), std::string::npos) << log;
  const nlohmann::json r = ReadJson(dir + "/report.json");
  EXPECT_TRUE(r["converged"].get<bool>());
  EXPECT_EQ(r["pose_measurements"]["count"].get<int>(), 20);
  for (const auto& p : r["parameters"])
    if (p["name"] == "dr[tilt]") {
      EXPECT_TRUE(p["measured"].get<bool>()) << log;
    }
  fs::remove_all(dir);
}

// The ground truth of the new arrangements: a mistake names the manifest's line and field.
TEST(ShippedArrangements, GroundTruthMistakesNameTheField) {
  const auto expect = [](const std::string& name, const std::string& from, const std::string& to, const std::string& field,
                         const std::string& what) {
    const std::string dir = avs::testing::UniqueTempDir("gt-bad");
    for (const char* f : {"manifest.yaml", "head.yaml", "target.yaml"})
      fs::copy(std::string(AVS_SOURCE_DIR) + "/datasets/" + name + "/" + f, dir + "/" + f);
    std::ifstream in(dir + "/manifest.yaml");
    std::stringstream s;
    s << in.rdbuf();
    std::string text = s.str();
    const size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    std::ofstream(dir + "/manifest.yaml") << text;
    try {
      LoadDataset(dir);
      ADD_FAILURE() << "no error for " << to;
    } catch (const io::InputError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("manifest.yaml:"), std::string::npos) << e.what();
    }
    fs::remove_all(dir);
  };
  expect("eye-to-hand-sim", "    - name: \"board\"\n      link_from_target:", "    - name: \"plate\"\n      link_from_target:",
         "ground_truth.targets[0].name", "expected target 'board'");
  expect("eye-to-hand-sim", "      link_from_target:", "      base_from_target:", "ground_truth.targets[0].link_from_target",
         "");
  expect("camera-sim", "      moving_targets:", "      moving_targetz:", "ground_truth.frames[0].moving_targetz",
         "unknown field");
  expect("camera-sim", "  targets:   #", "  base_from_target: {rotation: {rpy: [0, 0, 0]}, translation: [0, 0, 0]}\n  targets:   #",
         "ground_truth.base_from_target", "give ground_truth.targets");
}

// The as_built targets block round-trips through the writer and the loader, in the file's units
// (inches and degrees: one conversion each way), σ left out where not determined.
TEST(ShippedArrangements, AsBuiltTargetsRoundTrip) {
  const std::string path = std::string(AVS_SOURCE_DIR) + "/datasets/heads/eye-to-hand-positioner.yaml";
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::string inches = text.str();
  const std::string from = "units: {length: mm, angle: deg}";
  inches.replace(inches.find(from), from.size(), "units: {length: in, angle: deg}");
  const io::HeadFile hf = io::ParseHeadFile(io::YamlNode::LoadString(inches, "inches.yaml"));
  io::AsBuiltBlock b;
  b.link_errors = Eigen::VectorXd::Zero(hf.head.num_errors());
  b.link_error_sigma = Eigen::VectorXd::Constant(hf.head.num_errors(), std::nan(""));
  b.determined.assign(hf.head.num_errors(), false);
  b.weak.assign(hf.head.num_errors(), "");
  io::AsBuiltTargetPose carried, wall;
  carried.name = "board";
  carried.link = hf.head.FindLink("tilt");
  carried.pose.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  carried.pose.translation() = Eigen::Vector3d(107.25, 87.5, -123.125);
  carried.sigma << 0.01, 0.02, std::nan(""), 1e-4, 2e-4, 3e-4;
  wall.name = "wall";
  wall.pose.translation() = Eigen::Vector3d(2000, -10, 5);
  b.targets = {carried, wall};
  const std::string written = io::FormatAsBuiltHeadFile(inches, hf.head, hf.units, b);
  const io::HeadFile back = io::ParseHeadFile(io::YamlNode::LoadString(written, "written.yaml"));
  ASSERT_TRUE(back.as_built);
  ASSERT_EQ(back.as_built->targets.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    const io::AsBuiltTargetPose& r = back.as_built->targets[i];
    EXPECT_EQ(r.name, b.targets[i].name);
    EXPECT_EQ(r.link, b.targets[i].link);
    EXPECT_LT((r.pose.matrix() - b.targets[i].pose.matrix()).norm(), 1e-9);
    for (int k = 0; k < 6; ++k) {
      if (std::isnan(b.targets[i].sigma[k])) EXPECT_TRUE(std::isnan(r.sigma[k])) << i << " " << k;
      else EXPECT_NEAR(r.sigma[k], b.targets[i].sigma[k], 1e-12 * b.targets[i].sigma[k]) << i << " " << k;
    }
  }
  // A target on a link that does not exist: the line and the field.
  std::string bad = written;
  const std::string link = "link: \"tilt\"";
  ASSERT_NE(bad.find(link), std::string::npos) << written;
  bad.replace(bad.find(link), link.size(), "link: \"roll\"");
  try {
    io::ParseHeadFile(io::YamlNode::LoadString(bad, "bad.yaml"));
    FAIL() << "no error for an unknown link";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown link 'roll'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.yaml:"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace avs::calib
