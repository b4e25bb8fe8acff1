#pragma once
// The `avs` executable's subcommands. Each lives in its own cmd_<name>.cc, registers itself
// with AVS_COMMAND, parses gflags flags and calls the libraries. Flags used by several
// commands are defined once in flags.cc (gflags flags are process-global); a command lists
// the flags it accepts, and any other flag given to it is an error.
#include <functional>
#include <string>
#include <vector>

namespace avs::app {

struct Command {
  std::string name;
  std::string summary;                // one line for `avs help`
  std::string example;                // a full example invocation for `avs <cmd> --help`
  std::vector<std::string> flags;     // names of the gflags this command reads
  std::function<int()> run;           // after flags are parsed; returns the exit status
  int max_positional = 0;             // words after the command (`avs import urdf FILE`: 2)
};

// The positional words of the running command (at most its max_positional), in order.
inline std::vector<std::string>& PositionalArguments() {
  static std::vector<std::string> words;
  return words;
}

// Registry (function-local static, so order of static initialisation does not matter).
std::vector<Command>& Commands();

struct Registrar {
  explicit Registrar(Command c) { Commands().push_back(std::move(c)); }
};

// Exit statuses shared by every command.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;     // the job ran and found a failure (e.g. a part FAILs)
inline constexpr int kExitBadInput = 2;    // bad flags or input files
inline constexpr int kExitNoConvergence = 3;
inline constexpr int kExitInternalError = 4;  // a bug in avs, not the input (apps/exit_status.h)

}  // namespace avs::app

#define AVS_CONCAT_INNER(a, b) a##b
#define AVS_CONCAT(a, b) AVS_CONCAT_INNER(a, b)
#define AVS_COMMAND(...) \
  static ::avs::app::Registrar AVS_CONCAT(avs_command_registrar_, __LINE__)(::avs::app::Command{__VA_ARGS__})
