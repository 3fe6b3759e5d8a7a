// Serial and thread-pool TaskSystems (see tasks.h).
#include "cleave/tasks.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <stdexcept>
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

void TaskSystem::parallelRounds(int rounds, const RoundLoop* loops, int loopCount) {
  for (int round = 0; round < rounds; ++round) {
    for (int l = 0; l < loopCount; ++l) {
      const RoundLoop& loop = loops[l];
      parallelFor(loop.count, loop.grainSize, [&loop, round](int b, int e) { (*loop.body)(round, b, e); });
    }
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
    : workerCount_(std::max(1, threads)),
      mailboxes_(static_cast<size_t>(workerCount_)),
      absent_(static_cast<size_t>(workerCount_), 0) {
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

ThreadPoolTaskSystem::Phase ThreadPoolTaskSystem::phaseOf(const Job& job, int k) const {
  Phase phase;
  phase.loop = &job.loops[k % job.loopCount];
  phase.round = k / job.loopCount;
  const int count = phase.loop->count;
  if (count <= 0) return phase;
  phase.grain = chunkSize(count, phase.loop->grainSize, workerCount_);
  phase.chunks = static_cast<int>((static_cast<long>(count) + phase.grain - 1) / phase.grain);
  phase.segments = std::min(workerCount_, phase.chunks);
  return phase;
}

// Claims and runs chunks of `owner`'s segment of phase k while more than `leave` are unclaimed.
void ThreadPoolTaskSystem::runSegment(const Phase& phase, int k, int owner, int leave) {
  std::atomic<int>& next = mailboxes_[owner].next[k & 1];
  const int end = phase.end(owner);
  const RoundLoop& loop = *phase.loop;
  for (;;) {
    if (failed_.load(std::memory_order_relaxed)) return;
    int c = next.load(std::memory_order_relaxed);
    if (c >= end - leave) return;  // spare the RMW on a drained segment
    if (leave == 0) {
      c = next.fetch_add(1, std::memory_order_relaxed);
      if (c >= end) return;
    } else if (!next.compare_exchange_weak(c, c + 1, std::memory_order_relaxed)) {
      continue;  // taking over: claim only a chunk that leaves more than `leave` unclaimed
    }
    const long begin = static_cast<long>(c) * phase.grain;
    const long stop = std::min<long>(begin + phase.grain, loop.count);
    try {
      (*loop.body)(phase.round, static_cast<int>(begin), static_cast<int>(stop));
    } catch (...) {
      const std::lock_guard<std::mutex> lock(errorMutex_);
      if (!error_) error_ = std::current_exception();
      failed_.store(true, std::memory_order_relaxed);
    }
  }
}

// A thread's own segment to the end, then the others' while at least half of one is unclaimed (whole,
// from phase 1 on, the segments of a thread withdrawn from the job). A chunk taken over carries its
// data to another core, and back in the next pass (the same ranges go to the same threads call after
// call): with the VM's two vCPUs placed far apart (a 400 ns cache-line round trip) taking over the
// last chunks of each pass made the 2-thread dumbbell step slower than never taking over (speed-up
// 1.40–1.50 against 1.53–1.58), and this rule 1.54–1.61. It still takes over a segment whose thread
// is far behind (woken late, or descheduled).
void ThreadPoolTaskSystem::runPhase(const Phase& phase, int k, int self, bool absenceKnown) {
  for (int d = 0; d < phase.segments; ++d) {
    const int owner = (self + d) % phase.segments;
    const bool whole = owner == self || (absenceKnown && absent_[static_cast<size_t>(owner)] != 0);
    runSegment(phase, k, owner, whole ? 0 : (phase.end(owner) - phase.begin(owner)) / 2);
  }
}

// Before w's segment of phase k can be claimed: set by the caller for phases 0 and 1, then by each
// thread (by the caller for a withdrawn one) during phase k − 1, when no one claims from that counter
// (it last served phase k − 2, which everyone finished before the barrier ahead of phase k − 1).
void ThreadPoolTaskSystem::resetClaims(const Job& job, int k, int w) {
  if (k >= job.phaseCount) return;
  mailboxes_[static_cast<size_t>(w)].next[k & 1].store(phaseOf(job, k).begin(w), std::memory_order_relaxed);
}

// The barrier after phase k: every thread in the job has finished it. Whom the caller withdrew is
// known once the caller has finished phase 0 (it withdraws before it reports the phase finished).
void ThreadPoolTaskSystem::waitForPhase(const Job& job, int k, int self) {
  const unsigned long target = job.firstPhase + static_cast<unsigned long>(k) + 1;
  for (int w = self == 0 ? 1 : 0; w < job.postCount; ++w) {
    if (w == self || (w > 0 && absent_[static_cast<size_t>(w)] != 0)) continue;
    const std::atomic<unsigned long>& finished = mailboxes_[static_cast<size_t>(w)].finished;
    for (int spin = 0; finished.load(std::memory_order_acquire) < target; ++spin) {
      if (spin < 4096) {
        cpuRelax();
      } else {
        std::this_thread::yield();  // a thread was descheduled mid-range: give it the core
      }
    }
  }
}

void ThreadPoolTaskSystem::runJob(const Job& job, int self) {
  Mailbox& box = mailboxes_[static_cast<size_t>(self)];
  const int phaseCount = job.phaseCount;
  for (int k = 0; k < phaseCount; ++k) {
    if (k > 0) {
      resetClaims(job, k + 1, self);
      if (self == 0)
        for (int w = 1; w < job.postCount; ++w)
          if (absent_[static_cast<size_t>(w)] != 0) resetClaims(job, k + 1, w);
    }
    const Phase phase = phaseOf(job, k);
    runPhase(phase, k, self, k > 0);
    if (self == 0 && k == 0) {
      // Withdraw the job from workers that have not taken it and run what is left of their segments
      // (others may still take chunks of them).
      for (int w = 1; w < job.postCount; ++w) {
        Mailbox& m = mailboxes_[static_cast<size_t>(w)];
        unsigned long posted = job.number | kPosted;
        if (m.state.compare_exchange_strong(posted, job.number | kWithdrawn, std::memory_order_acq_rel)) {
          absent_[static_cast<size_t>(w)] = 1;
          if (w < phase.segments) runSegment(phase, k, w, 0);
        }
      }
    }
    // After its last phase a worker is done with the job, which the caller may then end: no more reads.
    box.finished.store(job.firstPhase + static_cast<unsigned long>(k) + 1, std::memory_order_release);
    if (self != 0 && k + 1 == phaseCount) return;
    waitForPhase(job, k, self);
  }
}

void ThreadPoolTaskSystem::workerLoop(int self) {
  tlsActivePool = this;
  Mailbox& box = mailboxes_[static_cast<size_t>(self)];
  for (;;) {
    // Poll the mailbox for a posted job for a while, then sleep until one is posted.
    unsigned long state = box.state.load(std::memory_order_acquire);
    const auto spinUntil = std::chrono::steady_clock::now() + std::chrono::microseconds(kSpinMicroseconds);
    for (int k = 0; (state & kPhaseMask) != kPosted && !stop_.load(std::memory_order_relaxed); ++k) {
      cpuRelax();
      if ((k & 255) == 255 && std::chrono::steady_clock::now() > spinUntil) {
        std::unique_lock<std::mutex> lock(mutex_);
        sleepers_.fetch_add(1);  // seq_cst: before re-reading the mailbox (see post)
        wake_.wait(lock, [&] { return stop_.load() || (box.state.load() & kPhaseMask) == kPosted; });
        sleepers_.fetch_sub(1);
      }
      state = box.state.load(std::memory_order_acquire);
    }
    if (stop_.load()) return;
    // Take the job unless the caller has withdrawn it meanwhile (it then runs this segment itself).
    const unsigned long job = state & ~kPhaseMask;
    if (!box.state.compare_exchange_strong(state, job | kTaken, std::memory_order_acq_rel)) continue;
    runJob(*box.job, self);
  }
}

void ThreadPoolTaskSystem::parallelFor(int count, int grainSize, const std::function<void(int, int)>& body) {
  if (count <= 0) return;
  const std::function<void(int, int, int)> roundBody = [&body](int, int b, int e) { body(b, e); };
  const RoundLoop loop{count, grainSize, &roundBody};
  parallelRounds(1, &loop, 1);
}

void ThreadPoolTaskSystem::parallelRounds(int rounds, const RoundLoop* loops, int loopCount) {
  if (rounds <= 0 || loopCount <= 0) return;
  if (rounds > (1 << 30) / loopCount) throw std::invalid_argument("parallelRounds: rounds × loops exceeds 2^30");
  Job job;
  job.loops = loops;
  job.loopCount = loopCount;
  job.phaseCount = rounds * loopCount;
  for (int l = 0; l < loopCount; ++l) job.postCount = std::max(job.postCount, phaseOf(job, l).segments);
  if (threads_.empty() || job.postCount <= 1 || tlsActivePool == this) {
    // Inline, in ascending order, with the ranges the pool would give.
    for (int k = 0; k < job.phaseCount; ++k) {
      const Phase phase = phaseOf(job, k);
      for (int c = 0; c < phase.chunks; ++c) {
        const long begin = static_cast<long>(c) * phase.grain;
        (*phase.loop->body)(phase.round, static_cast<int>(begin),
                            static_cast<int>(std::min<long>(begin + phase.grain, phase.loop->count)));
      }
    }
    return;
  }

  const std::lock_guard<std::mutex> submit(submitMutex_);
  // No worker touches a mailbox now: the last job ended with each of its workers done or withdrawn from.
  job.number = ++jobNumber_ << 3;
  job.firstPhase = phaseNumber_ + 1;
  phaseNumber_ += static_cast<unsigned long>(job.phaseCount);
  failed_.store(false, std::memory_order_relaxed);
  error_ = nullptr;
  for (int w = 0; w < job.postCount; ++w) {
    Mailbox& m = mailboxes_[static_cast<size_t>(w)];
    resetClaims(job, 0, w);
    resetClaims(job, 1, w);
    m.job = &job;
    absent_[static_cast<size_t>(w)] = 0;
  }
  // seq_cst: publishes every mailbox's counters with the job. A worker increments sleepers_ before its
  // last look at its mailbox (all seq_cst), so either it sees the job or we see it sleeping; locking
  // the mutex orders the notify after its wait.
  for (int w = 1; w < job.postCount; ++w) mailboxes_[static_cast<size_t>(w)].state.store(job.number | kPosted);
  if (sleepers_.load() > 0) {
    { const std::lock_guard<std::mutex> lock(mutex_); }
    wake_.notify_all();
  }

  const ThreadPoolTaskSystem* const previous = tlsActivePool;  // the caller may be another pool's worker
  tlsActivePool = this;
  runJob(job, 0);               // returns once every worker in the job has finished its last phase
  tlsActivePool = previous;     // only now: the withdrawn segments' bodies may nest parallelFor too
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
