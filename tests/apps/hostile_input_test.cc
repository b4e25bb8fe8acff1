// Issue 16 regression tests through the `avs` binary: bounded work, strict flags, inputs that are
// not regular files, foreign files not echoed, degenerate heads, nothing left behind on failure.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "cli.h"

namespace avs::testing {
namespace {

const std::string kDesign = "design --head datasets/heads/triclops.yaml --plans datasets/plans/triclops-table1.yaml --progress never ";

void ExpectRefused(const std::string& args, const std::string& what) {
  const CliResult r = RunAvs(args);
  EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
  EXPECT_NE(r.output.find(what), std::string::npos) << args << "\n" << r.output;
}

TEST(HostileInput, GridsBeyondTheBudgetAreRefusedBeforeWork) {
  ExpectRefused(kDesign + "--steps tilt=1e-5", "--allow_large");
  ExpectRefused(kDesign + "--steps tilt=1e-7,vergence=1e-7", "limits are");
  ExpectRefused(kDesign + "--path_steps 1000000000", "limits are");
  ExpectRefused(kDesign + "--mc_samples 100000000", "limits are");
  ExpectRefused(kDesign + "--steps tilt=1e-300", "beyond any machine");  // was UB: an empty axis indexed at -1
}

TEST(HostileInput, EnumeratedAndRepeatedFlagValues) {
  ExpectRefused(kDesign + "--progress=sometimes", "--progress: expected auto, always or never");
}

// Every key=value list flag goes through one parser (apps/flags.h ParseKeyValueFlag): a key given
// twice is refused naming both items, never "the first (or last) wins".
TEST(HostileInput, RepeatedKeysInListFlagsAreRefusedNamingBoth) {
  ExpectRefused("kinematics --head datasets/heads/triclops.yaml --joints=pan=1,pan=2",
                "--joints: 'pan' is given twice: 'pan=1' (item 1) and 'pan=2' (item 2)");
  ExpectRefused(kDesign + "--steps tilt=1,vergence=2,tilt=2",
                "--steps: 'tilt' is given twice: 'tilt=1' (item 1) and 'tilt=2' (item 3)");
  ExpectRefused("optimize --head datasets/heads/triclops.yaml --plans datasets/plans/triclops-optimize.yaml "
                "--requirement 6.5% --progress never "
                "--optimize_steps tilt=4,tilt=8",
                "--optimize_steps: 'tilt' is given twice: 'tilt=4' (item 1) and 'tilt=8' (item 2)");
  ExpectRefused("optimize --head datasets/heads/triclops.yaml --plans datasets/plans/triclops-optimize.yaml "
                "--requirement 6.5% --progress never "
                "--round_steps angle=0.01,length=0.001,angle=0.1",
                "--round_steps: 'angle' is given twice");
  ExpectRefused("dataset import --images x --joints x.csv --head x.yaml --target t.yaml --out m.yaml "
                "--intrinsics left=a.yaml,right=b.yaml,left=c.yaml",
                "--intrinsics: 'left' is given twice: 'left=a.yaml' (item 1) and 'left=c.yaml' (item 3)");
  ExpectRefused(kDesign + "--steps tilt", "--steps: expected axis=step, got 'tilt'");
  ExpectRefused(kDesign + "--steps =1", "--steps: expected axis=step, got '=1'");
  // identify parses --joint_noise once the head is known: an observations file beside a head.
  const std::string dir = TempDir("jointnoise");
  std::filesystem::copy_file("datasets/heads/triclops.yaml", dir + "/head.yaml");
  std::filesystem::copy_file("tests/fuzz/seeds/observations.yaml", dir + "/obs.yaml");
  ExpectRefused("identify --dataset " + dir + "/obs.yaml --out " + dir + "/as_built.yaml --progress never "
                "--joint_noise pan=0.01,tilt=0.01,verge_left=0.01,verge_right=0.01,pan=0.02",
                "--joint_noise: 'pan' is given twice: 'pan=0.01' (item 1) and 'pan=0.02' (item 5)");
  ExpectRefused("identify --dataset " + dir + "/obs.yaml --out " + dir + "/as_built.yaml --progress never "
                "--joint_noise pan=0x1p-7,tilt=0.01,verge_left=0.01,verge_right=0.01",
                "--joint_noise: expected a positive number, got '0x1p-7'");
  EXPECT_FALSE(std::filesystem::exists(dir + "/as_built.yaml"));
}

// Every CLI test runs under the address-space budget of tests/apps/cli.h (8 GiB): a regression in
// the resource bounds fails its test instead of taking the shared machine down.
TEST(HostileInput, CliTestsRunUnderAMemoryBudget) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "no address-space limit under ASan (its shadow memory reserves terabytes)";
#else
  EXPECT_EQ(RunCommand("ulimit -v").output, "8388608\n");
  const CliResult big = RunCommand("python3 -c 'b = bytearray(9 << 30)'");  // 9 GiB
  EXPECT_NE(big.status, 0);
  EXPECT_NE(big.output.find("MemoryError"), std::string::npos) << big.output;
#endif
}

TEST(HostileInput, InputsThatAreNotRegularFiles) {
  const std::string dir = TempDir("notfile");
  const std::string fifo = dir + "/head.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  ExpectRefused("kinematics --head " + fifo, "not a regular file (a FIFO)");  // blocked forever before
  ExpectRefused("kinematics --head " + dir, "not a regular file (a directory)");
  ExpectRefused("kinematics --head /dev/zero", "not a regular file (a character device)");
}

TEST(HostileInput, ForeignFileIsNotEchoed) {
  const std::string dir = TempDir("passwd");
  {
    std::ofstream f(dir + "/passwd");
    for (int i = 0; i < 50; ++i) f << "user" << i << ":x:" << i << ":" << i << ":User:/home/u" << i << ":/usr/sbin/nologin\n";
  }
  const CliResult r = RunAvs("kinematics --head " + dir + "/passwd");
  EXPECT_EQ(r.status, 2);
  EXPECT_LT(r.output.size(), 300u) << r.output;
}

TEST(HostileInput, DesignNeedsTwoCameras) {
  const std::string dir = TempDir("onecam");
  std::string head = ReadFile("datasets/heads/triclops.yaml");
  const size_t right = head.find("  - name: right");
  const size_t study = head.find("\nstudy:");
  ASSERT_NE(right, std::string::npos);
  ASSERT_NE(study, std::string::npos);
  head.erase(right, study - right + 1);
  { std::ofstream(dir + "/one.yaml") << head; }
  ExpectRefused("design --head " + dir + "/one.yaml --plans datasets/plans/triclops-table1.yaml --progress never",
                "at least 2 cameras");
}

TEST(HostileInput, SimulationOfHugeImagesIsRefusedAndWritesNothing) {
  const std::string dir = TempDir("bigsim");
  for (const char* d : {"heads", "targets", "plans"})
    std::filesystem::copy(std::string("datasets/") + d, dir + "/" + d, std::filesystem::copy_options::recursive);
  std::filesystem::create_directories(dir + "/sim");
  std::string sim = ReadFile("datasets/triclops-sim/simulation.yaml");
  for (size_t at; (at = sim.find("image_size: [640, 480]")) != std::string::npos;)
    sim.replace(at, 22, "image_size: [20000, 20000]");
  { std::ofstream(dir + "/sim/simulation.yaml") << sim; }
  ExpectRefused("simulate --sim_config " + dir + "/sim/simulation.yaml --out " + dir + "/out --progress never", "limits are");
  EXPECT_FALSE(std::filesystem::exists(dir + "/out"));
}

TEST(HostileInput, TargetFirstIdNearIntMax) {
  const std::string dir = TempDir("firstid");
  for (const char* id : {"2147483600", "4294967296"}) {
    std::string t = ReadFile("datasets/targets/triclops-6x8.yaml");
    t.replace(t.find("first_id: 0"), 11, std::string("first_id: ") + id);
    { std::ofstream(dir + "/t.yaml") << t; }
    const CliResult r = RunAvs("target --target " + dir + "/t.yaml --out " + dir + "/board.svg");
    EXPECT_EQ(r.status, 2) << id << "\n" << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir + "/board.svg"));
  }
}

