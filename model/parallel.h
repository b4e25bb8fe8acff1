#pragma once
// ParallelFor: runs body(begin, end, thread) over [0, n) in fixed chunks on `threads` threads.
// The split depends only on n and the chunk size, never on the thread count, and results are
// written by index, so a computation gives the same bytes on 1 or N threads. Progress is
// reported from the calling thread.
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
  const int used = static_cast<int>(std::min<size_t>(threads, std::max<size_t>(1, chunks)));
  std::vector<std::thread> pool;
  for (int t = 1; t < used; ++t) pool.emplace_back(worker, t);
  if (progress && used > 1) {
    // The calling thread reports; worker 0 runs on it only when single-threaded.
    pool.emplace_back(worker, 0);
    auto finished = [&] { return done.load() >= n || failed.load(); };
    std::unique_lock<std::mutex> lock(done_mutex);
    while (!finished()) {
      lock.unlock();
      progress(done.load(), n);
      lock.lock();
      done_cv.wait_for(lock, std::chrono::milliseconds(100), finished);
    }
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
  } else {
    worker(0);
  }
  for (auto& th : pool) th.join();
  if (failure) std::rethrow_exception(failure);
  if (progress) progress(n, n);
}

}  // namespace avs
