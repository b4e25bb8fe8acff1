// Issue 10, defect 8: an exception escaping a command is bad input (exit 2) only when it is one;
// a broken invariant is exit 4 with "internal error, please report".
#include "apps/exit_status.h"

#include <gtest/gtest.h>

#include <sstream>
#include <vector>

#include "model/io/input_error.h"

namespace avs::app {
namespace {

template <typename Thrower>
std::pair<int, std::string> Classify(Thrower thrower) {
  std::ostringstream err;
  try {
    thrower();
  } catch (...) {
    const int status = ExitStatusOfException("design", err);
    return {status, err.str()};
  }
  ADD_FAILURE() << "nothing thrown";
  return {-1, ""};
}

TEST(ExitStatus, BadInputIsTwo) {
  const auto [a, ma] = Classify([] { throw io::InputError("h.yaml", 3, "links[0].d", "expected a number"); });
  EXPECT_EQ(a, 2);
  EXPECT_EQ(ma, "avs design: error: h.yaml:3: links[0].d: expected a number\n");
  EXPECT_EQ(Classify([] { throw std::invalid_argument("confidence must be in (0, 1)"); }).first, 2);
  EXPECT_EQ(Classify([] { throw std::runtime_error("--head is required"); }).first, 2);
  EXPECT_EQ(Classify([] { throw io::IoError("cannot read x"); }).first, 2);
}

TEST(ExitStatus, InternalErrorsAreFourAndAskForAReport) {
  const auto [a, ma] = Classify([] { AVS_CHECK(1 + 1 == 3, "arithmetic"); });
  EXPECT_EQ(a, kExitInternalError);
  EXPECT_EQ(kExitInternalError, 4);
  EXPECT_NE(ma.find("avs design: internal error, please report"), std::string::npos) << ma;
  EXPECT_NE(ma.find("check failed: 1 + 1 == 3: arithmetic"), std::string::npos) << ma;
  EXPECT_NE(ma.find("exit_status_test.cc:"), std::string::npos) << ma;  // where it failed
  // Logic errors of the standard library that valid input cannot cause.
  EXPECT_EQ(Classify([] { (void)std::vector<int>(2).at(5); }).first, 4);
  EXPECT_EQ(Classify([] { throw 42; }).first, 4);
}

}  // namespace
}  // namespace avs::app
