// Issue 16: observation files that are impossible are refused at load with file, line and field.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "calib/identify_input.h"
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

}  // namespace
}  // namespace avs
