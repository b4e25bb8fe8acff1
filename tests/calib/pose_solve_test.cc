// Pose measurements in the identification (issue 13): the eye-to-hand case with a static
// tracker measuring a tool on the last link of a simulated two-axis positioner, noise of the
// stated σ, identified by the ONE problem of calib/identify.h (BuildIdentifyProblem with the
// pose set: link errors, the tracker's pose and the tool's mount as layout blocks, per-frame
// joint offsets with their encoder prior, eliminated per frame; the same covariance,
// estimability and absorption analysis as corners get).
//
// What is estimable is derived by hand, independently of the code: on a two-axis positioner,
// whatever sits before the first joint's rotation (dθ, dd of the first link: a rotation about and
// a shift along its axis, which commute with the joint) is taken up by the tracker's pose, and
// whatever sits after the second joint's rotation (all four errors of the last link) by the tool
// mount. What remains is dr and dα of the first link: the distance and the angle between the two
// axes. The test checks that the identification measures exactly those two, that the absorption
// lines name the tracker for the first and the tool for the second group, and that the two land
// within 3σ of the truth over 20 seeds with a normalised-error RMS near 1.
#include <gtest/gtest.h>

#include <regex>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "calib/identify.h"
#include "calib/pose_cost.h"
#include "calib/pose_measurements.h"
#include "model/io/atomic_file.h"
#include "model/io/head_file.h"
#include "model/io/input_file.h"
#include "model/io/parse_number.h"
#include "model/io/yaml_node.h"
#include "model/units.h"
#include "calib/identify_report.h"
#include "pose_simulation.h"
#include "random_capture.h"
#include "random_head.h"
#include "temp_dir.h"

