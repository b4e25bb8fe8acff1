#pragma once
// ParallelFor: runs body(begin, end, thread) over [0, n) in fixed chunks on `threads` threads.
// The split depends only on n and the chunk size, never on the thread count, and results are
// written by index, so a computation gives the same bytes on 1 or N threads. Progress is
// reported from the calling thread.
//
// The threads are the process's worker pool (model/parallel.cc), started on first use and kept
// asleep between calls, not threads started and joined at every call: an identification makes
// ~70 calls of 0.1-2 ms each, and starting a thread per call cost 20-800 µs of wall time on the
// 2-vCPU VM (docs/performance.md, "Two threads"). Worker `thread` t ≥ 1 of a call is always pool
// thread t, so per-thread state a body keeps by its `thread` index stays on one thread. A call
// made while the pool runs another (a ParallelFor inside a body, or two threads calling at once)
// starts threads of its own, as every call did before.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "model/progress.h"

namespace avs {

// threads <= 0: all hardware threads.
inline int ResolveThreads(int threads) {
  if (threads > 0) return threads;
  return std::max(1u, std::thread::hardware_concurrency());
}

namespace parallel_internal {

// One call's work handed to the pool: fn(ctx, first), …, fn(ctx, first + count − 1), slot
// first + w on pool thread w + 1 (the caller is thread 0). fn must not throw (ParallelFor's
// workers catch and record). The destructor waits for every slot: the work may point into the
// caller's frame. started() is false when the pool cannot take the job (it runs another one,
// the process is exiting, or this is a forked child): nothing runs, and the caller starts
// threads of its own.
class PoolJob {
 public:
  using Fn = void (*)(void* ctx, int slot);
  PoolJob(int first, int count, Fn fn, void* ctx);
  ~PoolJob() { Wait(); }
  PoolJob(const PoolJob&) = delete;
  PoolJob& operator=(const PoolJob&) = delete;
  bool started() const { return pool_ != nullptr; }
  void Wait();  // once started, until every slot has returned

 private:
  void* pool_ = nullptr;  // the pool that runs it (model/parallel.cc), null when not started
};

// The number of threads the pool has started so far (tests).
int PoolThreads();

// While one lives, the pool takes no job: ParallelFor starts threads of its own at every call,
// as before the pool (benchmarks compare the two in one process). held() is false when the pool
// was running a job or is gone.
class PoolHold {
 public:
  PoolHold();
  ~PoolHold();
  PoolHold(const PoolHold&) = delete;
  PoolHold& operator=(const PoolHold&) = delete;
  bool held() const { return pool_ != nullptr; }

 private:
  void* pool_ = nullptr;
};

}  // namespace parallel_internal

template <typename Body>
void ParallelFor(size_t n, int threads, size_t chunk, Body&& body, const ProgressFn& progress = {}) {
  threads = ResolveThreads(threads);
  chunk = std::max<size_t>(1, chunk);
  const size_t chunks = (n + chunk - 1) / chunk;
  std::atomic<size_t> next{0}, done{0};
  // The first exception, written under the mutex; `failed` is what other threads may poll
  // (the progress loop reads it while workers run, so it must not be `failure` itself).
  std::exception_ptr failure;
  std::mutex failure_mutex;
  std::atomic<bool> failed{false};
  // The reporting thread waits on this between reports and is woken when the work is done (or
  // failed): it used to sleep 100 ms a report, which held every short parallel sweep with a
  // progress callback (avs design's, ~20 ms of work) to at least 100 ms.
  std::mutex done_mutex;
  std::condition_variable done_cv;
  auto worker = [&](int t) {
    for (;;) {
      const size_t c = next.fetch_add(1);
      if (c >= chunks) return;
      const size_t begin = c * chunk, end = std::min(n, begin + chunk);
      try {
        body(begin, end, t);
      } catch (...) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
        failed = true;
        next = chunks;
      }
      if (done.fetch_add(end - begin) + (end - begin) == n || failed.load()) {
        std::lock_guard<std::mutex> lock(done_mutex);
        done_cv.notify_all();
      }
    }
  };
  using Worker = decltype(worker);
  const auto run_slot = [](void* ctx, int t) { (*static_cast<Worker*>(ctx))(t); };
  const int used = static_cast<int>(std::min<size_t>(threads, std::max<size_t>(1, chunks)));
  // Workers first..used−1 on the pool, or on threads of this call when the pool is taken.
  std::vector<std::thread> own;
  auto start = [&](int first, parallel_internal::PoolJob* job) {
    if (job->started()) return;
    for (int t = first; t < used; ++t) own.emplace_back(worker, t);
  };
  if (progress && used > 1) {
    // The calling thread reports; worker 0 runs on it only when single-threaded.
    parallel_internal::PoolJob job(0, used, run_slot, &worker);
    start(0, &job);
    auto finished = [&] { return done.load() >= n || failed.load(); };
    std::unique_lock<std::mutex> lock(done_mutex);
    while (!finished()) {
      lock.unlock();
      progress(done.load(), n);
      lock.lock();
      done_cv.wait_for(lock, std::chrono::milliseconds(100), finished);
    }
    lock.unlock();
    job.Wait();
  } else if (progress) {
    // Single thread: report between chunks.
    for (;;) {
      const size_t c = next.fetch_add(1);
      if (c >= chunks) break;
      const size_t begin = c * chunk, end = std::min(n, begin + chunk);
      body(begin, end, 0);
      done.fetch_add(end - begin);
      progress(done.load(), n);
    }
  } else if (used > 1) {
    parallel_internal::PoolJob job(1, used - 1, run_slot, &worker);
    start(1, &job);
    worker(0);
    job.Wait();
  } else {
    worker(0);
  }
  for (auto& th : own) th.join();
  if (failure) std::rethrow_exception(failure);
  if (progress) progress(n, n);
}

}  // namespace avs
