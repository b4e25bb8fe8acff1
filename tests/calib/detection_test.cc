// avs detect on a small simulated dataset: bad images are skipped and named, the rest
// processed; the cache is reused only for unchanged images; foreign and repeated tags dropped.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "calib/detection.h"
#include "calib/render.h"
#include "calib/simulate.h"
#include "sim_fixture.h"

namespace avs::calib {
namespace {
namespace fs = std::filesystem;
using testing_support::MakeTempDir;
using testing_support::WriteSmallConfig;

class Detect : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = MakeTempDir("avs_detect");
    Simulate(LoadSimulationConfig(WriteSmallConfig(dir_)), 3, dir_ + "/data", 2);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  // A fresh copy of the dataset for one test.
  std::string Copy(const std::string& name) {
    const std::string to = dir_ + "/" + name;
    fs::remove_all(to);
    fs::copy(dir_ + "/data", to, fs::copy_options::recursive);
    return to;
  }
  static DetectOptions Options() {
    DetectOptions o;
    o.threads = 2;
    return o;
  }
  static std::string dir_;
};
std::string Detect::dir_;

TEST_F(Detect, FindsTheTagsOfEveryImage) {
  const Dataset d = LoadDataset(Copy("all"));
  const DatasetDetections r = DetectDataset(d, Options());
  EXPECT_EQ(r.summary.images, 8);
  EXPECT_EQ(r.summary.images_ok, 8);
  EXPECT_EQ(r.summary.images_skipped, 0);
  EXPECT_GE(r.summary.tags, 8 * 5);
  EXPECT_TRUE(fs::exists(r.cache_path));
  for (const auto& frame : r.images)
    for (const ImageDetections& im : frame)
      for (const TagDetection& t : im.tags) EXPECT_TRUE(d.targets[0].HasTag(t.tag_id));
  // The thread count changes nothing.
  DetectOptions one = Options();
  one.threads = 1;
  one.read_cache = one.write_cache = false;
  const DatasetDetections r1 = DetectDataset(d, one);
  for (size_t f = 0; f < r.images.size(); ++f)
    for (int c = 0; c < 2; ++c) {
      ASSERT_EQ(r.images[f][c].tags.size(), r1.images[f][c].tags.size());
      for (size_t t = 0; t < r.images[f][c].tags.size(); ++t)
        for (int k = 0; k < 4; ++k) EXPECT_EQ(r.images[f][c].tags[t].corners[k], r1.images[f][c].tags[t].corners[k]);
    }
}

TEST_F(Detect, BadImagesAreSkippedAndNamed) {
  const std::string data = Copy("bad");
  const Dataset d = LoadDataset(data);
  fs::remove(d.ImagePath(0, 0));                                            // missing
  std::ofstream(d.ImagePath(1, 1), std::ios::binary) << "not a png at all";  // corrupt
  {
    // Truncated PNG: the header survives, the data does not.
    std::ifstream in(d.ImagePath(2, 0), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(d.ImagePath(2, 0), std::ios::binary) << bytes.substr(0, 60);
  }
  cv::imwrite(d.ImagePath(3, 1), cv::Mat(100, 120, CV_8UC1, cv::Scalar(128)));  // wrong size
  const DatasetDetections r = DetectDataset(d, Options());
  EXPECT_EQ(r.summary.images_ok, 4);
  EXPECT_EQ(r.summary.images_skipped, 4);
  EXPECT_EQ(r.images[0][0].status, ImageStatus::kMissing);
  EXPECT_EQ(r.images[1][1].status, ImageStatus::kUnreadable);
  EXPECT_EQ(r.images[2][0].status, ImageStatus::kUnreadable);
  EXPECT_EQ(r.images[3][1].status, ImageStatus::kWrongSize);
  // Messages name the manifest, the frame and the field.
  EXPECT_NE(r.images[0][0].message.find("manifest.yaml: frame 'f000', images.left"), std::string::npos) << r.images[0][0].message;
  EXPECT_NE(r.images[3][1].message.find("frame 'f003', images.right"), std::string::npos);
  EXPECT_NE(r.images[3][1].message.find("is 120x100 px; camera 'right' has image_size 320x240"), std::string::npos)
      << r.images[3][1].message;
  EXPECT_EQ(r.summary.problems.size(), 4u);
  // The others were processed.
  EXPECT_GE(r.images[0][1].tags.size(), 5u);
  // The command: exit 0 (something was processed), the problems on stderr.
  const std::string cmd = std::string(AVS_BINARY) + " detect --progress=never --dataset=" + data + " > " + data + "/out.txt 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(data + "/out.txt");
  const std::string out((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(out.find("missing: "), std::string::npos) << out;
  EXPECT_NE(out.find("wrong size: "), std::string::npos) << out;
  EXPECT_NE(out.find("4 of 8 images detected"), std::string::npos) << out;
  // Nothing processable: exit status 1.
  for (int f = 0; f < 4; ++f)
    for (int c = 0; c < 2; ++c) fs::remove(d.ImagePath(f, c));
  EXPECT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 1);
}

TEST_F(Detect, CacheIsReusedOnlyForUnchangedImages) {
  const Dataset d = LoadDataset(Copy("cache"));
  const DatasetDetections first = DetectDataset(d, Options());
  EXPECT_EQ(first.summary.images_from_cache, 0);
  const DatasetDetections second = DetectDataset(d, Options());
  EXPECT_EQ(second.summary.images_from_cache, 8);
  // Cached results are the same numbers, bit for bit.
  for (size_t f = 0; f < first.images.size(); ++f)
    for (int c = 0; c < 2; ++c) {
      ASSERT_EQ(first.images[f][c].tags.size(), second.images[f][c].tags.size());
      for (size_t t = 0; t < first.images[f][c].tags.size(); ++t)
        for (int k = 0; k < 4; ++k)
          EXPECT_EQ(first.images[f][c].tags[t].corners[k], second.images[f][c].tags[t].corners[k]);
    }
  // Change one image: only it is detected again.
  cv::Mat img = cv::imread(d.ImagePath(1, 0), cv::IMREAD_GRAYSCALE);
  img(cv::Rect(0, 0, 40, 40)).setTo(0);
  cv::imwrite(d.ImagePath(1, 0), img);
  const DatasetDetections third = DetectDataset(d, Options());
  EXPECT_EQ(third.summary.images_from_cache, 7);
  EXPECT_FALSE(third.images[1][0].from_cache);
  // Other detector settings: the cache is not used.
  DetectOptions other = Options();
  other.detector.quad_decimate = 2;
  other.write_cache = false;
  EXPECT_EQ(DetectDataset(d, other).summary.images_from_cache, 0);
  // A corrupt cache is ignored (and said so), never fatal.
  std::ofstream(first.cache_path) << "format: [oops";
  const DatasetDetections fourth = DetectDataset(d, Options());
  EXPECT_EQ(fourth.summary.images_ok, 8);
  ASSERT_FALSE(fourth.summary.problems.empty());
  EXPECT_NE(fourth.summary.problems[0].find("cache not used"), std::string::npos);
}

TEST(DetectImage, DropsTagsNotOnTheTargetAndRepeatedTags) {
  // A 1x2 board (ids 0, 1) rendered twice side by side; the dataset's target has only id 0.
  Target printed;
  printed.rows = 1, printed.cols = 2, printed.tag_size_mm = 40, printed.spacing_mm = 10;
  CameraIntrinsics k;
  k.width = 200, k.height = 120, k.fx = k.fy = 300, k.cx = 99.5, k.cy = 59.5;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(-45, -20, 400);
  const BoardTexture board(printed);
  cv::Mat a = RenderView(board, k, pose, RenderOptions{}, RenderKey{1, 0, 0});
  cv::Mat both;
  cv::hconcat(a, a, both);
  Target target = printed;
  target.cols = 1;
  std::vector<TagDetection> kept;
  std::vector<DroppedTag> dropped;
  AprilTagDetector detector("tag36h11");
  DetectImage(detector, target, both, &kept, &dropped);
  EXPECT_TRUE(kept.empty());
  ASSERT_EQ(dropped.size(), 4u);
  EXPECT_EQ(dropped[0].tag_id, 0);
  EXPECT_EQ(dropped[0].reason, "seen twice in the image");
  EXPECT_EQ(dropped[2].tag_id, 1);
  EXPECT_EQ(dropped[2].reason, "not on the target");
  // One copy only: tag 0 kept, tag 1 dropped.
  kept.clear(), dropped.clear();
  DetectImage(detector, target, a, &kept, &dropped);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0].tag_id, 0);
  ASSERT_EQ(dropped.size(), 1u);
}

// A tag whose corners cannot be refined is dropped with its reason (calib/detection.h
// kRefinementFailed), never kept with libapriltag's corners: the image is cut 1-2 px outside a
// tag's left edge, so that edge's profile cannot be sampled (on triclops-sim every failure of the
// refinement is such a tag, within 2 px of the image border). libapriltag still finds the tag.
// Returns the cut image (w x h px) of `printed`'s board with tag 0 so cut, or an empty Mat.
cv::Mat CutAtTag0(const Target& printed, int w, int h) {
  CameraIntrinsics k;
  k.width = 2 * w, k.height = h, k.fx = k.fy = 300, k.cx = w - 0.5, k.cy = h / 2.0 - 0.5;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(-printed.width_mm() / 2, -printed.height_mm() / 2, 400);
  const cv::Mat a = RenderView(BoardTexture(printed), k, pose, RenderOptions{}, RenderKey{1, 0, 0});
  AprilTagSettings raw;
  raw.quad_decimate = 1;
  for (const RawTagDetection& r : AprilTagDetector("tag36h11", raw).Detect(a)) {
    if (r.tag_id != printed.first_id) continue;
    const double left = std::min({r.corners[0].x(), r.corners[1].x(), r.corners[2].x(), r.corners[3].x()});
    const int x0 = static_cast<int>(std::floor(left)) - 1;  // the edge 1-2 px from the cut
    if (x0 < 0 || x0 + w > a.cols) return cv::Mat();
    return a(cv::Rect(x0, 0, w, h)).clone();
  }
  return cv::Mat();
}

TEST(DetectImage, DropsTagsWhoseRefinementFails) {
  Target printed;
  printed.rows = 1, printed.cols = 2, printed.tag_size_mm = 40, printed.spacing_mm = 10;
  const cv::Mat cut = CutAtTag0(printed, 160, 120);
  ASSERT_FALSE(cut.empty());
  AprilTagSettings s;
  s.quad_decimate = 1;
  // Without the refinement both tags are kept: libapriltag finds tag 0 at the border.
  std::vector<TagDetection> kept;
  std::vector<DroppedTag> dropped;
  DetectImage(AprilTagDetector("tag36h11", s), printed, cut, &kept, &dropped);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_TRUE(dropped.empty());
  s.refine_corners = true;
  const AprilTagDetector refining("tag36h11", s);
  for (const RawTagDetection& r : refining.Detect(cut)) EXPECT_EQ(r.refinement_failed, r.tag_id == 0) << r.tag_id;
  kept.clear();
  DetectImage(refining, printed, cut, &kept, &dropped);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0].tag_id, 1);
  ASSERT_EQ(dropped.size(), 1u);
  EXPECT_EQ(dropped[0].tag_id, 0);
  EXPECT_EQ(dropped[0].reason, kRefinementFailed);
}

