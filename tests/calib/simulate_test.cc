// avs simulate: same bytes on every run and thread count, and the shipped dataset regenerates
// (same pixels) from its documented command.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <fstream>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "calib/simulate.h"
#include "model/io/input_error.h"
#include "sim_fixture.h"

namespace avs::calib {
namespace {
namespace fs = std::filesystem;
using testing_support::MakeTempDir;
using testing_support::WriteSmallConfig;

std::string Bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Decoded pixels of two images: same size and type, and no pixel more than `max_diff` grey
// levels apart. What an image shows, not how an encoder (libpng, zlib version, options)
// happened to compress it.
void ExpectSamePixels(const fs::path& a, const fs::path& b, int max_diff) {
  const cv::Mat ia = cv::imread(a.string(), cv::IMREAD_UNCHANGED), ib = cv::imread(b.string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(ia.empty()) << a;
  ASSERT_FALSE(ib.empty()) << b;
  ASSERT_EQ(ia.size(), ib.size()) << a;
  ASSERT_EQ(ia.type(), ib.type()) << a;
  cv::Mat diff;
  cv::absdiff(ia, ib, diff);
  double worst = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
  EXPECT_LE(worst, max_diff) << a << ": " << cv::countNonZero(diff.reshape(1)) << " pixels differ";
}

// Every regular file under a, compared with the same path under b: images by their decoded
// pixels (to within max_pixel_diff grey levels), other files byte for byte.
void ExpectSameFiles(const fs::path& a, const fs::path& b, const std::set<std::string>& skip = {},
                     int max_pixel_diff = 0) {
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    if (skip.count(rel.string())) continue;
    ASSERT_TRUE(fs::exists(b / rel)) << rel;
    if (rel.extension() == ".png" || rel.extension() == ".jpg")
      ExpectSamePixels(e.path(), b / rel, max_pixel_diff);
    else
      EXPECT_TRUE(Bytes(e.path()) == Bytes(b / rel)) << rel << " differs";
    ++n;
  }
  EXPECT_GT(n, 3);
}

TEST(Simulate, SameBytesOnEveryRunAndThreadCount) {
  const std::string dir = MakeTempDir("avs_sim_det");
  const SimulationConfig c = LoadSimulationConfig(WriteSmallConfig(dir));
  const SimulationResult one = Simulate(c, 7, dir + "/t1", 1);
  Simulate(c, 7, dir + "/t2", 2);
  Simulate(c, 7, dir + "/t2b", 2);
  EXPECT_EQ(one.dataset.frames.size(), 4u);
  ExpectSameFiles(dir + "/t1", dir + "/t2");
  ExpectSameFiles(dir + "/t1", dir + "/t2b");
  // Another seed gives another head and other images.
  Simulate(c, 8, dir + "/s8", 2);
  EXPECT_NE(Bytes(dir + "/t1/manifest.yaml"), Bytes(dir + "/s8/manifest.yaml"));
  // The written dataset loads back and carries the ground truth.
  const Dataset d = LoadDataset(dir + "/t1");
  ASSERT_TRUE(d.truth);
  EXPECT_LT((d.truth->link_errors - one.dataset.truth->link_errors).norm(), 1e-15);  // written in deg
  fs::remove_all(dir);
}

// The documented regeneration command of datasets/triclops-sim, run into a temporary folder:
//   avs simulate --sim_config=datasets/triclops-sim/simulation.yaml --seed=1 --out=<dir>
// Every shipped file must come back: the manifest, head and target copies byte for byte, the 90
// images pixel for pixel (within one grey level, for another machine's libm rounding a sample
// the other way; not their PNG bytes, which depend on the encoder). detections.yaml (a cache),
// README.md, .gitignore and simulation.yaml are not written by simulate. ~15 s: slow.
TEST(SimulateSlow, ShippedDatasetRegenerates) {
  const std::string src = std::string(AVS_SOURCE_DIR) + "/datasets/triclops-sim";
  const std::string dir = MakeTempDir("avs_sim_shipped");
  const std::string cmd = std::string(AVS_BINARY) + " simulate --sim_config=" + src +
                          "/simulation.yaml --seed=1 --threads=2 --progress=never --out=" + dir + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  ExpectSameFiles(dir, src, {}, /*max_pixel_diff=*/1);
  // And nothing shipped is missing from the regenerated set.
  for (const auto& e : fs::recursive_directory_iterator(src)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), src).string();
    if (rel == "detections.yaml" || rel == "README.md" || rel == "simulation.yaml" || rel == ".gitignore") continue;
    EXPECT_TRUE(fs::exists(fs::path(dir) / rel)) << rel;
  }
  fs::remove_all(dir);
}

TEST(Simulate, ConfigMistakesNameFileLineAndField) {
  const std::string dir = MakeTempDir("avs_sim_bad");
  std::string text;
  {
    std::ifstream in(WriteSmallConfig(dir));
    std::stringstream s;
    s << in.rdbuf();
    text = s.str();
  }
  const auto expect = [&](const std::string& from, const std::string& to, const std::string& field, const std::string& what) {
    std::string t = text;
    const size_t at = t.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    t.replace(at, from.size(), to);
    std::ofstream(dir + "/bad.yaml") << t;
    try {
      LoadSimulationConfig(dir + "/bad.yaml");
      FAIL() << "no error for " << to;
    } catch (const io::InputError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.yaml:"), std::string::npos) << e.what();
    }
  };
  expect("plan: \"1\"", "plan: \"9\"", "as_built.plan", "no plan '9'");
  expect("frames: 4", "frames: many", "frames", "expected");
  expect("fx: 450,", "fx: -450,", "cameras[0].intrinsics", "fx and fy must be positive");
  expect("name: right", "name: middle", "cameras[1].name", "unknown camera 'middle'");
  expect("supersample: 2", "supersample: 40", "render.supersample", "1 to 16");  // the field itself (issue 16)
  fs::remove_all(dir);
}

}  // namespace
}  // namespace avs::calib
