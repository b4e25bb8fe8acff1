// model/parallel.h: results by index whatever the thread count, progress to completion, a
// worker's exception rethrown on the caller while the progress loop is polling, and the worker
// pool (model/parallel.cc): the same threads from call to call, calls from inside a body or
// from two threads at once, and a clean exit with the workers asleep. Built with
// -DAVS_SANITIZE=thread (tests/run-all --tsan), the last test is also the data-race check of
// the failure path: the progress loop used to read the exception_ptr the workers write under
// a mutex, without taking it.
#include "model/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <mutex>
#include <set>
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

// Worker t of every call is the same pool thread: per-thread state kept by a body's `thread`
// index stays on one thread, and no thread is started per call.
TEST(ParallelFor, CallsReuseThePoolsThreads) {
  auto ids = [] {
    std::vector<std::thread::id> id(3);
    std::vector<std::atomic<int>> seen(3);
    ParallelFor(300, 3, 1, [&](size_t, size_t, int t) {
      id[t] = std::this_thread::get_id();  // each t on one thread, so one writer per entry
      ++seen[t];
      std::this_thread::sleep_for(std::chrono::microseconds(50));
    });
    return id;
  };
  const std::vector<std::thread::id> first = ids();
  const int pool_threads = parallel_internal::PoolThreads();
  EXPECT_GE(pool_threads, 2);
  for (int k = 0; k < 5; ++k) {
    const std::vector<std::thread::id> again = ids();
    // Thread 0 is the caller; a thread index that ran a chunk (at load one may run none) ran
    // it on the same thread as before.
    if (again[0] != std::thread::id()) EXPECT_EQ(again[0], std::this_thread::get_id());
    for (int t = 1; t < 3; ++t)
      if (again[t] != std::thread::id() && first[t] != std::thread::id()) EXPECT_EQ(again[t], first[t]) << t;
  }
  EXPECT_EQ(parallel_internal::PoolThreads(), pool_threads);
}

// A ParallelFor inside a body (the pool is taken by the outer call) runs on threads of its own.
TEST(ParallelFor, NestedCallsGiveTheSameResults) {
  const size_t n = 40, m = 50;
  auto run = [&](int outer, int inner) {
    std::vector<double> out(n * m);
    ParallelFor(n, outer, 3, [&](size_t begin, size_t end, int) {
      for (size_t i = begin; i < end; ++i)
        ParallelFor(m, inner, 7, [&](size_t b, size_t e, int) {
          for (size_t j = b; j < e; ++j) out[i * m + j] = 1.0 / (1.0 + static_cast<double>(i * m + j));
        });
    });
    return out;
  };
  const std::vector<double> one = run(1, 1);
  EXPECT_EQ(one, run(2, 2));
  EXPECT_EQ(one, run(3, 2));
  EXPECT_EQ(one[n * m - 1], 1.0 / (n * m));
}

// Two threads calling at once: one gets the pool, the other starts threads of its own.
TEST(ParallelFor, ConcurrentCallersGiveTheSameResults) {
  const size_t n = 20000;
  std::vector<double> expected(n);
  for (size_t i = 0; i < n; ++i) expected[i] = static_cast<double>(i) * 0.5;
  std::vector<std::vector<double>> out(4, std::vector<double>(n));
  std::vector<std::thread> callers;
  for (int c = 0; c < 4; ++c)
    callers.emplace_back([&, c] {
      for (int rep = 0; rep < 20; ++rep)
        ParallelFor(n, 2, 64, [&](size_t begin, size_t end, int) {
          for (size_t i = begin; i < end; ++i) out[c][i] = static_cast<double>(i) * 0.5;
        });
    });
  for (std::thread& t : callers) t.join();
  for (int c = 0; c < 4; ++c) EXPECT_EQ(out[c], expected) << c;
}

// Without a progress callback: the exception reaches the caller and the pool is free for the
// next call. (How many other chunks run first is not fixed: the thread that claimed the failing
// chunk may be descheduled while the other runs all the rest.)
TEST(ParallelFor, WorkerExceptionReachesTheCallerAndThePoolStaysUsable) {
  for (int rep = 0; rep < 3; ++rep) {
    try {
      ParallelFor(1000, 2, 1, [&](size_t begin, size_t, int) {
        if (begin == 3) throw std::runtime_error("chunk 3 failed");
      });
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "chunk 3 failed");
    }
  }
  std::vector<int> out(100, 0);
  ParallelFor(100, 2, 1, [&](size_t b, size_t e, int) {
    for (size_t i = b; i < e; ++i) out[i] = static_cast<int>(i);
  });
  for (int i = 0; i < 100; ++i) EXPECT_EQ(out[i], i);
}

// The process exits with the pool's workers asleep: no hang, no crash in static destruction.
// "threadsafe" death tests re-run the binary, so the child's pool is a real one; the default
// ("fast") style forks this process, whose pool is unusable in the child (its workers are not
// there): the child's calls start threads of their own, and its exit leaves the pool alone.
TEST(ParallelForDeathTest, ProcessExitsCleanlyWithThePoolStarted) {
  auto use_then_exit = [](bool expect_pool) {
    std::vector<double> out(1000);
    ParallelFor(1000, 2, 10, [&](size_t b, size_t e, int) {
      for (size_t i = b; i < e; ++i) out[i] = static_cast<double>(i);
    });
    if ((parallel_internal::PoolThreads() > 0) != expect_pool) std::exit(2);
    std::exit(out[999] == 999.0 ? 0 : 1);
  };
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(use_then_exit(true), ::testing::ExitedWithCode(0), "");
  GTEST_FLAG_SET(death_test_style, "fast");
#ifndef __SANITIZE_THREAD__  // TSan does not support starting threads in a multi-threaded fork's child
  ParallelFor(10, 2, 1, [](size_t, size_t, int) {});  // the pool exists in the parent
  EXPECT_EXIT(use_then_exit(false), ::testing::ExitedWithCode(0), "");
#endif
}

// AVS_POOL_SPIN_US (read when the pool starts, so in a re-run child): a spinning pool gives the
// same results and still exits; a bad value is named and ignored.
TEST(ParallelForDeathTest, SpinSettingIsUsedOrNamedWhenBad) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  auto run_with = [](const char* spin) {
    setenv("AVS_POOL_SPIN_US", spin, 1);
    std::vector<double> out(5000);
    for (int rep = 0; rep < 50; ++rep)
      ParallelFor(out.size(), 2, 100, [&](size_t b, size_t e, int) {
        for (size_t i = b; i < e; ++i) out[i] = static_cast<double>(i) + rep;
      });
    std::exit(out[4999] == 4999.0 + 49 ? 0 : 1);
  };
  EXPECT_EXIT(run_with("50"), ::testing::ExitedWithCode(0), "");
  EXPECT_EXIT(run_with("5ms"), ::testing::ExitedWithCode(0), "AVS_POOL_SPIN_US='5ms' ignored: expected whole microseconds");
  GTEST_FLAG_SET(death_test_style, "fast");
}

}  // namespace
}  // namespace avs
