// Issue 16: observation files that are impossible are refused at load with file, line and field.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "calib/identify.h"
#include "calib/identify_input.h"
#include "calib/identify_report.h"
#include "identify_synthetic.h"
#include "model/io/head_file.h"
#include "model/io/input_error.h"

namespace avs {
namespace {

std::string Seed() {
  std::ifstream in(std::string(AVS_SOURCE_DIR) + "/tests/fuzz/seeds/observations.yaml");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void ExpectObservationsError(const std::string& from, const std::string& to, const std::string& field) {
  const std::string dir = "/tmp/avs-obs-" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(std::string(AVS_SOURCE_DIR) + "/datasets/heads/triclops.yaml", dir + "/head.yaml",
                             std::filesystem::copy_options::overwrite_existing);
  std::string text = Seed();
  const size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  { std::ofstream(dir + "/obs.yaml") << text; }
  try {
    LoadCaptureForIdentification(dir + "/obs.yaml", calib::DetectOptions{});
    FAIL() << "accepted: " << to;
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
  }
}

TEST(HostileObservations, SeedLoads) {
  const std::string dir = "/tmp/avs-obs-ok-" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(std::string(AVS_SOURCE_DIR) + "/datasets/heads/triclops.yaml", dir + "/head.yaml",
                             std::filesystem::copy_options::overwrite_existing);
  { std::ofstream(dir + "/obs.yaml") << Seed(); }
  EXPECT_EQ(LoadCaptureForIdentification(dir + "/obs.yaml", calib::DetectOptions{})->data.observations.size(), 3u);
}
TEST(HostileObservations, CameraWidthZeroOrNegative) {
  ExpectObservationsError("\"left\": {width: 640", "\"left\": {width: 0", "cameras.left.width");
  ExpectObservationsError("\"left\": {width: 640", "\"left\": {width: -640", "cameras.left.width");
}
TEST(HostileObservations, CornerIndexAndTag) {
  ExpectObservationsError("[0, \"left\", 0, 0,", "[0, \"left\", 0, 99,", "observations[0][3]");
  ExpectObservationsError("[0, \"left\", 0, 0,", "[0, \"left\", -7, 0,", "observations[0][2]");
}
TEST(HostileObservations, DuplicateFrameId) {
  ExpectObservationsError("{id: \"f001\"", "{id: \"f000\"", "frames[1].id");
}
TEST(HostileObservations, ImpossibleLength) {
  ExpectObservationsError("[0, \"right\", 1, 3, 40,", "[0, \"right\", 1, 3, 1e307,", "observations[1][4]");
}

// Issue 16: 40 % of the corners moved by 5-50 px. The robust fit holds, but the headline RMS alone
// does not say that the data are bad: a warning names the share and the threshold (20 %,
// kDownWeightedShareWarning), in the result, the report and the JSON. 5 % moved: no warning.
TEST(HostileIdentify, LargeShareOfDownWeightedCornersIsWarned) {
  static const io::HeadFile triclops = io::LoadHeadFile(std::string(AVS_SOURCE_DIR) + "/datasets/heads/triclops.yaml");
  for (const double share : {0.05, 0.40}) {
    testing::SyntheticOptions so;
    so.seed = 31;
    so.frames = 30;
    so.outlier_fraction = share;
    so.outlier_min_px = 5, so.outlier_max_px = 50;
    const testing::SyntheticCapture cap = testing::MakeSyntheticCapture(triclops.head, so);
    const IdentificationResult r = IdentifyHead(cap.data, IdentifyOptions{});
    std::string warning;
    for (const std::string& w : r.warnings)
      if (w.find("down-weighted by the robust loss") != std::string::npos) warning = w;
    const double flagged = static_cast<double>(r.down_weighted.size()) / r.num_corners;
    std::printf("%.0f %% moved: %.1f %% down-weighted, RMS %.2f -> %.2f px%s\n", 100 * share, 100 * flagged, r.rms_before,
                r.rms_after, warning.empty() ? "" : ", warned");
    if (share < kDownWeightedShareWarning) {
      EXPECT_LT(flagged, kDownWeightedShareWarning);
      EXPECT_EQ(warning, "");
      continue;
    }
    EXPECT_GT(flagged, kDownWeightedShareWarning);
    ASSERT_NE(warning, "");
    EXPECT_NE(warning.find("more than the 20 % at which avs warns"), std::string::npos) << warning;
    ReportContext ctx;
    ctx.head = &triclops.head;
    ctx.units = triclops.units;
    const std::string report = FormatIdentificationReport(r, cap.data, ctx);
    EXPECT_NE(report.find("warning: " + warning), std::string::npos);
    EXPECT_NE(report.find("a warning above 20 %"), std::string::npos);
    EXPECT_NE(FormatIdentificationJson(r, cap.data, ctx).find("more than the 20 %"), std::string::npos);
  }
}

}  // namespace
}  // namespace avs