// The same through avs detect: counted in the summary and the command's output, listed with
// the image, and kept as a dropped tag in the cache (read back, the same count).
TEST_F(Detect, TagsWhoseRefinementFailsAreCountedAndCached) {
  const std::string data = Copy("unrefined");
  const Dataset d = LoadDataset(data);
  const cv::Mat cut = CutAtTag0(d.targets[0], d.image_size[0][0], d.image_size[0][1]);
  ASSERT_FALSE(cut.empty());
  ASSERT_TRUE(cv::imwrite(d.ImagePath(1, 0), cut));
  // The board's left column (tags 0 and 3) is cut: both are dropped, the other four kept.
  const DatasetDetections first = DetectDataset(d, Options());
  EXPECT_EQ(first.summary.dropped_unrefined, 2);
  EXPECT_EQ(first.summary.dropped_unknown + first.summary.dropped_duplicate, 0);
  ASSERT_EQ(first.images[1][0].dropped.size(), 2u);
  for (const DroppedTag& t : first.images[1][0].dropped) {
    EXPECT_EQ(t.reason, kRefinementFailed);
    EXPECT_EQ((t.tag_id - d.targets[0].first_id) % d.targets[0].cols, 0) << t.tag_id;
  }
  EXPECT_EQ(first.images[1][0].tags.size(), 4u);
  bool listed = false;
  for (const std::string& p : first.summary.problems)
    listed = listed || (p.find("frame 'f001', camera 'left'") != std::string::npos && p.find(kRefinementFailed) != std::string::npos);
  EXPECT_TRUE(listed);
  const DatasetDetections second = DetectDataset(d, Options());
  EXPECT_EQ(second.summary.images_from_cache, 8);
  EXPECT_EQ(second.summary.dropped_unrefined, 2);
  EXPECT_EQ(LoadDetections(first.cache_path, d).images[1][0].dropped.size(), 2u);
  const std::string cmd = std::string(AVS_BINARY) + " detect --progress=never --dataset=" + data + " > " + data + "/out.txt 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(data + "/out.txt");
  const std::string out((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(out.find("2 dropped as their corner refinement failed"), std::string::npos) << out;
}

}  // namespace
}  // namespace avs::calib

