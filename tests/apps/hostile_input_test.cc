// Issue 16 regression tests through the `avs` binary: bounded work, strict flags, inputs that are
// not regular files, foreign files not echoed, degenerate heads, nothing left behind on failure.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "cli.h"
#include "model/budget.h"
#include "model/io/head_file.h"
#include "model/io/plan_file.h"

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
  // 20000² and the largest size a file may give, 100000² (10^10 px an image).
  for (const char* size : {"[20000, 20000]", "[100000, 100000]"}) {
    std::string big = sim;
    for (size_t at; (at = big.find("image_size: [640, 480]")) != std::string::npos;)
      big.replace(at, 22, std::string("image_size: ") + size);
    { std::ofstream(dir + "/sim/simulation.yaml") << big; }
    ExpectRefused("simulate --sim_config " + dir + "/sim/simulation.yaml --out " + dir + "/out --progress never", "limits are");
    EXPECT_FALSE(std::filesystem::exists(dir + "/out"));
  }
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

// The issue's examples of work too large for the machine, each refused before any work with the
// estimate and the limit (model/budget.h), under the CLI tests' 8 GiB address-space limit: a
// regression would exhaust it and fail, not succeed slowly.
std::string HeadWithStudy(const std::string& dir, const std::string& name, const std::string& points,
                          const std::string& axes) {
  std::string head = ReadFile("datasets/heads/triclops.yaml");
  const std::string from = "  image_points: [[-0.2, 0.2]]\n";
  EXPECT_NE(head.find(from), std::string::npos);
  head.replace(head.find(from), from.size(), points);
  if (!axes.empty()) {
    const size_t a = head.find("  axes:\n"), f = head.find("  fixed:");
    EXPECT_TRUE(a != std::string::npos && f != std::string::npos);
    head.replace(a, head.find('\n', f) + 1 - a, axes);  // the axes and the fixed joints
  }
  const std::string path = dir + "/" + name;
  std::ofstream(path) << head;
  return path;
}

TEST(HostileInput, IssueExamplesOfHugeWorkAreRefusedWithTheEstimate) {
  const std::string dir = TempDir("hugework");
  const std::string plans = " --plans datasets/plans/triclops-table1.yaml --progress never";
  // A 1000 x 1000 image-point grid (10^6 points) at the shipped 0.5 deg steps.
  const std::string grid = HeadWithStudy(dir, "grid.yaml", "  image_grid: {u: [-0.2, 0.2, 1000], v: [-0.2, 0.2, 1000]}\n", "");
  ExpectRefused("design --head " + grid + plans, "1e+06 study point(s)");
  ExpectRefused("design --head " + grid + plans, "--allow_large");
  // A 10^9-point study: 1000 x 1000 image points at 1000 configurations.
  const std::string billion = HeadWithStudy(
      dir, "billion.yaml", "  image_grid: {u: [-0.2, 0.2, 1000], v: [-0.2, 0.2, 1000]}\n",
      "  axes:\n    - {name: vergence, joints: {verge_left: -1, verge_right: 1}, min: -44, max: 44, step: 0.0881}\n"
      "  fixed: {pan: 0, tilt: 0}\n");
  ExpectRefused("design --head " + billion + plans, "limits are");
  const CliResult r = RunAvs("design --head " + billion + plans);
  EXPECT_NE(r.output.find("1000 configurations x 1e+06 study point(s)"), std::string::npos) << r.output;
  // optimize's curve of 1000 points: 1000 re-optimisations of the grid.
  ExpectRefused("optimize --head datasets/heads/triclops.yaml --plans datasets/plans/triclops-optimize.yaml "
                "--requirement 6.5% --progress never --curve_points 1000",
                "limits are");
}

// `d: 1e307 in` is 2.5e308 mm, infinite once converted: refused at load through the CLI, naming
// the file, the line and the field (it used to be accepted and print inf).
TEST(HostileInput, LengthThatOverflowsOnUnitConversion) {
  const std::string dir = TempDir("inches");
  std::string head = ReadFile("datasets/heads/triclops.yaml");
  const std::string from = "joint: tilt,        theta: 0, d: -5.5,";
  ASSERT_NE(head.find(from), std::string::npos);
  head.replace(head.find(from), from.size(), "joint: tilt,        theta: 0, d: 1e307,");
  { std::ofstream(dir + "/head.yaml") << head; }
  for (const std::string& args : {std::string("kinematics --head ") + dir + "/head.yaml",
                                  "design --head " + dir + "/head.yaml --plans datasets/plans/triclops-table1.yaml --progress never"}) {
    const CliResult r = RunAvs(args);
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(dir + "/head.yaml:34: links[1].d: out of range"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("inf"), std::string::npos) << r.output;
  }
}