namespace avs {
namespace {

// The identification of pose measurements alone: a capture of the head with no corners, the
// frames those of the measurements. `data` is kept (the result's problem refers to it).
IdentificationResult IdentifyPoses(const Head& head, const PoseMeasurementSet& set, const IdentifyOptions& options,
                                   CaptureData* data) {
  data->head = &head;
  data->intrinsics.assign(head.num_cameras(), CameraIntrinsics{});
  AddPoseFrames(set, data);
  return IdentifyFromProblem(BuildIdentifyProblem(*data, options, set), options);
}

Eigen::Isometry3d Tracker() {
  Eigen::Isometry3d tracker = Eigen::Isometry3d::Identity();  // 2.5 m ahead, looking back at the tool
  tracker.linear() = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                     Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  tracker.translation() = Eigen::Vector3d(2500, 200, 400);
  return tracker;
}

Eigen::Isometry3d NominalTool() {
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(20, 30, 60);
  return tool;
}

TEST(PoseSolve, EyeToHandPositionerWithTrackerRecoversTheEstimableErrors) {
  const Head head = testing::TwoAxisPositioner();
  const Eigen::Isometry3d tracker = Tracker(), tool = NominalTool();
  const int az = head.FindLink("az"), el = head.FindLink("el");
  const int dr_az = 4 * az + kR, dalpha_az = 4 * az + kAlpha;
  double sum_sq = 0;
  int count = 0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    testing::PoseSimulationOptions o;
    o.seed = seed;
    const testing::PoseSimulation sim = testing::SimulatePoses(head, el, tracker, tool, o);
    CaptureData data;
    const IdentificationResult r = IdentifyPoses(head, sim.set, IdentifyOptions{}, &data);
    ASSERT_TRUE(r.converged) << r.message;
    EXPECT_EQ(r.num_corners, 0);
    EXPECT_EQ(r.num_poses, 30);
    EXPECT_TRUE(r.noise.trusted) << r.noise.note;
    // The layout names the pose blocks; the camera and the target are not in the problem.
    EXPECT_EQ(r.layout.labels[r.layout.PoseBlockOffset(0)], "device[tracker].tx");
    EXPECT_EQ(r.layout.labels[r.layout.PoseBlockOffset(1) + 5], "tool[nest].rz");
    EXPECT_FALSE(r.reference.empty());
    // Measured: exactly dr[az] and dα[az] of the link errors.
    for (int i = 0; i < head.num_errors(); ++i)
      EXPECT_EQ(r.measured[i], i == dr_az || i == dalpha_az) << head.ErrorLabel(i);
    // The absorption lines: the tracker's pose takes dθ, dd of az; the tool's mount the four of el.
    std::string device_line, tool_line;
    for (const std::string& line : r.absorbed) {
      if (line.find("(device[tracker])") != std::string::npos) device_line = line;
      if (line.find("(tool[nest])") != std::string::npos) tool_line = line;
    }
    EXPECT_NE(device_line.find("dtheta[az]"), std::string::npos) << device_line;
    EXPECT_NE(device_line.find("dd[az]"), std::string::npos) << device_line;
    EXPECT_EQ(device_line.find("[el]"), std::string::npos) << device_line;
    for (const char* e : {"dtheta[el]", "dd[el]", "dr[el]", "dalpha[el]"})
      EXPECT_NE(tool_line.find(e), std::string::npos) << tool_line;
    EXPECT_EQ(tool_line.find("[az]"), std::string::npos) << tool_line;
    if (seed == 1)
      for (const std::string& line : r.absorbed) std::printf("absorbed: %s\n", line.c_str());
    for (int i : {dr_az, dalpha_az}) {
      const double z = (r.estimate[i] - sim.link_errors[i]) / r.sigma[i];
      EXPECT_LT(std::abs(z), 3.0) << head.ErrorLabel(i) << ": " << r.estimate[i] << " vs " << sim.link_errors[i]
                                  << " σ " << r.sigma[i];
      sum_sq += z * z;
      ++count;
    }
    // The errors after the solve are at the level of the stated σ (per axis).
    ASSERT_EQ(r.pose_rms.size(), 1u);
    EXPECT_GT(r.pose_rms[0].position_after, 0.5 * o.sigma_position);
    EXPECT_LT(r.pose_rms[0].position_after, 1.5 * o.sigma_position);
    EXPECT_LT(r.pose_rms[0].angle_after, 1.5 * o.sigma_angle);
    if (seed == 1)
      std::printf("seed 1: dr[az] %.4f mm (truth %.4f, σ %.4f); dalpha[az] %.6f rad (truth %.6f, σ %.6f); %s\n",
                  r.estimate[dr_az], sim.link_errors[dr_az], r.sigma[dr_az], r.estimate[dalpha_az],
                  sim.link_errors[dalpha_az], r.sigma[dalpha_az], r.message.c_str());
  }
  const double rms = std::sqrt(sum_sq / count);
  std::printf("normalised-error RMS of the estimable link errors over 20 seeds: %.3f\n", rms);
  EXPECT_GT(rms, 0.8);
  EXPECT_LT(rms, 1.25);
}

// The shipped example (datasets/positioner-poses): its poses identify dr[az] and dα[az] within 3σ
// of the truth the simulation recorded beside them.
TEST(PoseSolve, ShippedPositionerExample) {
  const io::HeadFile head = io::LoadHeadFile("datasets/positioner-poses/head.yaml");
  const PoseMeasurementSet set = LoadPoseMeasurements("datasets/positioner-poses/poses.yaml", head.head);
  EXPECT_EQ(set.head_path, "datasets/positioner-poses/head.yaml");
  const io::YamlNode truth = io::YamlNode::LoadFile("datasets/positioner-poses/truth.yaml");
  CaptureData data;
  const IdentificationResult r = IdentifyPoses(head.head, set, IdentifyOptions{}, &data);
  ASSERT_TRUE(r.converged) << r.message;
  for (const char* label : {"dr[az]", "dalpha[az]"}) {
    int i = 0;
    while (head.head.ErrorLabel(i) != label) ++i;
    const double t = truth["link_errors"][label].Double();
    ASSERT_TRUE(r.measured[i]) << label;
    EXPECT_LT(std::abs(r.estimate[i] - t), 3 * r.sigma[i]) << label << ": " << r.estimate[i] << " vs " << t << " σ " << r.sigma[i];
    std::printf("%s: %.5f (truth %.5f, σ %.5f)\n", label, r.estimate[i], t, r.sigma[i]);
  }
}

// Mixed corners and poses on a random head (a prismatic slide, skewed axes, cameras on two
// links): a static board seen by both cameras and a static tracker measuring a tool on the second
// camera's link at the same frames (matched by id, sharing the readings and so δq_f). Information
// adds, so every link error measured by the corners alone and by the poses alone has a smaller σ
// with both (the joint σ given, the same in the three, so the comparison is of information, not
// of noise estimates); and the mixed estimate is within 3σ of the truth.
TEST(PoseSolve, CornersAndPosesTogetherBeatEitherAloneOnARandomHead) {
  for (uint64_t seed : {11u, 12u, 13u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937_64 rng(seed);
    const Head head = testing::RandomCameraHead(testing::HeadFamily::kSlide, &rng, 1000);
    const Eigen::VectorXd truth = testing::RandomErrors(head, &rng, 0.002, 0.3);
    testing::RandomCaptureOptions co;
    co.frames = 20, co.seed = seed;
    const testing::RandomCapture cap = testing::MakeRandomCapture(head, truth, co);
    std::vector<std::string> ids;
    for (int f = 0; f < cap.data.num_frames(); ++f) ids.push_back(cap.data.FrameName(f));
    const int tool_link = head.cameras()[1].link;
    Eigen::Isometry3d tracker = Eigen::Isometry3d::Identity();
    tracker.linear() = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
    tracker.translation() = Eigen::Vector3d(2500, 150, 300);
    Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
    tool.translation() = Eigen::Vector3d(30, -20, 80);
    Eigen::Isometry3d true_tool = tool;
    true_tool.translation() += Eigen::Vector3d(0.7, -0.4, 0.5);
    true_tool.linear() = Eigen::AngleAxisd(0.006, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix();
    testing::PoseSimulationOptions po;
    po.sigma_position = 0.05, po.sigma_angle = 3e-4;  // comparable to the corners' information
    const PoseMeasurementSet set = testing::MeasurePoses(head, truth, ids, cap.true_joints, cap.data.frame_joints,
                                                         tool_link, tracker, true_tool, tool, po, &rng);
    IdentifyOptions opt;
    opt.joint_noise = testing::EncoderSigma(head, co);
    const IdentificationResult corners = IdentifyHead(cap.data, opt);
    CaptureData pose_data;
    const IdentificationResult poses = IdentifyPoses(head, set, opt, &pose_data);
    CaptureData both_data = cap.data;
    AddPoseFrames(set, &both_data);
    ASSERT_EQ(both_data.num_frames(), cap.data.num_frames());
    const IdentificationResult both = IdentifyFromProblem(BuildIdentifyProblem(both_data, opt, set), opt);
    for (const IdentificationResult* r : {&corners, &poses, &both}) ASSERT_TRUE(r->converged) << r->message;
    EXPECT_EQ(both.num_poses, set.num_measurements());
    EXPECT_EQ(both.num_corners, corners.num_corners);
    int compared = 0, measured = 0;
    for (int i = 0; i < head.num_errors(); ++i) {
      if (corners.measured[i] && poses.measured[i]) {
        ASSERT_TRUE(both.measured[i]) << head.ErrorLabel(i);
        EXPECT_LT(both.sigma[i], corners.sigma[i]) << head.ErrorLabel(i);
        EXPECT_LT(both.sigma[i], poses.sigma[i]) << head.ErrorLabel(i);
        ++compared;
      }
      if (!both.measured[i]) continue;
      ++measured;
      EXPECT_LT(std::abs(both.estimate[i] - truth[i]), 3 * both.sigma[i])
          << head.ErrorLabel(i) << ": " << both.estimate[i] << " vs " << truth[i] << " σ " << both.sigma[i];
    }
    EXPECT_GE(compared, 3);
    std::printf("seed %d: %d link errors measured by corners and by poses alone, %d with both; %s\n",
                static_cast<int>(seed), compared, measured, both.message.c_str());
  }
}

// A tracker registered to the base (known: true, at its true pose) lets the poses reach what its
// estimated pose absorbed: dθ and dd of the first link become measured, within 3σ. The report
// names the pose blocks and the pose RMS.
TEST(PoseSolve, AKnownTrackerMeasuresWhatItsPoseAbsorbed) {
  const Head head = testing::TwoAxisPositioner();
  const int az = head.FindLink("az");
  testing::PoseSimulationOptions o;
  o.seed = 5;
  testing::PoseSimulation sim = testing::SimulatePoses(head, head.FindLink("el"), Tracker(), NominalTool(), o);
  sim.set.devices[0].parent_from_frame = Tracker();
  sim.set.devices[0].known = true;
  CaptureData data;
  const IdentificationResult r = IdentifyPoses(head, sim.set, IdentifyOptions{}, &data);
  ASSERT_TRUE(r.converged) << r.message;
  ASSERT_EQ(r.layout.pose_blocks.size(), 1u);  // the tool only
  for (int i : {4 * az + kTheta, 4 * az + kD, 4 * az + kR, 4 * az + kAlpha}) {
    ASSERT_TRUE(r.measured[i]) << head.ErrorLabel(i);
    EXPECT_LT(std::abs(r.estimate[i] - sim.link_errors[i]), 3 * r.sigma[i]) << head.ErrorLabel(i);
  }
  ReportContext ctx;
  ctx.head = &head;
  const std::string report = FormatIdentificationReport(r, data, ctx);
  EXPECT_NE(report.find("tool[nest].tx"), std::string::npos);
  EXPECT_NE(report.find("30 pose measurements"), std::string::npos);
  EXPECT_NE(report.find("device tracker"), std::string::npos) << report;
}

// The report says what the data sees. Pose measurements alone: the camera mounts and target poses
// take no part (held, IdentifyProblem::reference), so instead of a "does not change any
// observation" line for each of their 12 parameters (before and after the solve) and a table of
// zero reprojection RMS, it says once that they are not seen and why, and that there are no
// corners; the link errors' null directions are still listed one by one.
TEST(PoseSolve, APoseOnlyReportSaysOnceWhatNoObservationSees) {
  const Head head = testing::TwoAxisPositioner();
  testing::PoseSimulationOptions o;
  o.seed = 3;
  const testing::PoseSimulation sim = testing::SimulatePoses(head, head.FindLink("el"), Tracker(), NominalTool(), o);
  CaptureData data;
  const IdentificationResult r = IdentifyPoses(head, sim.set, IdentifyOptions{}, &data);
  ASSERT_TRUE(r.converged) << r.message;
  ReportContext ctx;
  ctx.head = &head;
  const std::string report = FormatIdentificationReport(r, data, ctx);
  EXPECT_EQ(report.find("does not change any observation"), std::string::npos) << report;
  const std::string unseen = "not seen by any observation (no corners: the cameras and targets take no part in pose "
                             "measurements alone), held where they start: mount[cam] (tx ty tz rx ry rz), target (tx ty "
                             "tz rx ry rz)";
  // Once before and once after the solve.
  const size_t first = report.find(unseen);
  ASSERT_NE(first, std::string::npos) << report;
  EXPECT_NE(report.find(unseen, first + 1), std::string::npos) << report;
  EXPECT_NE(report.find("cannot be determined: dtheta[az] moves with device[tracker].rz"), std::string::npos) << report;
  EXPECT_TRUE(std::regex_search(report, std::regex("\n  mount\\[cam\\]\\.tx +- +- +not seen by any observation \\(held at 0( mm)?\\)\n")))
      << report;
  EXPECT_NE(report.find("reprojection RMS: no corners (pose measurements only)"), std::string::npos) << report;
  EXPECT_EQ(report.find("(0 corners)"), std::string::npos) << report;
  EXPECT_EQ(report.find("down-weighted by the robust loss"), std::string::npos) << report;
  EXPECT_EQ(report.find("solvePnP"), std::string::npos) << report;  // no corners, no solvePnP start
  EXPECT_NE(report.find("pose measurements, RMS per axis of the error in the measured tool frame"), std::string::npos);
  // Measured values keep their rows.
  EXPECT_NE(report.find("  dr[az]   "), std::string::npos) << report;
}

// Mixed, with measurements at frames of their own (no images): the corner frames keep their RMS
// lines, the pose-only frames are named on one line, and nothing is "not seen".
TEST(PoseSolve, AMixedReportNamesThePoseOnlyFramesOnOneLine) {
  std::mt19937_64 rng(11);
  const Head head = testing::RandomCameraHead(testing::HeadFamily::kSlide, &rng, 1000);
  const Eigen::VectorXd truth = testing::RandomErrors(head, &rng, 0.002, 0.3);
  testing::RandomCaptureOptions co;
  co.frames = 12, co.seed = 11;
  const testing::RandomCapture cap = testing::MakeRandomCapture(head, truth, co);
  // Poses at the capture's frames and at 4 frames of their own (ids p0..p3, the same joints).
  std::vector<std::string> ids;
  std::vector<Eigen::VectorXd> true_joints = cap.true_joints, readings = cap.data.frame_joints;
  for (int f = 0; f < cap.data.num_frames(); ++f) ids.push_back(cap.data.FrameName(f));
  for (int f = 0; f < 4; ++f) {
    ids.push_back("p" + std::to_string(f));
    true_joints.push_back(cap.true_joints[f]);
    readings.push_back(cap.data.frame_joints[f]);
  }
  Eigen::Isometry3d tracker = Eigen::Isometry3d::Identity();
  tracker.translation() = Eigen::Vector3d(2500, 150, 300);
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(30, -20, 80);
  const PoseMeasurementSet set = testing::MeasurePoses(head, truth, ids, true_joints, readings, head.cameras()[1].link,
                                                       tracker, tool, tool, testing::PoseSimulationOptions{}, &rng);
  CaptureData both = cap.data;
  AddPoseFrames(set, &both);
  ASSERT_EQ(both.num_frames(), cap.data.num_frames() + 4);
  IdentifyOptions opt;
  opt.joint_noise = testing::EncoderSigma(head, co);
  const IdentificationResult r = IdentifyFromProblem(BuildIdentifyProblem(both, opt, set), opt);
  ASSERT_TRUE(r.converged) << r.message;
  ReportContext ctx;
  ctx.head = &head;
  const std::string report = FormatIdentificationReport(r, both, ctx);
  EXPECT_EQ(report.find("does not change any observation"), std::string::npos) << report;
  EXPECT_EQ(report.find("not seen by any observation"), std::string::npos) << report;
  EXPECT_NE(report.find("  4 frame(s) without corners (pose measurements only, or no tag seen): p0 p1 p2 p3\n"),
            std::string::npos)
      << report;
  EXPECT_EQ(report.find("(0 corners)"), std::string::npos) << report;
  EXPECT_NE(report.find("frame " + cap.data.FrameName(0)), std::string::npos) << report;
  EXPECT_NE(report.find("mount and target rows are corrections to the nominal mount and to the solvePnP start pose; "
                        "device and tool rows to their start poses"),
            std::string::npos)
      << report;
  EXPECT_NE(report.find("down-weighted by the robust loss"), std::string::npos) << report;
}

// Frames are matched by id; the same id with other readings, too few measurements and intrinsics
// without corners are clear errors.
TEST(PoseSolve, FrameMatchingAndWhatCannotBeDetermined) {
  const Head head = testing::TwoAxisPositioner();
  testing::PoseSimulationOptions o;
  o.frames = 3;
  const testing::PoseSimulation sim = testing::SimulatePoses(head, head.FindLink("el"), Tracker(), NominalTool(), o);
  CaptureData data;
  data.head = &head;
  data.intrinsics.assign(1, CameraIntrinsics{});
  data.frame_joints = {sim.set.measurements[1].joints};
  data.frame_ids = {sim.set.measurements[1].id};
  const std::vector<int> frames = AddPoseFrames(sim.set, &data);
  EXPECT_EQ(frames, (std::vector<int>{1, 0, 2}));  // f01 is the capture's frame 0; the others appended
  EXPECT_EQ(data.frame_ids[2], sim.set.measurements[2].id);
  // Three measurements cannot determine 8 link errors and two poses.
  try {
    BuildIdentifyProblem(data, IdentifyOptions{}, sim.set);
    ADD_FAILURE() << "no error";
  } catch (const IdentifyError& e) {
    EXPECT_NE(std::string(e.what()).find("3 pose measurements (18 residuals) cannot determine 20 unknowns"),
              std::string::npos) << e.what();
  }
  IdentifyOptions intr;
  intr.estimate_intrinsics = true;
  EXPECT_THROW(BuildIdentifyProblem(data, intr, sim.set), IdentifyError);
  // The same id at another reading.
  CaptureData other;
  other.head = &head;
  other.intrinsics.assign(1, CameraIntrinsics{});
  other.frame_joints = {sim.set.measurements[0].joints + Eigen::VectorXd::Constant(2, DegToRad(0.01))};
  other.frame_ids = {sim.set.measurements[0].id};
  try {
    AddPoseFrames(sim.set, &other);
    ADD_FAILURE() << "no error";
  } catch (const IdentifyError& e) {
    EXPECT_NE(std::string(e.what()).find("simulated:1: pose measurement 'f00': joint 'azimuth' reads"), std::string::npos)
        << e.what();
  }
}

// `avs identify --poses` alone, on the shipped example: the head from the pose file's `head:`,
// the report names the pose blocks and the pose RMS, the as-built file has dr[az] determined.
TEST(PoseSolve, IdentifyCommandWithPosesAlone) {
  const std::string dir = testing::UniqueTempDir("pose-identify");
  const std::string out = dir + "/as-built.yaml", json = dir + "/identify.json", log = dir + "/log.txt";
  const std::string cmd = std::string(AVS_BINARY) + " identify --progress=never --poses=" + AVS_SOURCE_DIR +
                          "/datasets/positioner-poses/poses.yaml --out=" + out + " --json=" + json + " > " + log + " 2>&1";
  ASSERT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 0) << io::ReadInputFile(log);
  const std::string text = io::ReadInputFile(log);
  EXPECT_NE(text.find("device[tracker].tx"), std::string::npos) << text;
  EXPECT_NE(text.find("absorbed: the pose of device 'tracker' in the base frame (device[tracker]) absorbs"),
            std::string::npos) << text;
  EXPECT_NE(text.find("device tracker"), std::string::npos) << text;
  EXPECT_NE(io::ReadInputFile(json).find("\"pose_measurements\""), std::string::npos);
  const io::HeadFile hf = io::LoadHeadFile(out);
  ASSERT_TRUE(hf.as_built.has_value());
  int dr = 0;
  while (hf.head.ErrorLabel(dr) != "dr[az]") ++dr;
  EXPECT_TRUE(hf.as_built->determined[dr]);
  EXPECT_FALSE(hf.as_built->determined[0]);  // dθ[az]: the tracker's pose absorbs it
  // Neither a capture nor poses; --head beside --dataset: refused (exit 2).
  EXPECT_EQ(WEXITSTATUS(std::system((std::string(AVS_BINARY) + " identify --out=" + out + " > /dev/null 2>&1").c_str())), 2);
}

// The shipped example's files as the simulation writes them: {poses.yaml, truth.yaml}.
std::pair<std::string, std::string> ShippedExampleFiles() {
  const Head head = testing::TwoAxisPositioner();
  testing::PoseSimulationOptions o;
  o.seed = 2026;
  const testing::PoseSimulation sim = testing::SimulatePoses(head, head.FindLink("el"), Tracker(), NominalTool(), o);
  std::ostringstream t;
  t << "# Ground truth of the simulation that wrote poses.yaml (tests/calib/pose_solve_test.cc), mm and rad.\n"
    << "encoder_sigma: " << io::ExactNumber(o.encoder_noise_angle) << "\nlink_errors:\n";
  for (int k = 0; k < head.num_errors(); ++k)
    t << "  " << io::YamlQuote(head.ErrorLabel(k)) << ": " << io::ExactNumber(sim.link_errors[k]) << "\n";
  return {FormatPoseMeasurements(sim.set, head, "head.yaml"), t.str()};
}

// The shipped files are what the simulation writes today (they had drifted once: the simulator's
// draws were reordered and the files were not rewritten). Compared as numbers, to 1e-9.
TEST(PoseSolve, ShippedExampleIsWhatTheSimulationWrites) {
  const auto [poses, truth] = ShippedExampleFiles();
  const std::string dir = testing::UniqueTempDir("pose-shipped");
  io::WriteFileAtomically(dir + "/poses.yaml", poses);
  std::filesystem::copy_file("datasets/positioner-poses/head.yaml", dir + "/head.yaml");
  const io::HeadFile head = io::LoadHeadFile("datasets/positioner-poses/head.yaml");
  const PoseMeasurementSet shipped = LoadPoseMeasurements("datasets/positioner-poses/poses.yaml", head.head);
  const PoseMeasurementSet written = LoadPoseMeasurements(dir + "/poses.yaml", head.head);
  ASSERT_EQ(shipped.num_measurements(), written.num_measurements());
  for (int f = 0; f < shipped.num_measurements(); ++f) {
    const PoseMeasurement &a = shipped.measurements[f], &b = written.measurements[f];
    EXPECT_EQ(a.id, b.id);
    EXPECT_LT((a.joints - b.joints).cwiseAbs().maxCoeff(), 1e-9) << a.id;
    EXPECT_LT((a.device_from_tool.matrix() - b.device_from_tool.matrix()).cwiseAbs().maxCoeff(), 1e-9) << a.id;
  }
  const io::YamlNode ts = io::YamlNode::LoadFile("datasets/positioner-poses/truth.yaml");
  io::WriteFileAtomically(dir + "/truth.yaml", truth);
  const io::YamlNode tw = io::YamlNode::LoadFile(dir + "/truth.yaml");
  for (int k = 0; k < head.head.num_errors(); ++k) {
    const std::string label = head.head.ErrorLabel(k);
    EXPECT_NEAR(ts["link_errors"][label].Double(), tw["link_errors"][label].Double(), 1e-12) << label;
  }
}

// Writes datasets/positioner-poses/{poses,truth}.yaml (run with --gtest_also_run_disabled_tests
// from the source root); the tests above read them.
TEST(PoseSolve, DISABLED_WriteShippedExample) {
  const auto [poses, truth] = ShippedExampleFiles();
  io::WriteFileAtomically("datasets/positioner-poses/poses.yaml", poses);
  io::WriteFileAtomically("datasets/positioner-poses/truth.yaml", truth);
}

}  // namespace
}  // namespace avs
