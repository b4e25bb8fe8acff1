#pragma once
// The exit status and message of an exception that escaped a command. Bad input (InputError,
// IoError, std::invalid_argument, any other std::runtime_error-like failure of the job's data)
// is status 2, as documented; a broken internal invariant (InternalError, AVS_CHECK, and the
// standard library's logic errors: out_of_range, length_error, ... which valid input cannot
// cause) and anything that is not a std::exception are status 4, "internal error, please
// report". Header-only so tests/apps can check the classification without running a command.
#include <exception>
#include <ostream>
#include <stdexcept>
#include <string>

#include "apps/command.h"
#include "model/internal_error.h"

namespace avs::app {

// Call inside a catch block: classifies std::current_exception(), writes the message to `err`.
inline int ExitStatusOfException(const std::string& command, std::ostream& err) {
  const std::string who = "avs " + command + ": ";
  auto internal = [&](const std::string& what) {
    err << who << "internal error, please report (with the command line): " << what << "\n";
    return kExitInternalError;
  };
  try {
    throw;
  } catch (const InternalError& e) {
    return internal(e.what());
  } catch (const std::invalid_argument& e) {
    err << who << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::logic_error& e) {
    return internal(e.what());
  } catch (const std::exception& e) {
    err << who << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (...) {
    return internal("an exception that is not a std::exception");
  }
}

}  // namespace avs::app
