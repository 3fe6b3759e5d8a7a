// Serial and thread-pool TaskSystems (see tasks.h).
#include "cleave/tasks.h"

#include <algorithm>
#include <atomic>
#include <chrono>

namespace cleave {

TaskSystem::~TaskSystem() = default;

int chunkSize(int count, int grainSize, int workerCount) {
  if (grainSize > 0) return grainSize;
  // ~4 chunks per worker balances uneven work without making chunks tiny.
  const long chunks = 4L * std::max(1, workerCount);
  return static_cast<int>(std::max(1L, (static_cast<long>(count) + chunks - 1) / chunks));
}

void SerialTaskSystem::parallelFor(int count, int grainSize, const std::function<void(int, int)>& body) {
  if (count <= 0) return;
  const int grain = chunkSize(count, grainSize, 1);
  for (int begin = 0; begin < count; begin += std::min(grain, count - begin)) {
    body(begin, begin + std::min(grain, count - begin));
  }
}

TaskSystem& serialTaskSystem() {
  static SerialTaskSystem instance;
  return instance;
}

struct ThreadPoolTaskSystem::Job {
  const std::function<void(int, int)>* body = nullptr;
  Segment* segments = nullptr;
  int segmentCount = 0;
  int count = 0;
  int grain = 1;
  std::atomic<bool> failed{false};
  std::mutex errorMutex;
  std::exception_ptr error;

  // Claims chunks, own segment first, then the others' in turn, until none are left (or one has
  // thrown). Called by the caller (self 0) and the workers (self 1..).
  void run(int self) {
    for (int k = 0; k < segmentCount; ++k) {
      Segment& seg = segments[(self + k) % segmentCount];
      for (;;) {
        if (failed.load(std::memory_order_relaxed)) return;
        if (seg.next.load(std::memory_order_relaxed) >= seg.end) break;  // spare the RMW on a drained segment
        const int c = seg.next.fetch_add(1, std::memory_order_relaxed);
        if (c >= seg.end) break;
        const long begin = static_cast<long>(c) * grain;
        const long end = std::min<long>(begin + grain, count);
        try {
          (*body)(static_cast<int>(begin), static_cast<int>(end));
        } catch (...) {
          const std::lock_guard<std::mutex> lock(errorMutex);
          if (!error) error = std::current_exception();
          failed.store(true, std::memory_order_relaxed);
        }
      }
    }
  }
};

namespace {
// The pool whose job the current thread is running (workers: always their pool). A nested
// parallelFor on the same pool must run inline: waiting for the pool from inside it would deadlock.
thread_local const ThreadPoolTaskSystem* tlsActivePool = nullptr;
}  // namespace

namespace {

void cpuRelax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

}  // namespace

ThreadPoolTaskSystem::ThreadPoolTaskSystem(int threads)
    : workerCount_(std::max(1, threads)), segments_(static_cast<size_t>(workerCount_)) {
  threads_.reserve(static_cast<size_t>(workerCount_ - 1));
  for (int i = 1; i < workerCount_; ++i) threads_.emplace_back([this, i] { workerLoop(i); });
}

ThreadPoolTaskSystem::~ThreadPoolTaskSystem() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stop_.store(true);
  }
  wake_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void ThreadPoolTaskSystem::workerLoop(int self) {
  tlsActivePool = this;
  unsigned long seen = 0;
  for (;;) {
    // Poll for a new job for a while, then sleep until one is published.
    const auto spinUntil = std::chrono::steady_clock::now() + std::chrono::microseconds(kSpinMicroseconds);
    for (int k = 0; generation_.load() == seen && !stop_.load(); ++k) {
      cpuRelax();
      if ((k & 255) == 255 && std::chrono::steady_clock::now() > spinUntil) {
        std::unique_lock<std::mutex> lock(mutex_);
        sleepers_.fetch_add(1);  // seq_cst: before re-reading generation_ (see parallelFor)
        wake_.wait(lock, [&] { return stop_.load() || generation_.load() != seen; });
        sleepers_.fetch_sub(1);
        break;
      }
    }
    if (stop_.load()) return;
    seen = generation_.load();
    // Announce before reading job_ (both seq_cst): the caller retires a job by clearing job_ and
    // then waiting for busyWorkers_ == 0, so a worker either is counted or sees the job retired
    // (null, or a newer job, which is just as valid to help with).
    busyWorkers_.fetch_add(1);
    if (Job* job = job_.load()) job->run(self);
    busyWorkers_.fetch_sub(1);
  }
}

void ThreadPoolTaskSystem::parallelFor(int count, int grainSize, const std::function<void(int, int)>& body) {
  if (count <= 0) return;
  const int grain = chunkSize(count, grainSize, workerCount_);
  const int chunkCount = static_cast<int>((static_cast<long>(count) + grain - 1) / grain);
  if (threads_.empty() || chunkCount == 1 || tlsActivePool == this) {
    SerialTaskSystem().parallelFor(count, grain, body);
    return;
  }

  const std::lock_guard<std::mutex> submit(submitMutex_);
  // Segment w: chunks [w·C/W, (w+1)·C/W), a pure function of (count, grain, workers). No worker
  // touches segments_ now: the previous job was retired with busyWorkers_ == 0.
  const int segmentCount = std::min(workerCount_, chunkCount);
  for (int w = 0; w < segmentCount; ++w) {
    segments_[w].next.store(static_cast<int>(static_cast<long>(chunkCount) * w / segmentCount), std::memory_order_relaxed);
    segments_[w].end = static_cast<int>(static_cast<long>(chunkCount) * (w + 1) / segmentCount);
  }
  Job job;
  job.body = &body;
  job.segments = segments_.data();
  job.segmentCount = segmentCount;
  job.count = count;
  job.grain = grain;
  job_.store(&job);  // seq_cst: publishes the segments with the job
  generation_.fetch_add(1);
  // A worker increments sleepers_ before its last look at generation_ (all seq_cst), so either it
  // sees the new generation or we see it sleeping; locking the mutex orders the notify after its wait.
  if (sleepers_.load() > 0) {
    { const std::lock_guard<std::mutex> lock(mutex_); }
    wake_.notify_all();
  }

  const ThreadPoolTaskSystem* const previous = tlsActivePool;  // the caller may be another pool's worker
  tlsActivePool = this;
  job.run(0);
  tlsActivePool = previous;

  // Retire the job: once job_ is null no worker can pick it up, and busyWorkers_ == 0 means no
  // worker still touches it (it lives on this stack frame). Workers finish at most one range each.
  job_.store(nullptr);
  for (int k = 0; busyWorkers_.load() != 0; ++k) {
    if (k < 4096) {
      cpuRelax();
    } else {
      std::this_thread::yield();  // a worker was descheduled mid-range: give it the core
    }
  }
  if (job.error) std::rethrow_exception(job.error);
}

}  // namespace cleave
