// Runs when the module of the image and identification commands is loaded (apps/main.cc
// LoadModule), before any of its commands: the settings every one of them shares.
#include "calib/solver_logging.h"

namespace {
struct ModuleSettings {
  ModuleSettings() { avs::calib::KeepSolverLogsToFatal(); }  // solver outcomes in avs's words only
} module_settings;
}  // namespace
