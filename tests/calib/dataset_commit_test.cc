// Issue 16: `avs simulate` over an existing dataset is all or nothing (model/io/atomic_file.h
// FolderCommit). The inputs live inside the folder being replaced (simulation.yaml, head.yaml,
// target.yaml, a note); a SIGTERM or SIGKILL at any moment leaves the old dataset or the new one,
// readable, with every input in place.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "calib/dataset.h"
#include "calib/simulate.h"
#include "model/io/atomic_file.h"
#include "model/io/input_error.h"

namespace avs::calib {
namespace {

namespace fs = std::filesystem;

std::string Read(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A small simulation whose head, target and simulation file are inside the dataset folder.
std::string MakeDataset(const std::string& root) {
  fs::remove_all(root);
  const std::string ds = root + "/ds";
  fs::create_directories(ds);
  const std::string src = AVS_SOURCE_DIR;
  fs::copy_file(src + "/datasets/heads/triclops.yaml", ds + "/head.yaml");
  fs::copy_file(src + "/datasets/targets/triclops-6x8.yaml", ds + "/target.yaml");
  std::string sim = Read(src + "/datasets/triclops-sim/simulation.yaml");
  auto replace = [&](const std::string& from, const std::string& to) {
    const size_t at = sim.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    sim.replace(at, from.size(), to);
  };
  replace("../heads/triclops.yaml", "head.yaml");
  replace("../targets/triclops-6x8.yaml", "target.yaml");
  replace("../plans/triclops-table1.yaml", src + "/datasets/plans/triclops-table1.yaml");
  replace("frames: 45", "frames: 6");
  replace("candidates: 200000", "candidates: 4000");
  replace("supersample: 4", "supersample: 1");
  { std::ofstream(ds + "/simulation.yaml") << sim; }
  { std::ofstream(ds + "/NOTES.txt") << "kept across simulations\n"; }
  return ds;
}

size_t HiddenEntries(const std::string& root) {
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(root)) n += e.path().filename().string().rfind(".ds.new.", 0) == 0;
  return n;
}

TEST(DatasetCommit, SimulateOverADatasetWhoseInputsLiveInIt) {
  const std::string root = "/tmp/avs-swap-" + std::to_string(::getpid());
  const std::string ds = MakeDataset(root);
  const std::string head = Read(ds + "/head.yaml"), sim = Read(ds + "/simulation.yaml");
  const SimulationConfig c = LoadSimulationConfig(ds + "/simulation.yaml");
  Simulate(c, 1, ds, 1);
  // An image the next dataset does not have: must not stay beside it.
  { std::ofstream(ds + "/images/f099-left.png") << "old"; }
  std::string manifest = Read(ds + "/manifest.yaml");
  manifest.replace(manifest.find("images/f005-left.png"), 20, "images/f099-left.png");
  { std::ofstream(ds + "/manifest.yaml") << manifest; }
  const SimulationResult r = Simulate(LoadSimulationConfig(ds + "/simulation.yaml"), 2, ds, 1);
  EXPECT_EQ(Read(ds + "/head.yaml"), head);
  EXPECT_EQ(Read(ds + "/simulation.yaml"), sim);
  EXPECT_EQ(Read(ds + "/NOTES.txt"), "kept across simulations\n");
  EXPECT_FALSE(fs::exists(ds + "/images/f099-left.png"));
  EXPECT_EQ(HiddenEntries(root), 0u);
  const Dataset d = LoadDataset(ds);
  EXPECT_EQ(d.frames.size(), 6u);
  for (size_t f = 0; f < d.frames.size(); ++f)
    for (int cam = 0; cam < 2; ++cam) EXPECT_TRUE(fs::exists(d.ImagePath(static_cast<int>(f), cam))) << d.ImagePath(static_cast<int>(f), cam);
  fs::remove_all(root);
}

TEST(DatasetCommit, AnInputInTheFolderIsNeverOverwrittenWithOtherBytes) {
  const std::string root = "/tmp/avs-swap-input-" + std::to_string(::getpid());
  fs::remove_all(root);
  fs::create_directories(root + "/out");
  { std::ofstream(root + "/out/a.txt") << "input"; }
  {
    io::FolderCommit commit(root + "/out", {root + "/out/a.txt"});
    EXPECT_THROW(commit.Stage("a.txt", "other"), io::IoError);
    commit.Stage("a.txt", "input");  // its own bytes: fine
    commit.Stage("b.txt", "new");
    commit.Commit({"a.txt"});        // an input is kept even when asked to drop it
  }
  EXPECT_EQ(Read(root + "/out/a.txt"), "input");
  EXPECT_EQ(Read(root + "/out/b.txt"), "new");
  {
    io::FolderCommit abandoned(root + "/out", {});
    abandoned.Stage("images/c.txt", "never committed");
  }
  EXPECT_FALSE(fs::exists(root + "/out/images"));
  EXPECT_EQ(std::distance(fs::directory_iterator(root), fs::directory_iterator()), 1);  // only out/: no staging folder
  fs::remove_all(root);
}

// Kills `avs simulate`'s library call in a child at times spread over its whole run (image
// rendering, staging, the swap, the removal of the old folder). About 40 s: labelled slow.
TEST(DatasetCommit, KillAtAnyMomentLeavesTheOldOrTheNewDatasetSlow) {
  const std::string root = "/tmp/avs-swap-kill-" + std::to_string(::getpid());
  const std::string ds = MakeDataset(root);
  Simulate(LoadSimulationConfig(ds + "/simulation.yaml"), 1, ds, 1);
  const std::string old_manifest = Read(ds + "/manifest.yaml");
  const std::string snapshot = root + "/snapshot";
  fs::copy(ds, snapshot, fs::copy_options::recursive);
  // The new dataset, uninterrupted, for its manifest and duration.
  const auto t0 = std::chrono::steady_clock::now();
  Simulate(LoadSimulationConfig(ds + "/simulation.yaml"), 2, ds, 1);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string new_manifest = Read(ds + "/manifest.yaml");
  ASSERT_NE(old_manifest, new_manifest);
  int saw_old = 0, saw_new = 0;
  for (int sig : {SIGTERM, SIGKILL}) {
    for (int k = 0; k <= 10; ++k) {
      fs::remove_all(ds);
      fs::copy(snapshot, ds, fs::copy_options::recursive);
      const pid_t child = ::fork();
      ASSERT_GE(child, 0);
      if (child == 0) {
        try {
          Simulate(LoadSimulationConfig(ds + "/simulation.yaml"), 2, ds, 1);
        } catch (...) {
          ::_exit(3);
        }
        ::_exit(0);
      }
      // k = 10: no signal (the run completes; under load a child may take longer than the
      // uninterrupted run did, so a late signal alone does not promise a new dataset).
      std::this_thread::sleep_for(std::chrono::duration<double>(seconds * k / 10));
      if (k < 10) ::kill(child, sig);
      int status = 0;
      ::waitpid(child, &status, 0);
      ASSERT_FALSE(WIFEXITED(status) && WEXITSTATUS(status) == 3) << "the simulation failed by itself";
      SCOPED_TRACE("signal " + std::to_string(sig) + " after " + std::to_string(k) + "/10 of the run");
      const std::string m = Read(ds + "/manifest.yaml");
      ASSERT_TRUE(m == old_manifest || m == new_manifest) << "signal " << sig << " at " << k << "/10: a mixed manifest";
      (m == old_manifest ? saw_old : saw_new)++;
      const Dataset d = LoadDataset(ds);  // readable, every image there
      for (size_t f = 0; f < d.frames.size(); ++f)
        for (int cam = 0; cam < 2; ++cam) ASSERT_TRUE(fs::is_regular_file(d.ImagePath(static_cast<int>(f), cam))) << d.ImagePath(static_cast<int>(f), cam);
      EXPECT_EQ(Read(ds + "/simulation.yaml"), Read(snapshot + "/simulation.yaml"));
      EXPECT_EQ(Read(ds + "/NOTES.txt"), "kept across simulations\n");
      if (sig == SIGTERM) {
        EXPECT_EQ(HiddenEntries(root), 0u) << "SIGTERM left a staging folder";
      }
      for (const auto& e : fs::directory_iterator(root))  // SIGKILL may leave it: deletable junk
        if (e.path().filename().string().rfind(".ds.new.", 0) == 0) fs::remove_all(e.path());
    }
  }
  EXPECT_GT(saw_old, 0);
  EXPECT_GT(saw_new, 0);
  fs::remove_all(root);
}

}  // namespace
}  // namespace avs::calib
