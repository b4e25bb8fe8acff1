// The process's worker pool behind ParallelFor (model/parallel.h): threads started when a call
// first needs them, asleep on a condition variable between calls (no spinning unless asked, see
// SpinTime: the machine may be shared), one job at a time, joined when the process exits.
#include "model/parallel.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>

#if defined(__unix__)
#include <pthread.h>
#endif

namespace avs {
namespace parallel_internal {
namespace {

// Set when the pool must not be used: at exit, once its threads are stopped (a ParallelFor from
// a later static destructor starts its own threads), and in a forked child (the workers are not
// there). Constant-initialised and trivially destructible, so valid during static destruction.
std::atomic<bool> g_unusable{false};
std::atomic<bool> g_forked{false};

// How long a worker watches for the next job, and the caller for the end of its job, before
// sleeping on the condition variable: AVS_POOL_SPIN_US microseconds (0 to 1000; default 0, sleep
// at once). The VM's idle vCPU halts at once (its haltpoll governor polls 0 ns) and a halted
// vCPU's wake-up is the host's to schedule, so on an idle machine a short watch may keep a call's
// hand-offs on running threads; on a loaded one it only burns CPU (measured at load 8: 2-thread
// identify 161-230 ms CPU with 50 µs, 156-184 ms without). Off until an idle measurement shows
// it helps (docs/performance.md, "Two threads").
std::chrono::microseconds SpinTime() {
  const char* v = std::getenv("AVS_POOL_SPIN_US");
  if (!v || !*v) return std::chrono::microseconds(0);
  char* end = nullptr;
  const long us = std::strtol(v, &end, 10);
  if (*end != '\0' || us < 0 || us > 1000) {
    std::fprintf(stderr, "avs: AVS_POOL_SPIN_US='%s' ignored: expected whole microseconds from 0 to 1000\n", v);
    return std::chrono::microseconds(0);
  }
  return std::chrono::microseconds(us);
}

// Polls done() for up to `spin`; true when it became true.
template <typename Done>
bool SpinUntil(std::chrono::microseconds spin, const Done& done) {
  if (spin.count() == 0) return done();
  const auto until = std::chrono::steady_clock::now() + spin;
  for (int k = 0;; ++k) {
    if (done()) return true;
    if ((k & 63) == 63 && std::chrono::steady_clock::now() > until) return done();
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
}

class Pool {
 public:
  static Pool* Instance();

  // Stops and joins the workers (the process is exiting).
  void Shutdown() {
    {
      std::lock_guard<std::mutex> lock(m_);
      stop_ = true;
    }
    work_cv_.notify_all();
    for (std::thread& t : workers_) {
      if (t.get_id() == std::this_thread::get_id())
        t.detach();  // exit() called from a body: the thread cannot join itself
      else
        t.join();
    }
    workers_.clear();
  }

  // Starts the job when the pool is free; false (nothing started) when it is running another.
  bool TryStart(int first, int count, PoolJob::Fn fn, void* ctx) {
    bool expected = false;
    if (!busy_.compare_exchange_strong(expected, true, std::memory_order_acquire)) return false;
    try {
      std::lock_guard<std::mutex> lock(m_);
      if (stop_) {
        busy_.store(false, std::memory_order_release);
        return false;
      }
      while (static_cast<int>(workers_.size()) < count) {
        const int w = static_cast<int>(workers_.size());
        workers_.emplace_back(&Pool::Loop, this, w, generation_.load());
      }
      fn_ = fn, ctx_ = ctx, first_ = first, count_ = count;
      remaining_.store(count);
      generation_.store(generation_.load() + 1);
    } catch (...) {  // a thread could not be started: the caller starts its own
      busy_.store(false, std::memory_order_release);
      return false;
    }
    work_cv_.notify_all();
    return true;
  }

  // Takes the pool without a job (PoolHold); Release gives it back.
  bool TryHold() {
    bool expected = false;
    return busy_.compare_exchange_strong(expected, true, std::memory_order_acquire);
  }
  void Release() { busy_.store(false, std::memory_order_release); }

  void Wait() {
    if (!SpinUntil(spin_, [&] { return remaining_.load(std::memory_order_acquire) == 0; })) {
      std::unique_lock<std::mutex> lock(m_);
      done_cv_.wait(lock, [&] { return remaining_.load() == 0; });
    }
    Release();
  }

  int Threads() {
    std::lock_guard<std::mutex> lock(m_);
    return static_cast<int>(workers_.size());
  }

 private:
  // Pool thread w runs slot first + w of every job with more than w slots.
  void Loop(int w, uint64_t seen) {
    std::unique_lock<std::mutex> lock(m_);
    for (;;) {
      if (spin_.count() > 0 && generation_.load() == seen && !stop_) {
        // The next call usually comes within microseconds (an identification's calls are
        // separated by short serial steps): watch for it a little before sleeping.
        lock.unlock();
        SpinUntil(spin_, [&] { return generation_.load(std::memory_order_relaxed) != seen; });
        lock.lock();
      }
      work_cv_.wait(lock, [&] { return stop_ || generation_.load() != seen; });
      if (stop_) return;
      seen = generation_.load();
      if (w >= count_) continue;
      const PoolJob::Fn fn = fn_;
      void* const ctx = ctx_;
      const int slot = first_ + w;
      lock.unlock();
      fn(ctx, slot);
      lock.lock();
      if (remaining_.fetch_sub(1) == 1) done_cv_.notify_one();
    }
  }

  const std::chrono::microseconds spin_ = SpinTime();
  std::atomic<bool> busy_{false};  // a job is running (taken without the mutex: try, not wait)
  std::mutex m_;
  std::condition_variable work_cv_, done_cv_;
  std::vector<std::thread> workers_;
  // The job, written under m_. generation_ counts jobs, remaining_ the slots not finished; both
  // also read without the mutex while spinning.
  std::atomic<uint64_t> generation_{0};
  PoolJob::Fn fn_ = nullptr;
  void* ctx_ = nullptr;
  int first_ = 0, count_ = 0;
  std::atomic<int> remaining_{0};
  bool stop_ = false;
};

// The pool lives on the heap, owned by a static whose destructor shuts it down at exit. In a
// forked child it is left as it is: its mutex and condition variables hold the state of the
// parent's waiting workers, and destroying them there waits for those waiters forever.
struct Owner {
  Owner() {
#if defined(__unix__)
    pthread_atfork(nullptr, nullptr, [] {
      g_forked.store(true);
      g_unusable.store(true);
    });
#endif
  }
  ~Owner() {
    g_unusable.store(true);
    if (g_forked.load()) return;
    pool->Shutdown();
    delete pool;
  }
  Pool* pool = new Pool;
};

Pool* Pool::Instance() {
  if (g_unusable.load(std::memory_order_acquire)) return nullptr;
  static Owner owner;
  return g_unusable.load(std::memory_order_acquire) ? nullptr : owner.pool;
}

}  // namespace

PoolJob::PoolJob(int first, int count, Fn fn, void* ctx) {
  if (count <= 0) return;
  Pool* pool = Pool::Instance();
  if (pool && pool->TryStart(first, count, fn, ctx)) pool_ = pool;
}

void PoolJob::Wait() {
  if (!pool_) return;
  static_cast<Pool*>(pool_)->Wait();
  pool_ = nullptr;
}

PoolHold::PoolHold() {
  Pool* pool = Pool::Instance();
  if (pool && pool->TryHold()) pool_ = pool;
}

PoolHold::~PoolHold() {
  if (pool_) static_cast<Pool*>(pool_)->Release();
}

int PoolThreads() {
  Pool* pool = Pool::Instance();
  return pool ? pool->Threads() : 0;
}

}  // namespace parallel_internal
}  // namespace avs
