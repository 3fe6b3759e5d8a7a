// Serial and thread-pool TaskSystems (see tasks.h).
#include "cleave/tasks.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <utility>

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

namespace {

// Mailbox phases (the low 3 bits of Mailbox::state; the rest is the job number).
constexpr unsigned long kPosted = 1, kTaken = 2, kWithdrawn = 3;
constexpr unsigned long kPhaseMask = 7;

// The pool whose job the current thread is running (workers: always their pool). A nested
// parallelFor on the same pool must run inline: waiting for the pool from inside it would deadlock.
thread_local const ThreadPoolTaskSystem* tlsActivePool = nullptr;

void cpuRelax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

}  // namespace

ThreadPoolTaskSystem::ThreadPoolTaskSystem(int threads)
    : workerCount_(std::max(1, threads)), mailboxes_(static_cast<size_t>(workerCount_)) {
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

// Claims and runs chunks of `seg` while more than `leave` are unclaimed (the job's fields come from
// the calling thread's own mailbox, `job`).
void ThreadPoolTaskSystem::runSegment(const Mailbox& job, Mailbox& seg, int leave) {
  const std::function<void(int, int)>& body = *job.body;
  for (;;) {
    if (failed_.load(std::memory_order_relaxed)) return;
    int c = seg.next.load(std::memory_order_relaxed);
    if (c >= seg.end - leave) return;  // spare the RMW on a drained segment
    if (leave == 0) {
      c = seg.next.fetch_add(1, std::memory_order_relaxed);
      if (c >= seg.end) return;
    } else if (!seg.next.compare_exchange_weak(c, c + 1, std::memory_order_relaxed)) {
      continue;  // taking over: claim only a chunk that leaves more than `leave` unclaimed
    }
    const long begin = static_cast<long>(c) * job.grain;
    const long end = std::min<long>(begin + job.grain, job.count);
    try {
      body(static_cast<int>(begin), static_cast<int>(end));
    } catch (...) {
      const std::lock_guard<std::mutex> lock(errorMutex_);
      if (!error_) error_ = std::current_exception();
      failed_.store(true, std::memory_order_relaxed);
    }
  }
}

// A thread's own segment to the end, then the others' while at least half of one is unclaimed. A chunk
// taken over carries its data to another core, and back in the next pass (the same ranges go to the
// same threads call after call): with the VM's two vCPUs placed far apart (a 400 ns cache-line round
// trip) taking over the last chunks of each pass made the 2-thread dumbbell step slower than never
// taking over (speed-up 1.40–1.50 against 1.53–1.58), and this rule 1.54–1.61. It still takes over a
// segment whose thread is far behind (woken late, or descheduled).
void ThreadPoolTaskSystem::runChunks(int self) {
  const Mailbox& job = mailboxes_[self];
  const int segmentCount = job.segmentCount;
  runSegment(job, mailboxes_[self], 0);
  for (int k = 1; k < segmentCount; ++k) {
    Mailbox& seg = mailboxes_[(self + k) % segmentCount];
    runSegment(job, seg, (seg.end - seg.begin) / 2);
  }
}

void ThreadPoolTaskSystem::workerLoop(int self) {
  tlsActivePool = this;
  Mailbox& box = mailboxes_[self];
  for (;;) {
    // Poll the mailbox for a posted job for a while, then sleep until one is posted.
    unsigned long state = box.state.load(std::memory_order_acquire);
    const auto spinUntil = std::chrono::steady_clock::now() + std::chrono::microseconds(kSpinMicroseconds);
    for (int k = 0; (state & kPhaseMask) != kPosted && !stop_.load(std::memory_order_relaxed); ++k) {
      cpuRelax();
      if ((k & 255) == 255 && std::chrono::steady_clock::now() > spinUntil) {
        std::unique_lock<std::mutex> lock(mutex_);
        sleepers_.fetch_add(1);  // seq_cst: before re-reading the mailbox (see parallelFor)
        wake_.wait(lock, [&] { return stop_.load() || (box.state.load() & kPhaseMask) == kPosted; });
        sleepers_.fetch_sub(1);
      }
      state = box.state.load(std::memory_order_acquire);
    }
    if (stop_.load()) return;
    // Take the job unless the caller has withdrawn it meanwhile (it then runs this segment itself).
    const unsigned long job = state & ~kPhaseMask;
    if (!box.state.compare_exchange_strong(state, job | kTaken, std::memory_order_acq_rel)) continue;
    runChunks(self);
    box.done.store(job, std::memory_order_release);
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
  // touches a mailbox now: the last job ended with each of its workers done or withdrawn from.
  const int segmentCount = std::min(workerCount_, chunkCount);
  const unsigned long job = ++jobNumber_ << 3;
  failed_.store(false, std::memory_order_relaxed);
  error_ = nullptr;
  for (int w = 0; w < segmentCount; ++w) {
    Mailbox& m = mailboxes_[w];
    m.begin = static_cast<int>(static_cast<long>(chunkCount) * w / segmentCount);
    m.end = static_cast<int>(static_cast<long>(chunkCount) * (w + 1) / segmentCount);
    m.next.store(m.begin, std::memory_order_relaxed);
    m.body = &body;
    m.count = count;
    m.grain = grain;
    m.segmentCount = segmentCount;
  }
  // seq_cst: publishes every mailbox's segment with the job. A worker increments sleepers_ before its
  // last look at its mailbox (all seq_cst), so either it sees the job or we see it sleeping; locking
  // the mutex orders the notify after its wait.
  for (int w = 1; w < segmentCount; ++w) mailboxes_[w].state.store(job | kPosted);
  if (sleepers_.load() > 0) {
    { const std::lock_guard<std::mutex> lock(mutex_); }
    wake_.notify_all();
  }

  const ThreadPoolTaskSystem* const previous = tlsActivePool;  // the caller may be another pool's worker
  tlsActivePool = this;
  runChunks(0);

  // Withdraw the job from workers that have not taken it and run what is left of their segments;
  // wait for those that have taken it (the job's body and segments must outlive their use).
  for (int w = 1; w < segmentCount; ++w) {
    Mailbox& m = mailboxes_[w];
    unsigned long posted = job | kPosted;
    if (m.state.compare_exchange_strong(posted, job | kWithdrawn, std::memory_order_acq_rel)) {
      runSegment(mailboxes_[0], m, 0);  // the rest of its segment (others may still take chunks of it)
      continue;
    }
    for (int k = 0; m.done.load(std::memory_order_acquire) != job; ++k) {
      if (k < 4096) {
        cpuRelax();
      } else {
        std::this_thread::yield();  // a worker was descheduled mid-range: give it the core
      }
    }
  }
  tlsActivePool = previous;  // only now: the withdrawn segments' bodies may nest parallelFor too
  if (failed_.load(std::memory_order_relaxed)) {
    std::exception_ptr error;
    {
      const std::lock_guard<std::mutex> lock(errorMutex_);
      error = std::exchange(error_, nullptr);
    }
    std::rethrow_exception(error);
  }
}

}  // namespace cleave