namespace avs::calib {
namespace {

// JPEG datasets: OpenCV writes baseline JPEG, which libapriltag's decoder reads.
TEST(DetectJpeg, SimulatedJpegImagesAreDetected) {
  const std::string dir = testing_support::MakeTempDir("avs_detect_jpg");
  const std::string config = testing_support::WriteSmallConfig(dir, 2);
  std::ofstream(config, std::ios::app) << "image: {format: jpg, quality: 92}\n";
  Simulate(LoadSimulationConfig(config), 3, dir + "/data", 2);
  const Dataset d = LoadDataset(dir + "/data");
  EXPECT_EQ(d.frames[0].images[0], "images/f000-left.jpg");
  DetectOptions o;
  o.write_cache = false;
  const DatasetDetections r = DetectDataset(d, o);
  EXPECT_EQ(r.summary.images_ok, 4);
  double sum_sq = 0;
  int n = 0;
  for (int f = 0; f < 2; ++f)
    for (int c = 0; c < 2; ++c) {
      EXPECT_GE(r.images[f][c].tags.size(), 5u);
      for (const TagDetection& t : r.images[f][c].tags)
        for (const TrueCorner& tc : d.truth->corners[f][c])
          if (tc.tag_id == t.tag_id) sum_sq += (t.corners[tc.corner] - tc.pixel).squaredNorm(), ++n;
    }
  EXPECT_LT(std::sqrt(sum_sq / n), 0.2);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace avs::calib
