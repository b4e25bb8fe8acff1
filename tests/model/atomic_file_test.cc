// The output-commit step (model/io/atomic_file.h): every output or none, unique temporary names,
// cleanup on signals.
#include "model/io/atomic_file.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "model/io/input_error.h"

namespace avs::io {
namespace {

namespace fs = std::filesystem;

std::string Dir(const std::string& name) {
  const std::string d = "/tmp/avs-atomic-" + name + "-" + std::to_string(::getpid());
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
size_t Entries(const std::string& d) {
  size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(d)) n += e.is_regular_file();
  return n;
}
std::string Read(const std::string& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(OutputSet, FailureBeforeCommitLeavesNothingBehind) {
  const std::string d = Dir("fail");
  {
    OutputSet out;
    out.Stage(d + "/design.json", "{}");
    out.Stage(d + "/sub/design.csv", "a,b\n");
    // The command fails here (non-convergence, a later error): the destructor cleans up.
  }
  EXPECT_EQ(Entries(d), 0u);
}

TEST(OutputSet, CommitWritesEveryOutput) {
  const std::string d = Dir("commit");
  OutputSet out;
  out.Stage(d + "/a.json", "A");
  out.Stage(d + "/b.csv", "B");
  EXPECT_EQ(out.Commit().size(), 2u);
  EXPECT_EQ(Read(d + "/a.json"), "A");
  EXPECT_EQ(Read(d + "/b.csv"), "B");
  EXPECT_EQ(Entries(d), 2u);
}

// A streamed output (design --csv) is the concatenation of its pieces, small ones buffered and
// pieces larger than the 1 MiB buffer written as they are; a writer that throws leaves nothing.
TEST(OutputSet, StreamedOutputIsItsPiecesInOrder) {
  const std::string d = Dir("stream");
  std::string expected;
  {
    OutputSet out;
    out.StageStreamed(d + "/big.csv", [&](const TextSink& append) {
      for (int i = 0; i < 200000; ++i) {
        const std::string row = std::to_string(i) + ",row\n";
        expected += row;
        append(row);
      }
      const std::string large(3 << 20, 'x');  // larger than the buffer
      expected += large;
      append(large);
      expected += "end\n";
      append("end\n");
    });
    out.Commit();
  }
  EXPECT_EQ(Read(d + "/big.csv"), expected);
  {
    OutputSet out;
    EXPECT_THROW(out.StageStreamed(d + "/failed.csv",
                                   [](const TextSink& append) {
                                     append(std::string(2 << 20, 'y'));
                                     throw std::runtime_error("the sweep failed");
                                   }),
                 std::runtime_error);
  }
  EXPECT_EQ(Entries(d), 1u);  // big.csv only: no temporary, no failed.csv
}

TEST(OutputSet, ChecksEveryPathBeforeAnyWrite) {
  const std::string d = Dir("check");
  { std::ofstream(d + "/input.yaml") << "x"; }
  OutputSet out({d + "/input.yaml"});
  EXPECT_THROW(out.Check(d + "/input.yaml"), IoError);         // an input
  EXPECT_THROW(out.Check(d), IoError);                          // a folder
  EXPECT_THROW(out.Check(d + "/input.yaml/x.json"), IoError);   // under a file
  EXPECT_NO_THROW(out.Check(d + "/new/x.json"));
  EXPECT_EQ(Entries(d), 1u);
}

TEST(OutputSet, SymlinkIsReplacedByAFileAndItsTargetLeftAlone) {
  const std::string d = Dir("link");
  { std::ofstream(d + "/target.txt") << "old"; }
  fs::create_symlink(d + "/target.txt", d + "/link.txt");
  WriteFileAtomically(d + "/link.txt", "new");
  EXPECT_FALSE(fs::is_symlink(d + "/link.txt"));
  EXPECT_EQ(Read(d + "/link.txt"), "new");
  EXPECT_EQ(Read(d + "/target.txt"), "old");
}

TEST(OutputSet, TemporaryNamesAreUnique) {
  std::set<std::string> names;
  for (int i = 0; i < 1000; ++i) {
    int slot = -1;
    names.insert(NewTemporaryPath("/tmp/x.json", &slot));
    ReleaseTemporary(slot);
  }
  EXPECT_EQ(names.size(), 1000u);
}

// A signal between staging and commit removes the temporary files (the issue saw
// "<out>.tmp.<pid>" left behind in 16 of 16 runs).
TEST(OutputSet, SigtermRemovesStagedTemporaries) {
  for (int sig : {SIGTERM, SIGINT}) {
    const std::string d = Dir("signal");
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      OutputSet out;
      out.Stage(d + "/a.json", "A");
      out.Stage(d + "/images/b.png", "B");
      ::raise(sig);
      ::_exit(0);  // not reached
    }
    int status = 0;
    ::waitpid(child, &status, 0);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig);
    EXPECT_EQ(Entries(d), 0u) << "temporary files left after signal " << sig;
  }
}

}  // namespace
}  // namespace avs::io
