#include "apps/command.h"

namespace avs::app {

std::vector<Command>& Commands() {
  static std::vector<Command> commands;
  return commands;
}

}  // namespace avs::app
