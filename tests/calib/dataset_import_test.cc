// `avs dataset import` (calib/dataset_import.h): images of the shipped dataset re-laid out as a
// real capture would be, with a joint log, become a manifest avs loads with the same joints;
// every unmatched or ambiguous file is listed; a log without every joint is an error.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <opencv2/core.hpp>

#include "calib/camera_files.h"
#include "calib/dataset.h"
#include "calib/dataset_import.h"
#include "model/io/input_error.h"
#include "model/units.h"
#include "temp_dir.h"

namespace avs::calib {
namespace {
namespace fs = std::filesystem;

const std::string kShipped = std::string(AVS_SOURCE_DIR) + "/datasets/triclops-sim";

std::string Deg(double rad) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", RadToDeg(rad));
  return b;
}

bool Listed(const std::vector<std::string>& problems, const std::string& a, const std::string& b) {
  for (const std::string& p : problems)
    if (p.find(a) != std::string::npos && p.find(b) != std::string::npos) return true;
  return false;
}

DatasetImportOptions Options(const std::string& dir, const std::string& log) {
  DatasetImportOptions o;
  o.images_dir = dir + "/images";
  o.joints_path = log;
  o.head_path = kShipped + "/head.yaml";
  o.target_path = kShipped + "/target.yaml";
  o.manifest_path = dir + "/out/manifest.yaml";
  return o;
}

TEST(DatasetImport, PairsByNameListsWhatIsLeftOutAndLoads) {
  const Dataset src = LoadDataset(kShipped);
  const std::string dir = avs::testing::UniqueTempDir("dsimport");
  fs::create_directories(dir + "/images/left");
  fs::create_directories(dir + "/images/right");
  fs::create_directories(dir + "/out");
  // Frames 0-3 as left/<id>.png and right/<id>.png; frame 4 left only; a file naming no camera.
  for (int f = 0; f < 5; ++f)
    for (int c = 0; c < 2; ++c) {
      if (f == 4 && c == 1) continue;
      fs::copy_file(src.dir + "/" + src.frames[f].images[c],
                    dir + "/images/" + (c ? "right/" : "left/") + src.frames[f].id + ".png");
    }
  fs::copy_file(src.dir + "/" + src.frames[0].images[0], dir + "/images/notes.png");
  // The log: frames 0, 1, 2, 4 (3 has images but no reading) and one reading with no images.
  std::ofstream csv(dir + "/joints.csv");
  csv << "# pan-tilt-vergence readings\nid,pan[deg],tilt[deg],verge_left[deg],verge_right[deg]\n";
  for (int f : {0, 1, 2, 4}) {
    const Eigen::VectorXd& q = src.frames[f].joints;
    csv << src.frames[f].id << "," << Deg(q[0]) << "," << Deg(q[1]) << "," << Deg(q[2]) << "," << Deg(q[3]) << "\n";
  }
  csv << "z99,0,0,0,0\n";
  csv.close();
  DatasetImportOptions o = Options(dir, dir + "/joints.csv");
  o.intrinsics_files["left"] = dir + "/left.yaml";
  std::ofstream(dir + "/left.yaml") << FormatCameraFile(CameraFileFormat::kOpenCv, {CameraFileEntry{"left", *src.intrinsics[0], {}}});
  const DatasetImportResult r = ImportDataset(o);
  EXPECT_EQ(r.frames, 3);
  EXPECT_TRUE(Listed(r.problems, "notes.png", "names no camera"));
  EXPECT_TRUE(Listed(r.problems, "f003.png", "no joint reading with id 'f003'"));
  EXPECT_TRUE(Listed(r.problems, "'f004' has no image of camera 'right'", "joints.csv:6"));
  EXPECT_TRUE(Listed(r.problems, "'z99' has no image of camera 'left'", "joints.csv:7"));
  EXPECT_EQ(r.problems.size(), 6u);  // f003 left + right, notes, f004, z99 left + right
  std::ofstream(o.manifest_path) << r.manifest;
  const Dataset d = LoadDataset(o.manifest_path);
  ASSERT_EQ(d.frames.size(), 3u);
  for (int f = 0; f < 3; ++f) {
    EXPECT_EQ(d.frames[f].id, src.frames[f].id);
    EXPECT_LT((d.frames[f].joints - src.frames[f].joints).norm(), 1e-14);
    EXPECT_TRUE(fs::exists(d.dir + "/" + d.frames[f].images[1]));
  }
  EXPECT_EQ(d.image_size[0][0], 640);
  ASSERT_TRUE(d.intrinsics[0]);
  EXPECT_EQ(d.intrinsics[0]->fx, src.intrinsics[0]->fx);
  fs::remove_all(dir);
}

TEST(DatasetImport, PairsByTimestampAndListsAmbiguity) {
  const Dataset src = LoadDataset(kShipped);
  const std::string dir = avs::testing::UniqueTempDir("dsimport-time");
  fs::create_directories(dir + "/images");
  fs::create_directories(dir + "/out");
  // Images stamped 100.00, 101.00, 102.00 s (right 3 ms later); readings 4 ms before each, and a
  // second reading near 102 that makes that frame ambiguous.
  for (int f = 0; f < 3; ++f)
    for (int c = 0; c < 2; ++c)
      fs::copy_file(src.dir + "/" + src.frames[f].images[c],
                    dir + "/images/" + (c ? "right_" : "left_") + std::to_string(100 + f) + (c ? ".003" : ".000") + ".png");
  std::ofstream log(dir + "/joints.yaml");
  log << std::setprecision(17) << "units: {length: mm, angle: rad}\nframes:\n";
  for (int f = 0; f < 3; ++f) {
    const Eigen::VectorXd& q = src.frames[f].joints;
    log << "  - {time: " << 100 + f - 0.004 << ", joints: {pan: " << q[0] << ", tilt: " << q[1]
        << ", verge_left: " << q[2] << ", verge_right: " << q[3] << "}}\n";
  }
  log << "  - {time: 102.008, joints: {pan: 0, tilt: 0, verge_left: 0, verge_right: 0}}\n";
  log.close();
  DatasetImportOptions o = Options(dir, dir + "/joints.yaml");
  EXPECT_THROW(ImportDataset(o), std::invalid_argument);  // no --max_time_offset
  o.max_time_offset = 0.01;
  const DatasetImportResult r = ImportDataset(o);
  EXPECT_EQ(r.frames, 2);
  EXPECT_TRUE(Listed(r.problems, "left_102.000.png", "ambiguous"));
  EXPECT_TRUE(Listed(r.problems, "right_102.003.png", "ambiguous"));
  std::ofstream(o.manifest_path) << r.manifest;
  const Dataset d = LoadDataset(o.manifest_path);
  ASSERT_EQ(d.frames.size(), 2u);
  EXPECT_LT((d.frames[1].joints - src.frames[1].joints).norm(), 1e-12);
  fs::remove_all(dir);
}

TEST(DatasetImport, LogWithMissingJointsIsAnError) {
  const std::string dir = avs::testing::UniqueTempDir("dsimport-bad");
  fs::create_directories(dir + "/images");
  std::ofstream(dir + "/joints.csv") << "id,pan[deg],tilt[deg],verge_left[deg]\nf000,0,0,0\n";
  try {
    ImportDataset(Options(dir, dir + "/joints.csv"));
    ADD_FAILURE() << "no error";
  } catch (const io::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(dir + "/joints.csv:1: header: missing joint(s) verge_right"), std::string::npos) << m;
  }
  std::ofstream(dir + "/joints.yaml") << "units: {length: mm, angle: deg}\nframes:\n"
                                         "  - {id: a, joints: {pan: 0, tilt: 0, verge_left: 0, verge_right: 0}}\n"
                                         "  - {id: b, joints: {pan: 0, tilt: 0}}\n";
  try {
    ImportDataset(Options(dir, dir + "/joints.yaml"));
    ADD_FAILURE() << "no error";
  } catch (const io::InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.line(), 4) << m;
    EXPECT_NE(m.find("reading 'b': missing joint(s) verge_left, verge_right"), std::string::npos) << m;
  }
  std::ofstream(dir + "/joints.csv") << "id,pan[deg],tilt[mm],verge_left[deg],verge_right[deg]\n";
  EXPECT_THROW(ImportDataset(Options(dir, dir + "/joints.csv")), io::InputError);  // mm for a revolute joint
  fs::remove_all(dir);
}

}  // namespace
}  // namespace avs::calib
