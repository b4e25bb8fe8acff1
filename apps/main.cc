// avs: one executable, many subcommands (`avs help`).
#include <gflags/gflags.h>

#include <algorithm>
#include <cstring>
#include <exception>
#include <iostream>
#include <set>

#include "apps/command.h"

namespace avs::app {

std::vector<Command>& Commands() {
  static std::vector<Command> commands;
  return commands;
}

namespace {

const Command* Find(const std::string& name) {
  for (const Command& c : Commands())
    if (c.name == name) return &c;
  return nullptr;
}

void PrintOverview() {
  std::vector<const Command*> sorted;
  for (const Command& c : Commands()) sorted.push_back(&c);
  std::sort(sorted.begin(), sorted.end(), [](auto* a, auto* b) { return a->name < b->name; });
  std::cout << "avs: design, identification and tolerancing of active stereo vision heads\n\n"
               "usage: avs <command> [--flag=value ...]\n\ncommands:\n";
  for (const Command* c : sorted) {
    std::cout << "  " << c->name << std::string(std::max<size_t>(2, 12 - c->name.size()), ' ')
              << c->summary << "\n";
  }
  std::cout << "\n`avs <command> --help` lists a command's flags, with an example.\n"
               "Documentation: docs/README.md\n";
}

void PrintCommandHelp(const Command& c) {
  std::cout << "avs " << c.name << ": " << c.summary << "\n\nflags:\n";
  for (const std::string& f : c.flags) {
    gflags::CommandLineFlagInfo info;
    if (!gflags::GetCommandLineFlagInfo(f.c_str(), &info)) continue;
    std::cout << "  --" << info.name << " (" << info.type << ", default \"" << info.default_value
              << "\")\n      " << info.description << "\n";
  }
  std::cout << "\nexample:\n  " << c.example << "\n";
}

}  // namespace
}  // namespace avs::app

int main(int argc, char** argv) {
  using namespace avs::app;
  if (argc < 2 || !std::strcmp(argv[1], "help") || !std::strcmp(argv[1], "--help") ||
      !std::strcmp(argv[1], "-h")) {
    if (argc >= 3 && Find(argv[2])) {
      PrintCommandHelp(*Find(argv[2]));
      return kExitOk;
    }
    PrintOverview();
    return argc < 2 ? kExitBadInput : kExitOk;
  }
  const Command* cmd = Find(argv[1]);
  if (!cmd) {
    std::cerr << "avs: unknown command '" << argv[1] << "' (try `avs help`)\n";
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
  for (int i = 2; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--") break;
    if (a.rfind("-", 0) != 0) {
      std::cerr << "avs " << cmd->name << ": unexpected argument '" << a
                << "' (flags are written --name=value; see `avs " << cmd->name << " --help`)\n";
      return kExitBadInput;
    }
    a = a.substr(a.rfind("--", 0) == 0 ? 2 : 1);
    std::string name = a.substr(0, a.find('='));
    for (char& ch : name) ch = ch == '-' ? '_' : ch;  // --estimate-intrinsics is --estimate_intrinsics
    gflags::CommandLineFlagInfo info;
    bool known = gflags::GetCommandLineFlagInfo(name.c_str(), &info);
    if (!known && name.rfind("no", 0) == 0) {  // --noflag for booleans
      known = gflags::GetCommandLineFlagInfo(name.substr(2).c_str(), &info) && info.type == "bool";
      if (known) name = name.substr(2);
    }
    if (!known || !allowed.count(name)) {
      std::cerr << "avs " << cmd->name << ": --" << name << " is not a flag of this command (see `avs "
                << cmd->name << " --help`)\n";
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
  } catch (const std::exception& e) {
    std::cerr << "avs " << cmd->name << ": error: " << e.what() << "\n";
    return kExitBadInput;
  }
}