// Peak resident memory of one `avs` run (its own, from wait4), in bytes; output discarded.
double PeakRssBytes(const std::vector<std::string>& args) {
  std::vector<char*> argv{const_cast<char*>(AVS_BINARY)};
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1), ::dup2(null, 2);
    ::execv(AVS_BINARY, argv.data());
    ::_exit(127);
  }
  int status = 0;
  struct rusage ru {};
  EXPECT_EQ(::wait4(pid, &status, 0, &ru), pid);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << args[0];
  return double(ru.ru_maxrss) * 1024.0;  // Linux: kB
}

// model/budget.cc's memory estimate against what avs design really holds: the growth of its peak
// RSS between two grid sizes (the fixed start-up memory cancels) must be the growth of the
// estimate within a factor of 1.3, with and without Monte Carlo and --csv. The estimate assumed
// 300 bytes per record before the records became columnar: 6-8 times too much without --csv.
// --csv is streamed to its file (it held ~200 bytes a row): the same estimate holds with it.
TEST(HostileInput, MemoryEstimateOfDesignMatchesItsPeakRss) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "ASan's shadow and quarantine are not avs's memory";
#else
  const io::HeadFile hf = io::LoadHeadFile("datasets/heads/triclops.yaml");
  ASSERT_TRUE(hf.study);
  const size_t plans = io::LoadPlanFile("datasets/plans/triclops-table1.yaml", hf.head).plans.size();
  const std::string dir = TempDir("budgetrss");
  for (const int mc : {0, 20}) {
    for (const bool csv : {false, true}) {
      const double coarse = 1, fine = csv ? 0.5 : 0.25;  // deg; --csv is slow to format
      double estimate[2], rss[2];
      for (int i = 0; i < 2; ++i) {
        const double step = i ? fine : coarse;
        SweepDomain d = *hf.study;
        for (SweepAxis& a : d.axes) a.step = step * hf.units.angle.radians;
        estimate[i] = EstimateSweep(d, plans, mc, "the study").memory_bytes;
        std::vector<std::string> args{"design", "--head", "datasets/heads/triclops.yaml", "--plans",
                                      "datasets/plans/triclops-table1.yaml", "--progress", "never",
                                      "--mc_samples", std::to_string(mc), "--steps",
                                      "tilt=" + std::to_string(step) + ",vergence=" + std::to_string(step)};
        if (csv) args.insert(args.end(), {"--csv", dir + "/design.csv"});
        rss[i] = PeakRssBytes(args);
      }
      const double ratio = (estimate[1] - estimate[0]) / (rss[1] - rss[0]);
      EXPECT_GT(ratio, 1 / 1.3) << "mc " << mc << " csv " << csv << ": estimated " << estimate[1] - estimate[0]
                                << " B, measured " << rss[1] - rss[0] << " B";
      EXPECT_LT(ratio, 1.3) << "mc " << mc << " csv " << csv << ": estimated " << estimate[1] - estimate[0]
                            << " B, measured " << rss[1] - rss[0] << " B";
    }
  }
#endif
}

// OpenCV's own text never reaches the user. A manifest naming a malformed OpenCV XML camera file
// printed FileStorage's exception ("OpenCV(4.6.0) .../persistence.cpp:...: error: (-212:Parsing
// error) ..."); a YAML one that made OpenCV's parser abort the process (an empty key inside a
// matrix, tests/fuzz/seeds/camera_files/opencv-crash-*) is read by avs's reader. Both are one
// error naming the camera file.
TEST(HostileInput, OpenCvTextNeverReachesTheUser) {
  const std::string dir = TempDir("cvtext");
  for (const char* f : {"head.yaml", "target.yaml"})
    std::filesystem::copy_file(std::string("datasets/triclops-sim/") + f, dir + "/" + f);
  std::string manifest = ReadFile("datasets/triclops-sim/manifest.yaml");
  const size_t at = manifest.find("intrinsics: {fx: 905.2");
  ASSERT_NE(at, std::string::npos);
  manifest.replace(at, manifest.find('}', at) + 1 - at, "intrinsics: {file: left.camera}");
  { std::ofstream(dir + "/manifest.yaml") << manifest; }
  const std::string xml = "<?xml version=\"1.0\"?>\n<opencv_storage>\n<camera_matrix type_id=\"opencv-matrix\"><rows>3</rows>\n";
  const std::string yaml = ReadFile("tests/fuzz/seeds/camera_files/opencv-crash-empty-key-in-matrix.yaml");
  ASSERT_FALSE(yaml.empty());
  for (const std::string& text : {xml, yaml}) {
    { std::ofstream(dir + "/left.camera") << text; }
    const CliResult r = RunAvs("detect --dataset " + dir + " --progress never");
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(dir + "/left.camera:"), std::string::npos) << r.output;
    for (const char* raw : {"OpenCV(", "error: (-", "Assertion failed", "terminate called", "persistence"})
      EXPECT_EQ(r.output.find(raw), std::string::npos) << raw << "\n" << r.output;
  }
}

}  // namespace
}  // namespace avs::testing
