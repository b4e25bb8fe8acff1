// avs: one executable, many subcommands (`avs help`, `avs --version`).
#include <dlfcn.h>
#include <gflags/gflags.h>
#include <limits.h>
#include <stdlib.h>

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <iostream>
#include <list>
#include <set>

#include "apps/command.h"
#include "apps/exit_status.h"

#ifndef AVS_VERSION
#error "AVS_VERSION (the CMake project version) must be defined by the build"
#endif

#ifndef AVS_CALIB_COMMANDS_MODULE
#error "AVS_CALIB_COMMANDS_MODULE (the module's file name) must be defined by the build"
#endif

namespace avs::app {
namespace {

// START-UP. The commands that need OpenCV, Ceres or libapriltag (detect, identify, simulate, ...:
// AVS_CALIB_COMMAND_SOURCES in apps/CMakeLists.txt) live in a module loaded only when one of
// them runs; the others (help, design, optimize, kinematics, check, ...) start without those
// libraries (the executable does not link them): a few ms of CPU instead of 30 (docs/performance.md).
// The module's names and summaries are compiled in here (written at build time by
// apps/list_commands.cc), so `avs help` lists every command without loading the module.
struct ModuleCommand {
  const char* name;
  const char* summary;
};
constexpr ModuleCommand kModuleCommands[] = {
#include "calib_commands.inc"
};

bool InModule(const std::string& name) {
  for (const ModuleCommand& m : kModuleCommands)
    if (name == m.name) return true;
  return false;
}

// The module sits beside the executable (build tree) or in <prefix>/<libdir>/avs (installed;
// AVS_MODULE_DIR_FROM_BIN is that folder relative to <prefix>/<bindir>). Loading it runs its
// registrars: its commands and their flags join this process's registry.
void LoadModule() {
  static bool loaded = false;
  if (loaded) return;
  loaded = true;
  char exe[PATH_MAX];
  std::string dir = ".";
  if (realpath("/proc/self/exe", exe)) dir = std::string(exe).substr(0, std::string(exe).rfind('/'));
  std::string errors;
  for (const std::string& path : {dir + "/" + AVS_CALIB_COMMANDS_MODULE,
                                  dir + "/" + AVS_MODULE_DIR_FROM_BIN + "/" + AVS_CALIB_COMMANDS_MODULE}) {
    if (dlopen(path.c_str(), RTLD_NOW | RTLD_GLOBAL)) return;
    errors += std::string("\n  ") + dlerror();
  }
  std::cerr << "avs: cannot load the image and identification commands (" << AVS_CALIB_COMMANDS_MODULE
            << "; is avs fully installed?):" << errors << "\n";
  std::exit(kExitInternalError);
}

const Command* Find(const std::string& name) {
  if (InModule(name)) LoadModule();
  for (const Command& c : Commands())
    if (c.name == name) return &c;
  return nullptr;
}

// Renamed flags: old name -> new name. The old name still works, with a warning, so scripts
// written against an earlier release keep running.
struct DeprecatedFlag {
  const char* old_name;
  const char* new_name;
};
constexpr DeprecatedFlag kDeprecatedFlags[] = {
    {"identify_confidence", "confidence"},  // identify and check now share one name
};

const DeprecatedFlag* FindDeprecated(const std::string& name) {
  for (const DeprecatedFlag& d : kDeprecatedFlags)
    if (name == d.old_name) return &d;
  return nullptr;
}

// Levenshtein distance, for "did you mean" (names are short: the O(n m) table is nothing).
size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// The closest candidates, if close enough to be a typo (at most a third of the word, at least 2
// edits allowed; every candidate at the smallest distance), or the one candidate the word is a
// prefix of; else "".
std::string Closest(const std::string& word, const std::vector<std::string>& candidates) {
  std::vector<std::string> best, prefixed;
  size_t best_d = std::string::npos;
  for (const std::string& c : candidates) {
    const size_t d = EditDistance(word, c);
    if (d < best_d) best_d = d, best.clear();
    if (d == best_d) best.push_back(c);
    if (word.size() >= 3 && c.rfind(word, 0) == 0) prefixed.push_back(c);
  }
  if (!(best_d <= std::max<size_t>(2, word.size() / 3) && best_d < word.size())) best = prefixed;
  if (best.empty() || best.size() > 3) return "";
  std::string out = best[0];
  for (size_t k = 1; k < best.size(); ++k) out += (k + 1 == best.size() ? " or " : ", ") + best[k];
  return out;
}

std::vector<std::string> CommandNames() {
  std::vector<std::string> names{"help"};
  for (const Command& c : Commands()) names.push_back(c.name);
  for (const ModuleCommand& m : kModuleCommands)
    if (std::find(names.begin(), names.end(), m.name) == names.end()) names.push_back(m.name);
  return names;
}

std::string DidYouMean(const std::string& suggestion, const std::string& prefix) {
  if (suggestion.empty()) return "";
  std::string s = prefix + suggestion;
  for (size_t at = s.find(", "); at != std::string::npos; at = s.find(", ", at + 2)) s.insert(at + 2, prefix);
  for (size_t at = s.find(" or "); at != std::string::npos; at = s.find(" or ", at + 4)) s.insert(at + 4, prefix);
  return "; did you mean " + s + "?";
}

// gflags prints a double's default with 17 significant digits (0.95 -> 0.94999999999999996):
// print the shortest text that reads back as the same double.
std::string ShortestDefault(const gflags::CommandLineFlagInfo& info) {
  if (info.type != "double") return info.default_value;
  char* end = nullptr;
  const double v = std::strtod(info.default_value.c_str(), &end);
  if (end == info.default_value.c_str()) return info.default_value;
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

void PrintOverview() {
  std::vector<std::pair<std::string, std::string>> sorted;  // name, summary
  for (const Command& c : Commands()) sorted.emplace_back(c.name, c.summary);
  for (const ModuleCommand& m : kModuleCommands)
    if (std::none_of(sorted.begin(), sorted.end(), [&](const auto& s) { return s.first == m.name; }))
      sorted.emplace_back(m.name, m.summary);
  std::sort(sorted.begin(), sorted.end());
  std::cout << "avs: design, identification and tolerancing of active stereo vision heads\n\n"
               "usage: avs <command> [--flag=value ...]\n\ncommands:\n";
  for (const auto& [name, summary] : sorted)
    std::cout << "  " << name << std::string(std::max<size_t>(2, 12 - name.size()), ' ') << summary << "\n";
  std::cout << "\n`avs <command> --help` lists a command's flags, with an example; `avs --version` the "
               "version.\nDocumentation: docs/README.md in the source tree\n";
}

void PrintCommandHelp(const Command& c) {
  std::cout << "avs " << c.name << ": " << c.summary << "\n\nflags:\n";
  for (const std::string& f : c.flags) {
    gflags::CommandLineFlagInfo info;
    if (!gflags::GetCommandLineFlagInfo(f.c_str(), &info)) continue;
    std::cout << "  --" << info.name << " (" << info.type << ", default \"" << ShortestDefault(info)
              << "\")\n      " << info.description << "\n";
    for (const DeprecatedFlag& d : kDeprecatedFlags)
      if (f == d.new_name) std::cout << "      (--" << d.old_name << ": the same flag's old name, deprecated)\n";
  }
  std::cout << "\nexample:\n  " << c.example << "\n";
}

}  // namespace
}  // namespace avs::app

int main(int argc, char** argv) {
  using namespace avs::app;
  if (argc >= 2 && (!std::strcmp(argv[1], "--version") || !std::strcmp(argv[1], "version"))) {
    std::cout << "avs " << AVS_VERSION << "\n";
    return kExitOk;
  }
  if (argc < 2 || !std::strcmp(argv[1], "help") || !std::strcmp(argv[1], "--help") ||
      !std::strcmp(argv[1], "-h")) {
    if (argc >= 3 && Find(argv[2])) {
      PrintCommandHelp(*Find(argv[2]));
      return kExitOk;
    }
    if (argc >= 3) {
      std::cerr << "avs help: no command '" << argv[2] << "'" << DidYouMean(Closest(argv[2], CommandNames()), "")
                << "\n\n";
      PrintOverview();
      return kExitBadInput;
    }
    PrintOverview();
    return argc < 2 ? kExitBadInput : kExitOk;
  }
  const Command* cmd = Find(argv[1]);
  if (!cmd) {
    std::cerr << "avs: unknown command '" << argv[1] << "'" << DidYouMean(Closest(argv[1], CommandNames()), "")
              << " (`avs help` lists the commands)\n";
    return kExitBadInput;
  }
  for (int i = 2; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h") ||
        !std::strcmp(argv[i], "--helpfull")) {
      PrintCommandHelp(*cmd);
      return kExitOk;
    }
  }
  // Check every flag before gflags sees it (gflags exits on its own on an unknown flag): it must
  // exist and belong to this command.
  const std::set<std::string> allowed(cmd->flags.begin(), cmd->flags.end());
  std::list<std::string> renamed;  // storage for rewritten arguments (argv points into it)
  for (int i = 2; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--") break;
    if (a.rfind("-", 0) != 0 && static_cast<int>(PositionalArguments().size()) < cmd->max_positional) {
      PositionalArguments().push_back(a);  // `avs import urdf FILE`
      continue;
    }
    if (a.rfind("-", 0) != 0) {
      std::cerr << "avs " << cmd->name << ": unexpected argument '" << a
                << "' (flags are written --name=value; see `avs " << cmd->name << " --help`)\n";
      return kExitBadInput;
    }
    a = a.substr(a.rfind("--", 0) == 0 ? 2 : 1);
    std::string name = a.substr(0, a.find('='));
    for (char& ch : name) ch = ch == '-' ? '_' : ch;  // --estimate-intrinsics is --estimate_intrinsics
    if (const DeprecatedFlag* d = FindDeprecated(name); d && allowed.count(d->new_name)) {
      std::cerr << "avs " << cmd->name << ": --" << d->old_name << " is deprecated, use --" << d->new_name
                << " (same meaning)\n";
      name = d->new_name;
      renamed.push_back("--" + name + (a.find('=') == std::string::npos ? "" : a.substr(a.find('='))));
      argv[i] = renamed.back().data();
    }
    gflags::CommandLineFlagInfo info;
    bool known = gflags::GetCommandLineFlagInfo(name.c_str(), &info);
    if (!known && name.rfind("no", 0) == 0) {  // --noflag for booleans
      known = gflags::GetCommandLineFlagInfo(name.substr(2).c_str(), &info) && info.type == "bool";
      if (known) name = name.substr(2);
    }
    if (!known || !allowed.count(name)) {
      std::cerr << "avs " << cmd->name << ": --" << name << " is not a flag of this command"
                << DidYouMean(Closest(name, cmd->flags), "--") << " (see `avs " << cmd->name << " --help`)\n";
      return kExitBadInput;
    }
    if (a.find('=') == std::string::npos && info.type != "bool") {
      // --flag value: the next argument is the value.
      if (i + 1 >= argc) {
        std::cerr << "avs " << cmd->name << ": --" << name << " needs a value\n";
        return kExitBadInput;
      }
      ++i;
    }
  }
  int sub_argc = argc - 1;
  char** sub_argv = argv + 1;
  gflags::SetUsageMessage("avs " + cmd->name);
  gflags::ParseCommandLineNonHelpFlags(&sub_argc, &sub_argv, /*remove_flags=*/true);
  try {
    return cmd->run();
  } catch (...) {
    return ExitStatusOfException(cmd->name, std::cerr);  // 2 bad input, 4 internal error
  }
}
