// model/parallel.h: results by index whatever the thread count, progress to completion, and a
// worker's exception rethrown on the caller while the progress loop is polling. Built with
// -DAVS_SANITIZE=thread (tests/run-all --tsan), the last test is also the data-race check of
// the failure path: the progress loop used to read the exception_ptr the workers write under
// a mutex, without taking it.
#include "model/parallel.h"

#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

namespace avs {
namespace {

TEST(ParallelFor, SameResultsOnOneAndManyThreads) {
  const size_t n = 1000;
  auto run = [&](int threads) {
    std::vector<double> out(n);
    ParallelFor(n, threads, 7, [&](size_t begin, size_t end, int) {
      for (size_t i = begin; i < end; ++i) out[i] = 1.0 / (1.0 + static_cast<double>(i));
    });
    return out;
  };
  const std::vector<double> one = run(1);
  EXPECT_EQ(one, run(2));
  EXPECT_EQ(one, run(4));
  EXPECT_EQ(one[999], 1.0 / 1000.0);
}

// The reporting thread is woken when the work ends: it used to sleep 100 ms per report, so ten
// loops of ~8 ms took over a second (the bound leaves room for a loaded machine).
TEST(ParallelFor, ShortWorkWithProgressDoesNotWaitForTheNextReport) {
  const auto start = std::chrono::steady_clock::now();
  size_t reports = 0;
  for (int k = 0; k < 10; ++k)
    ParallelFor(
        64, 2, 4, [](size_t, size_t, int) { std::this_thread::sleep_for(std::chrono::milliseconds(1)); },
        [&](size_t, size_t) { ++reports; });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, 0.5);
  EXPECT_GE(reports, 10u);  // at least the final report of each loop
}

TEST(ParallelFor, ProgressEndsAtTheTotal) {
  for (int threads : {1, 3}) {
    std::vector<size_t> seen;  // progress runs on the calling thread only
    ParallelFor(50, threads, 5, [](size_t, size_t, int) {},
                [&](size_t done, size_t total) {
                  EXPECT_EQ(total, 50u);
                  seen.push_back(done);
                });
    ASSERT_FALSE(seen.empty());
    EXPECT_EQ(seen.back(), 50u) << threads << " threads";
  }
}

TEST(ParallelFor, WorkerExceptionReachesTheCallerWhileProgressPolls) {
  int calls = 0;
  auto body = [](size_t begin, size_t, int) {
    // Long enough that the caller is inside its polling loop when the failure is recorded.
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    if (begin == 1) throw std::runtime_error("chunk 1 failed");
  };
  try {
    ParallelFor(8, 2, 1, body, [&](size_t, size_t) { ++calls; });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "chunk 1 failed");
  }
  EXPECT_GE(calls, 1);
}

}  // namespace
}  // namespace avs
