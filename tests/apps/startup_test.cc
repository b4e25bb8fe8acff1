// Start-up (issue 15): the avs executable does not depend on OpenCV, Ceres, libapriltag or
// GDAL; the commands that need them come from a module loaded only when one of them runs
// (apps/CMakeLists.txt, apps/main.cc), yet `avs help` lists every command. Timings are in
// docs/performance.md (measured, never asserted here).
#include <gtest/gtest.h>

#include <string>

#include "apps/cli.h"

namespace avs::testing {
namespace {

TEST(Startup, ExecutableDoesNotLinkTheHeavyLibraries) {
  const CliResult r = RunCommand("readelf -d " + std::string(AVS_BINARY));
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_NE(r.output.find("(NEEDED)"), std::string::npos) << r.output;
  for (const char* lib : {"libopencv", "libceres", "libapriltag", "libgdal", "libglog", "libcholmod", "libtbb"})
    EXPECT_EQ(r.output.find(lib), std::string::npos) << "avs needs " << lib << " at start-up:\n" << r.output;
}

TEST(Startup, HelpListsTheModulesCommandsWithoutLoadingIt) {
  // LD_DEBUG=files names every object the loader opens: the module is not among them.
  const CliResult r = RunCommand("LD_DEBUG=files " + std::string(AVS_BINARY) + " help");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* cmd : {"check", "design", "detect", "evaluate", "identify", "kinematics", "optimize", "simulate", "target"})
    EXPECT_NE(r.output.find("\n  " + std::string(cmd) + " "), std::string::npos) << cmd << " missing:\n" << r.output;
  EXPECT_EQ(r.output.find("avs-calib-commands"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("libopencv"), std::string::npos);
}

TEST(Startup, ModuleCommandsLoadAndParseTheirFlags) {
  CliResult r = RunAvs("identify --help");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("--loss"), std::string::npos) << r.output;     // a flag defined in the module
  EXPECT_NE(r.output.find("--dataset"), std::string::npos) << r.output;  // a shared flag (flags.cc)
  r = RunAvs("help detect");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("--detect_decimate"), std::string::npos) << r.output;
  r = RunAvs("identify --nonsense=1");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("not a flag of this command"), std::string::npos) << r.output;
  r = RunAvs("identfy");  // a typo of a module command is still suggested
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("did you mean identify"), std::string::npos) << r.output;
  r = RunAvs("identify");  // runs the module's command: a missing --dataset is bad input
  EXPECT_EQ(r.status, 2) << r.output;
}

}  // namespace
}  // namespace avs::testing