// A cache is keyed on what it was computed from: a manifest whose image sizes disagree with the
// images is not accepted on the strength of the cache.
TEST(HostileInput, DetectionCacheIsNotReusedForAnotherImageSize) {
  const std::string dir = TempDir("cache");
  std::filesystem::copy("datasets/triclops-sim", dir + "/ds", std::filesystem::copy_options::recursive);
  const CliResult first = RunAvs("detect --dataset " + dir + "/ds --progress never");
  ASSERT_EQ(first.status, 0) << first.output;
  std::string manifest = ReadFile(dir + "/ds/manifest.yaml");
  const size_t at = manifest.find("image_size: [640, 480]");
  ASSERT_NE(at, std::string::npos);
  manifest.replace(at, 22, "image_size: [320, 240]");
  { std::ofstream(dir + "/ds/manifest.yaml") << manifest; }
  const CliResult second = RunAvs("detect --dataset " + dir + "/ds --progress never");
  EXPECT_NE(second.output.find("45 from the cache, 45 skipped"), std::string::npos) << second.output;
  EXPECT_NE(second.output.find("wrong size"), std::string::npos) << second.output;
}


// Two cameras whose centres and rays coincide (the right camera moved onto the left one's link
// and mount): nothing can be triangulated; an error saying why, exit 2, never "plan 1 0.00 %".
// (Parallel optical axes: DesignCli.ParallelRigImagePointIsAnErrorNamingTheRemedy.)
TEST(HostileInput, DesignWithCoincidentCamerasIsAnError) {
  const std::string dir = TempDir("coincident");
  std::string head = ReadFile("datasets/heads/triclops.yaml");
  const size_t at = head.find("link: \"3R\"");
  ASSERT_NE(at, std::string::npos);
  head.replace(at, 10, "link: \"3L\"");
  { std::ofstream(dir + "/twin.yaml") << head; }
  const CliResult r = RunAvs("design --head " + dir + "/twin.yaml --plans datasets/plans/triclops-table1.yaml "
                             "--progress never --mc_samples 0 --steps tilt=8,vergence=8");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("nothing evaluated"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("coincide"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("0.00 %"), std::string::npos) << r.output;
}

// A tiny optimisation grid step: refused before any work (it was undefined behaviour: an empty
// axis indexed at -1), like --steps tilt=1e-300.
TEST(HostileInput, OptimizeStepsOfOneE300AreRefused) {
  ExpectRefused("optimize --head datasets/heads/triclops.yaml --plans datasets/plans/triclops-optimize.yaml "
                "--steps tilt=4,vergence=4 --optimize_steps tilt=1e-300 --requirement 6.5% --curve_points 0 --mode paper "
                "--progress never",
                "beyond any machine");
}


// The same in a head file's own study (a step of 1e-300: refused before any work), and a tiny
// joint coefficient, which used to reach the same undefined behaviour and is a valid study.
TEST(HostileInput, HeadStudyWithTinyStepOrCoefficient) {
  const std::string dir = TempDir("tinystep");
  const std::string head = ReadFile("datasets/heads/triclops.yaml");
  std::string step = head, coefficient = head;
  const std::string axis = "{name: tilt, joints: {tilt: 1}, step: 0.5}";
  ASSERT_NE(step.find(axis), std::string::npos);
  step.replace(step.find(axis), axis.size(), "{name: tilt, joints: {tilt: 1}, step: 1e-300}");
  const std::string joints = "joints: {verge_left: -1, verge_right: 1}";
  ASSERT_NE(coefficient.find(joints), std::string::npos);
  coefficient.replace(coefficient.find(joints), joints.size(), "joints: {verge_left: -1e-300, verge_right: 1}");
  { std::ofstream(dir + "/step.yaml") << step; }
  { std::ofstream(dir + "/coefficient.yaml") << coefficient; }
  ExpectRefused("design --head " + dir + "/step.yaml --plans datasets/plans/triclops-table1.yaml --progress never",
                "beyond any machine");
  const CliResult r = RunAvs("design --head " + dir + "/coefficient.yaml --plans datasets/plans/triclops-table1.yaml "
                             "--progress never --mc_samples 0 --steps tilt=8,vergence=8");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("lowest paper max error"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace avs::testing
