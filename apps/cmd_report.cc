// avs report: one self-contained HTML report (plots inline) from the JSON and CSV outputs of the
// other commands. The plots are drawn by apps/report/avs_report.py with matplotlib; this command
// finds the script (build tree or installed tree), runs it with /usr/bin/python3 (or $AVS_PYTHON)
// and passes its exit status on. The script is an implementation detail: users run `avs report`.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags.h"

extern char** environ;

DEFINE_string(from, "",
              "folder holding the other commands' outputs under the main job's names (design.json, design.csv, "
              "optimize.json, identify.json, check.json, as-built-design.json, as-built-design.csv); each present "
              "one is used unless given by its own flag");
DEFINE_string(design, "", "design study results (`avs design --json`)");
DEFINE_string(design_csv, "", "per-configuration design results (`avs design --csv`): the error maps");
DEFINE_string(optimize, "", "optimisation results (`avs optimize --json`)");
DEFINE_string(identify, "", "identification results (`avs identify --json`)");
DEFINE_string(check, "", "tolerance check results (`avs check --json`)");
DEFINE_string(as_built_design, "", "as-built study results (`avs design --as_built ... --json`)");
DEFINE_string(plan_capture, "", "capture plan (`avs plan-capture --json`)");
DEFINE_string(as_built_csv, "", "per-configuration as-built results (`avs design --as_built ... --csv`)");
DEFINE_string(png_dir, "", "also write every plot as a PNG file into this folder");
DEFINE_string(title, "avs report", "title of the report");
DEFINE_string(summary, "",
              "also print the summary (every number with its mode) and write it as JSON to this file; "
              "with --summary alone no HTML is written");

namespace avs::app {
namespace {

namespace fs = std::filesystem;

// The report script, looked for where a build tree or an installed tree puts it, first found wins:
//   $AVS_REPORT_SCRIPT (explicit override);
//   <dir of the executable>/../share/avs/avs_report.py (installed: bin/ and share/avs/ side by side,
//     wherever the tree was copied to);
//   AVS_INSTALL_DATADIR/avs/avs_report.py (the configured install prefix);
//   AVS_SOURCE_DIR/apps/report/avs_report.py (a build tree: the executable runs from build/apps/).
std::vector<fs::path> ScriptCandidates() {
  std::vector<fs::path> c;
  if (const char* e = std::getenv("AVS_REPORT_SCRIPT"); e && *e) return {fs::path(e)};
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) c.push_back(exe.parent_path().parent_path() / "share" / "avs" / "avs_report.py");
  c.push_back(fs::path(AVS_INSTALL_DATADIR) / "avs" / "avs_report.py");
  c.push_back(fs::path(AVS_SOURCE_DIR) / "apps" / "report" / "avs_report.py");
  return c;
}

int RunReport() {
  if (FLAGS_out.empty() && FLAGS_summary.empty()) {
    std::cerr << "avs report: give --out (the HTML report to write), --summary (the summary JSON), or both\n";
    return kExitBadInput;
  }
  struct Input {
    const std::string& flag;
    const char* option;     // the script's option
    const char* main_name;  // file name under --from
  };
  const std::vector<Input> inputs = {{FLAGS_design, "--design", "design.json"},
                                     {FLAGS_design_csv, "--design-csv", "design.csv"},
                                     {FLAGS_optimize, "--optimize", "optimize.json"},
                                     {FLAGS_identify, "--identify", "identify.json"},
                                     {FLAGS_check, "--check", "check.json"},
                                     {FLAGS_as_built_design, "--as-built-design", "as-built-design.json"},
                                     {FLAGS_as_built_csv, "--as-built-csv", "as-built-design.csv"},
                                     {FLAGS_plan_capture, "--plan-capture", "plan-capture.json"}};
  if (!FLAGS_from.empty() && !fs::is_directory(FLAGS_from)) {
    std::cerr << "avs report: --from " << FLAGS_from << ": not a folder\n";
    return kExitBadInput;
  }
  std::vector<fs::path> tried;
  fs::path script;
  for (const fs::path& p : ScriptCandidates()) {
    tried.push_back(p);
    if (fs::is_regular_file(p)) {
      script = p;
      break;
    }
  }
  if (script.empty()) {
    std::cerr << "avs report: cannot find the report script avs_report.py; looked at:\n";
    for (const fs::path& p : tried) std::cerr << "  " << p.string() << "\n";
    std::cerr << "(set AVS_REPORT_SCRIPT to its path)\n";
    return kExitBadInput;
  }
  const char* py_env = std::getenv("AVS_PYTHON");
  const std::string python = py_env && *py_env ? py_env : "/usr/bin/python3";

  std::vector<std::string> args = {python, script.string(), "--title", FLAGS_title};
  if (!FLAGS_out.empty()) args.insert(args.end(), {"--out", FLAGS_out});
  if (!FLAGS_summary.empty()) args.insert(args.end(), {"--summary", FLAGS_summary});
  if (FLAGS_out.empty() && !FLAGS_from.empty() && fs::exists(fs::path(FLAGS_from) / "report.html"))
    args.insert(args.end(), {"--report-file", (fs::path(FLAGS_from) / "report.html").string()});
  size_t given = 0;
  for (const Input& in : inputs) {
    std::string path = in.flag;
    if (path.empty() && !FLAGS_from.empty() && fs::exists(fs::path(FLAGS_from) / in.main_name))
      path = (fs::path(FLAGS_from) / in.main_name).string();
    if (path.empty()) continue;
    args.insert(args.end(), {in.option, path});
    ++given;
  }
  if (given == 0) {
    std::cerr << "avs report: no input: give --from (a folder of outputs) or at least one of --design, "
                 "--optimize, --identify, --check, --as_built_design\n";
    return kExitBadInput;
  }
  if (!FLAGS_png_dir.empty()) args.insert(args.end(), {"--png-dir", FLAGS_png_dir});

  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid;
  const int err = posix_spawn(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ);
  if (err != 0) {
    std::cerr << "avs report: cannot run " << python << " (" << std::strerror(err)
              << "); the report needs Python 3 with matplotlib (Debian: python3-matplotlib), or set AVS_PYTHON\n";
    return kExitBadInput;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw std::runtime_error("waitpid failed");
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  std::cerr << "avs report: " << python << " was killed by signal " << WTERMSIG(status) << "\n";
  return kExitFailure;
}

AVS_COMMAND("report", "one self-contained HTML report (plots inline) from the other commands' outputs",
            "avs report --from=out --out=out/report.html --title=\"TRICLOPS\"",
            {"from", "design", "design_csv", "optimize", "identify", "check", "as_built_design", "as_built_csv", "plan_capture", "out",
             "png_dir", "title", "summary"},
            RunReport);

}  // namespace
}  // namespace avs::app
