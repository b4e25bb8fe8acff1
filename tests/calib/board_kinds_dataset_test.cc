// Every target kind end to end at the dataset level on TRICLOPS: `avs simulate` (a chessboard, a
// ChArUco board, several targets) -> `avs detect` -> the identification's observations -> the
// identification, judged against the simulation's ground truth. Small renders (320x240 px) so the
// quick suite stays quick; the shipped ChArUco example runs too.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include "calib/detection.h"
#include "calib/identify.h"
#include "calib/identify_input.h"
#include "calib/identify_report.h"
#include "calib/simulate.h"
#include "model/io/input_error.h"
#include "sim_fixture.h"

namespace avs::calib {
namespace {

// A TRICLOPS simulation looking at `target_text` (its pattern centred about 700 mm ahead of the
// base, facing the head), plus further targets placed beside it.
std::string WriteConfig(const std::string& dir, const std::string& target_text, double width_mm, double height_mm,
                        int frames, int min_features, const std::string& more = "") {
  std::ofstream(dir + "/board.yaml") << target_text;
  std::ofstream(dir + "/sim.yaml")
      << "units: {length: mm, angle: deg}\n"
      << "head: " << AVS_SOURCE_DIR << "/datasets/heads/triclops.yaml\n"
      << "target: board.yaml\n"
      << "as_built: {plan_file: " << AVS_SOURCE_DIR
      << "/datasets/plans/triclops-table1.yaml, plan: \"1\", mount_rotation: 0.3, mount_translation: 0.5}\n"
      << "base_from_target: {rotation: {matrix: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]}, translation: [700, " << width_mm / 2
      << ", " << height_mm / 2 << "]}\n"
      << more
      << "cameras:\n"
      << "  - {name: left, image_size: [320, 240], intrinsics: {fx: 450, fy: 451, cx: 160.5, cy: 119.5, k1: -0.15, k2: 0.05, p1: 0, p2: 0, k3: 0}}\n"
      << "  - {name: right, image_size: [320, 240], intrinsics: {fx: 452, fy: 450, cx: 159.5, cy: 120.5, k1: -0.12, k2: 0.04, p1: 0, p2: 0, k3: 0}}\n"
      << "frames: " << frames << "\n"
      << "selection: {candidates: 20000, min_tags: " << min_features << ", min_tag_px: 12, max_tilt: 60}\n"
      << "encoder_noise_sigma: 0.01\n"
      << "render: {supersample: 2, blur_sigma_px: 0.7, noise_sigma: 0.4, lighting: 0.2}\n";
  return dir + "/sim.yaml";
}

// Detected observations against the true pixels of the same (frame, camera, target, id, corner).
struct Matched {
  int n = 0, unmatched = 0;
  std::string first_unmatched;
  double rms = 0, worst = 0;
};
Matched MatchTruth(const IdentificationInput& in) {
  std::map<std::tuple<int, int, int, int, int>, Eigen::Vector2d> truth;
  for (size_t f = 0; f < in.truth->corners.size(); ++f)
    for (size_t c = 0; c < in.truth->corners[f].size(); ++c)
      for (const TrueCorner& tc : in.truth->corners[f][c])
        truth[{static_cast<int>(f), static_cast<int>(c), tc.target, tc.tag_id, tc.corner}] = tc.pixel;
  Matched m;
  double sum = 0;
  for (const CornerObservation& o : in.data.observations) {
    const auto it = truth.find({o.frame, o.camera, o.target, o.tag_id, o.corner});
    if (it == truth.end()) {
      if (m.unmatched == 0)
        m.first_unmatched = "frame " + std::to_string(o.frame) + " camera " + std::to_string(o.camera) + " target " +
                            std::to_string(o.target) + " id " + std::to_string(o.tag_id) + " corner " +
                            std::to_string(o.corner) + " at " + std::to_string(o.pixel.x()) + ", " + std::to_string(o.pixel.y());
      ++m.unmatched;
      continue;
    }
    const double e = (o.pixel - it->second).norm();
    sum += e * e, ++m.n, m.worst = std::max(m.worst, e);
  }
  m.rms = std::sqrt(sum / std::max(1, m.n));
  return m;
}

void ExpectIdentifiedWithin3Sigma(const IdentificationInput& in, const std::string& what) {
  const IdentificationResult r = IdentifyHead(in.data, IdentifyOptions{});
  ASSERT_TRUE(r.converged) << what << ": " << r.message;
  const TruthComparison t = CompareWithTruth(r, in.truth->link_errors);
  ASSERT_GE(t.lines.size(), 6u) << what;
  for (const auto& l : t.lines)
    EXPECT_LE(std::abs(l.z), 3.0) << what << ": " << in.head_file.head.ErrorLabel(l.index) << " truth " << l.truth
                                  << " estimate " << l.estimate << " sigma " << l.sigma;
  std::printf("[ identify ] %s: %zu link errors compared, max |z| %.2f, rms after %.3f px\n", what.c_str(),
              t.lines.size(), t.max_abs_z, r.rms_after);
}

std::unique_ptr<IdentificationInput> SimulateAndDetect(const std::string& config, const std::string& out) {
  Simulate(LoadSimulationConfig(config), 11, out, 0);
  DetectOptions detect;
  return LoadCaptureForIdentification(out, detect);
}

TEST(BoardKindsDataset, ChessboardSimulateDetectIdentifyOnTriclops) {
  const std::string dir = testing_support::MakeTempDir("board-kinds-chess");
  const std::string config = WriteConfig(
      dir, "kind: chessboard\nrows: 7\ncols: 10\nunits: {length: mm}\nsquare_size: 30\n", 300, 210, 14, 54);
  const auto in = SimulateAndDetect(config, dir + "/ds");
  ASSERT_TRUE(in->detection && in->truth);
  EXPECT_EQ(in->detection->images_skipped, 0);
  // Every frame was selected with the whole board in both views; a miss would be listed.
  EXPECT_EQ(in->detection->boards_missed, 0) << (in->detection->problems.empty() ? "" : in->detection->problems[0]);
  EXPECT_EQ(in->detection->points, 14 * 2 * 54);
  const Matched m = MatchTruth(*in);
  EXPECT_EQ(m.unmatched, 0) << m.first_unmatched;
  EXPECT_EQ(m.n, 14 * 2 * 54);
  EXPECT_LT(m.rms, 0.25);  // small renders (320x240, 2x2 samples, noise 0.4): the accuracy figure is BoardKindsAccuracySlow's
  EXPECT_LT(m.worst, 0.8);
  std::printf("[ detect   ] chessboard 320x240: %d corners, RMS %.3f px, worst %.3f px\n", m.n, m.rms, m.worst);
  ExpectIdentifiedWithin3Sigma(*in, "chessboard");
  // Detected again from the cache: the same observations.
  const auto again = LoadCaptureForIdentification(dir + "/ds", DetectOptions{});
  EXPECT_EQ(again->detection->images_from_cache, again->detection->images);
  ASSERT_EQ(again->data.observations.size(), in->data.observations.size());
  for (size_t i = 0; i < in->data.observations.size(); ++i)
    EXPECT_EQ(again->data.observations[i].pixel, in->data.observations[i].pixel);
  // The cache is keyed on every target parameter: another square size detects again.
  std::ofstream(dir + "/ds/target.yaml") << "kind: chessboard\nrows: 7\ncols: 10\nunits: {length: mm}\nsquare_size: 31\n";
  const auto changed = LoadCaptureForIdentification(dir + "/ds", DetectOptions{});
  EXPECT_EQ(changed->detection->images_from_cache, 0);
  EXPECT_DOUBLE_EQ(changed->data.observations[0].target_point.x(), 31 * (1 + changed->data.observations[0].tag_id % 9));
}

TEST(BoardKindsDataset, CharucoSimulateDetectIdentifyOnTriclops) {
  const std::string dir = testing_support::MakeTempDir("board-kinds-charuco");
  const std::string config = WriteConfig(dir,
                                         "kind: charuco\nrows: 7\ncols: 10\nunits: {length: mm}\nsquare_size: 30\n"
                                         "marker_size: 20\ndictionary: DICT_4X4_50\n",
                                         300, 210, 14, 40);
  const auto in = SimulateAndDetect(config, dir + "/ds");
  ASSERT_TRUE(in->detection && in->truth);
  EXPECT_EQ(in->detection->images_skipped, 0);
  const Matched m = MatchTruth(*in);
  EXPECT_EQ(m.unmatched, 0) << m.first_unmatched;
  EXPECT_GT(m.n, 400);  // 320x240: corners whose white gap is under 2 px (far, tilted) are skipped
  EXPECT_LT(m.rms, 0.25);
  EXPECT_LT(m.worst, 0.8);
  std::printf("[ detect   ] charuco 320x240: %d corners, RMS %.3f px, worst %.3f px\n", m.n, m.rms, m.worst);
  ExpectIdentifiedWithin3Sigma(*in, "charuco");
}

// A small AprilTag board (2 x 3 tags) as in WriteConfig, and a ChArUco board `charuco_text`
// beside it at `translation` (mm, base frame, facing the head): the several-targets cases.
std::string WriteTwoBoardConfig(const std::string& dir, const std::string& charuco_text, const std::string& translation,
                                int frames) {
  std::ofstream(dir + "/charuco.yaml") << charuco_text;
  const std::string more =
      "more_targets:\n  - target: charuco.yaml\n    base_from_target: {rotation: {matrix: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]}, "
      "translation: [" + translation + "]}\n";
  return WriteConfig(dir, "family: tag36h11\nrows: 2\ncols: 3\nunits: {length: mm}\ntag_size: 60\nspacing: 20\n", 220, 140,
                     frames, 4, more);
}
const char* kSmallCharuco =
    "kind: charuco\nrows: 4\ncols: 5\nunits: {length: mm}\nsquare_size: 40\nmarker_size: 30\ndictionary: DICT_4X4_50\n";

TEST(BoardKindsDataset, SeveralTargetsEachObservationNamesItsBoardAndTruthRecordsEachPose) {
  const std::string dir = testing_support::MakeTempDir("board-kinds-several");
  // The ChArUco board 250 mm behind the AprilTag board and beside it (further from the head).
  const std::string config = WriteTwoBoardConfig(dir, kSmallCharuco, "950, -120, 80", 6);
  const auto in = SimulateAndDetect(config, dir + "/ds");
  const Dataset d = LoadDataset(dir + "/ds");
  ASSERT_EQ(d.targets.size(), 2u);
  EXPECT_EQ(d.targets[1].kind, TargetKind::kCharuco);
  ASSERT_TRUE(d.truth);
  ASSERT_EQ(d.truth->base_from_targets.size(), 2u);
  EXPECT_NEAR(d.truth->base_from_targets[1].translation().x(), 950, 1e-12);
  std::map<int, int> per_target;
  for (const CornerObservation& o : in->data.observations) ++per_target[o.target];
  EXPECT_GT(per_target[0], 0);
  EXPECT_GT(per_target[1], 0);
  const Matched m = MatchTruth(*in);
  // The truth lists corners inside [0, w-1] x [0, h-1]; libapriltag also reports the corners of
  // a tag cut by the image's edge (seen once here, 2 px inside the bottom edge).
  EXPECT_LE(m.unmatched, 2) << m.first_unmatched;
  EXPECT_LT(m.worst, 0.8);
  std::printf("[ detect   ] apriltag + charuco: %d + %d observations, RMS %.3f px\n", per_target[0], per_target[1], m.rms);

}

// Two boards identified together (issue 13): each gets its own static pose block, named by its
// file, and where one stands relative to the other agrees with the simulation's truth within
// its own uncertainty (the relative pose does not depend on the gauge, in which the pan link's
// dθ, dd trade with every static target's rz, tz).
TEST(BoardKindsDataset, SeveralTargetsAreIdentifiedEachWithItsOwnPose) {
  const std::string dir = testing_support::MakeTempDir("board-kinds-several-id");
  const std::string config = WriteTwoBoardConfig(
      dir, "kind: charuco\nrows: 5\ncols: 7\nunits: {length: mm}\nsquare_size: 45\nmarker_size: 34\ndictionary: DICT_4X4_50\n",
      "900, -200, 60", 16);
  const auto in = SimulateAndDetect(config, dir + "/ds");
  const Dataset d = LoadDataset(dir + "/ds");
  ASSERT_EQ(d.targets.size(), 2u);
  ASSERT_EQ(in->data.Targets().size(), 2u);
  EXPECT_EQ(in->data.Targets()[1].name, std::filesystem::path(d.targets[1].path).stem().string());
  const IdentificationResult r = IdentifyHead(in->data, IdentifyOptions{});
  ASSERT_TRUE(r.converged) << r.message;
  ASSERT_EQ(r.target_poses.size(), 2u);
  const Eigen::Isometry3d rel = r.target_poses[0].inverse() * r.target_poses[1];
  const Eigen::Isometry3d rel_true = d.truth->base_from_targets[0].inverse() * d.truth->base_from_targets[1];
  // Rotation error of the relative pose, in the base frame: to first order ω_b − ω_a of the two
  // left-multiplied target corrections, whose covariance is gauge-free.
  const Eigen::AngleAxisd err((r.target_poses[1] * rel_true.inverse() * r.target_poses[0].inverse()).linear());
  const int a = r.layout.TargetOffset(0) + 3, b = r.layout.TargetOffset(1) + 3;
  const Eigen::Matrix3d c = r.covariance.block<3, 3>(a, a) + r.covariance.block<3, 3>(b, b) -
                            r.covariance.block<3, 3>(a, b) - r.covariance.block<3, 3>(b, a);
  const double sigma = std::sqrt(c.trace());
  EXPECT_LT(err.angle(), 3 * sigma) << "relative rotation off by " << err.angle() << " rad, sigma " << sigma;
  const double dt = (rel.translation() - rel_true.translation()).norm();
  std::printf("[ identify ] two boards: relative rotation off by %.4f deg (rms sigma %.4f deg), translation by %.3f mm\n",
              err.angle() * 180 / M_PI, sigma * 180 / M_PI, dt);
  const TruthComparison t = CompareWithTruth(r, in->truth->link_errors);
  for (const auto& l : t.lines) EXPECT_LE(std::abs(l.z), 3.0) << in->head_file.head.ErrorLabel(l.index);
}

// A head that declares its targets must declare one per dataset target.
TEST(BoardKindsDataset, HeadTargetsMustMatchTheDatasetsTargets) {
  const std::string dir = testing_support::MakeTempDir("board-kinds-head-targets");
  const std::string config = WriteTwoBoardConfig(dir, kSmallCharuco, "950, -120, 80", 3);
  Simulate(LoadSimulationConfig(config), 11, dir + "/ds", 0);
  // The dataset's head, declaring one static target only.
  std::string head;
  {
    std::ifstream f(dir + "/ds/head.yaml");
    std::stringstream b;
    b << f.rdbuf();
    head = b.str();
  }
  ASSERT_EQ(head.find("targets:"), std::string::npos);
  std::ofstream(dir + "/ds/head.yaml") << head << "targets:\n  - {name: board, link: base}\n";
  try {
    LoadCaptureForIdentification(dir + "/ds", DetectOptions{});
    ADD_FAILURE() << "a head declaring 1 target was accepted for a dataset showing 2";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the dataset shows 2 target(s)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("declares 1"), std::string::npos) << e.what();
  }
}

TEST(BoardKindsDataset, SimulationRefusesTargetsADetectorCouldConfuse) {
  const std::string dir = testing_support::MakeTempDir("board-kinds-conflict");
  std::ofstream(dir + "/same.yaml") << "family: tag36h11\nrows: 2\ncols: 3\nunits: {length: mm}\ntag_size: 60\nspacing: 20\nfirst_id: 5\n";
  const std::string more =
      "more_targets:\n  - target: same.yaml\n    base_from_target: {rotation: {matrix: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]}, "
      "translation: [950, -120, 80]}\n";
  const std::string config =
      WriteConfig(dir, "family: tag36h11\nrows: 2\ncols: 3\nunits: {length: mm}\ntag_size: 60\nspacing: 20\n", 220, 140, 4, 4, more);
  try {
    LoadSimulationConfig(config);
    ADD_FAILURE() << "accepted";
  } catch (const io::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("same.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find("board.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find("tag 5"), std::string::npos) << what;
  }
}

TEST(BoardKindsDataset, ShippedCharucoExampleWithin3SigmaOfTheTruth) {
  DetectOptions detect;
  detect.write_cache = false;  // the test must not change the dataset folder
  const auto in = LoadCaptureForIdentification("datasets/triclops-charuco-sim", detect);
  ASSERT_TRUE(in->truth && in->detection);
  EXPECT_EQ(in->detection->images_skipped, 0);
  const Matched m = MatchTruth(*in);
  EXPECT_EQ(m.unmatched, 0) << m.first_unmatched;
  EXPECT_LT(m.rms, 0.15);
  ExpectIdentifiedWithin3Sigma(*in, "shipped triclops-charuco-sim");
}

}  // namespace
}  // namespace avs::calib
