#pragma once
// An internal invariant of avs failed: a bug in avs, not a problem with the input. The `avs`
// command reports it as "internal error, please report" with exit status 4, apart from bad input
// (status 2), so that a user is never told to fix a file that is fine.
#include <stdexcept>
#include <string>

namespace avs {

class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

}  // namespace avs

// AVS_CHECK(condition, message): throws InternalError("file:line: check failed: condition:
// message") when the condition is false. For invariants the code itself guarantees, never for
// validating input (that is an InputError or std::invalid_argument with the field's name).
#define AVS_CHECK(condition, message)                                                              \
  do {                                                                                             \
    if (!(condition))                                                                              \
      throw ::avs::InternalError(std::string(__FILE__) + ":" + std::to_string(__LINE__) +          \
                                 ": check failed: " #condition ": " + std::string(message));       \
  } while (0)
