// ThreadPoolTaskSystem (see thread_pool.h): mailboxes, phases and barriers.
#include "cleave/thread_pool.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#if defined(__linux__)
#include <fcntl.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace cleave {

namespace {

// Mailbox::state: the job's number × 2^24, the gate (the first phase a worker taking the job now is in)
// × 8 and a flag (posted, taken, withdrawn).
constexpr unsigned long kPosted = 1, kTaken = 2, kWithdrawn = 3;
constexpr unsigned long kFlagMask = 7;
constexpr int kGateShift = 3, kJobShift = 24;
constexpr unsigned long kFlagAndGateMask = (1UL << kJobShift) - 1;
constexpr int kMaxPhases = 1 << (kJobShift - kGateShift - 1);
unsigned long gateBits(int k) { return static_cast<unsigned long>(k) << kGateShift; }
int gateOf(unsigned long state) { return static_cast<int>((state & kFlagAndGateMask) >> kGateShift); }

// The pool whose job the current thread is running (workers: always their pool). A nested
// parallelFor on the same pool must run inline: waiting for the pool from inside it would deadlock.
thread_local const void* tlsActivePool = nullptr;

// Nanoseconds thread `tid` of this process has spent runnable but waiting for a core, from the
// scheduler's statistics (/proc/self/task/TID/schedstat, second field); -1 where unavailable. The kernel
// adds a wait when the thread gets a core back, so the figure is exact once the thread has run again;
// its time on a core (the first field) is brought up to date only at ticks and switches.
long queuedNs(long tid) {
#if defined(__linux__)
  if (tid <= 0) return -1;
  char path[64];
  std::snprintf(path, sizeof path, "/proc/self/task/%ld/schedstat", tid);
  const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  char text[128];
  const ssize_t n = ::read(fd, text, sizeof text - 1);
  ::close(fd);
  if (n <= 0) return -1;
  text[n] = 0;
  unsigned long long onCpu = 0, queued = 0;
  return std::sscanf(text, "%llu %llu", &onCpu, &queued) == 2 ? static_cast<long>(queued) : -1;
#else
  (void)tid;
  return -1;
#endif
}

void cpuRelax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

}  // namespace

// Everything the pool's threads share, behind the public class so that thread_pool.h needs no
// <thread>, <mutex> or <atomic>.
struct ThreadPoolTaskSystem::Pool {
  using RoundLoop = TaskSystem::RoundLoop;
  static constexpr int kSpinMicroseconds = 100;  // idle workers poll this long before they sleep
  // After a barrier wait this long (after spinning), a thread looks at the thread it waited for: if that
  // thread spent most of the wait queued for a core (descheduled: another process, or this pool's other
  // thread, had it), the caller runs the next jobs alone (serialJobs_), doubling the spell at each such
  // loss.
  static constexpr int kStallMicroseconds = 100;
  // A loss costs up to a scheduler time slice (milliseconds, a whole step of a mid-sized body), so a
  // spell is long enough to pay for it: 64 jobs at first, up to 2048 (a few seconds of a game's steps).
  static constexpr int kMinSerialJobs = 64, kMaxSerialJobs = 2048;

  Pool(int threads, bool runAloneAfterStalls);
  ~Pool();
  void parallelFor(int count, int grainSize, const std::function<void(int begin, int end)>& body);
  void parallelRounds(int rounds, const RoundLoop* loops, int loopCount);

  // A posted job, on the caller's stack: `phaseCount` loops run one after another (phase k runs
  // loops[k % loopCount] for round k / loopCount). Phases are numbered across jobs from 1, so a
  // thread's "finished phase" count never repeats. On a cache line of its own: the workers read it
  // in every phase, while the caller writes its stack around it.
  struct alignas(64) Job {
    const RoundLoop* loops = nullptr;
    int loopCount = 0;
    int phaseCount = 0;
    int postCount = 0;               // threads in the job (the caller and mailboxes 1..postCount−1)
    unsigned long number = 0;        // the job's number × 2^24 (see Mailbox::state)
    unsigned long firstPhase = 0;    // the pool-wide number of phase 0
  };
  // One thread's part of a job: everything a worker reads to start lies on the first cache line,
  // written by the caller just before it posts; its claims run on that line too. It reports each phase
  // finished on a second line, which the others poll without taking the first from it.
  struct alignas(64) Mailbox {
    std::atomic<unsigned long> state{0};  // job number, gate and flag (posted, taken, withdrawn)
    std::atomic<int> next[2] = {};        // the next chunk of this thread's segment, even / odd phases
    const Job* job = nullptr;
    alignas(64) std::atomic<unsigned long> finished{0};  // the number of the last phase it finished
  };
  // Chunk geometry of one phase; segment w is chunks [w·C/S, (w+1)·C/S) for w < S.
  struct Phase {
    const RoundLoop* loop = nullptr;
    int round = 0, grain = 1, chunks = 0, segments = 0;
    int begin(int w) const { return w < segments ? static_cast<int>(static_cast<long>(chunks) * w / segments) : 0; }
    int end(int w) const { return w < segments ? static_cast<int>(static_cast<long>(chunks) * (w + 1) / segments) : 0; }
  };

  Phase phaseOf(const Job& job, int k) const;
  void runJob(const Job& job, int self, int gate);  // phases gate.., with the barriers between them
  void runPhase(const Phase& phase, int k, int self);
  void runSegment(const Phase& phase, int k, int owner, int leave);  // claims while > leave unclaimed
  void runInline(const Job& job);
  void resetClaims(const Job& job, int k, int w);                   // w's counter for phase k
  bool inPhase(const Job& job, int w, int k) const;
  void waitForPhase(const Job& job, int k, int self, std::uint64_t& present);
  void workerLoop(int self);

  int workerCount_ = 1;
  const bool runAloneAfterStalls_ = true;
  std::vector<std::thread> threads_;
  std::vector<Mailbox> mailboxes_;       // #threads; [0] holds the caller's segment
  std::vector<unsigned char> callerSeesIn_;  // the caller's: workers known to be in the job in flight
  unsigned long jobNumber_ = 0;          // of the last job posted (under submitMutex_)
  unsigned long phaseNumber_ = 0;        // of the last phase posted (under submitMutex_)
  std::mutex submitMutex_;               // one job at a time
  int serialJobs_ = 0;                   // jobs the caller still runs alone (under submitMutex_)
  int serialSpell_ = 0;                  // the length of the last such spell (under submitMutex_)
  int cleanJobs_ = 0;                    // jobs since the last loss (under submitMutex_)
  std::vector<std::atomic<long>> tids_;  // kernel thread ids: [0] the caller of the job in flight, then the workers
  alignas(64) std::atomic<bool> stalled_{false};  // a thread of the job in flight waited on a descheduled one
  std::mutex mutex_;                     // with wake_: sleeping workers
  std::condition_variable wake_;
  // Whether a notify is on its way to the sleeping workers (under mutex_; a worker clears it before it
  // waits): jobs posted while a woken worker is not yet up do not notify again (a notify is a system call
  // on the caller's path, and a worker takes longer to wake than several short jobs last; docs/threads.md).
  bool wakeSent_ = false;
  std::mutex errorMutex_;  // with error_: the first exception of the job in flight
  std::exception_ptr error_;
  alignas(64) std::atomic<bool> failed_{false};  // a body of the job in flight has thrown
  alignas(64) std::atomic<int> sleepers_{0};     // workers waiting on wake_
  std::atomic<bool> stop_{false};
};


ThreadPoolTaskSystem::Pool::Pool(int threads, bool runAloneAfterStalls)
    : workerCount_(std::max(1, threads)),
      runAloneAfterStalls_(runAloneAfterStalls),
      mailboxes_(static_cast<size_t>(workerCount_)),
      callerSeesIn_(static_cast<size_t>(workerCount_), 0),
      tids_(static_cast<size_t>(workerCount_)) {
  threads_.reserve(static_cast<size_t>(workerCount_ - 1));
  for (int i = 1; i < workerCount_; ++i) threads_.emplace_back([this, i] { workerLoop(i); });
}

ThreadPoolTaskSystem::Pool::~Pool() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stop_.store(true);
  }
  wake_.notify_all();
  for (std::thread& t : threads_) t.join();
}

ThreadPoolTaskSystem::Pool::Phase ThreadPoolTaskSystem::Pool::phaseOf(const Job& job, int k) const {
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
void ThreadPoolTaskSystem::Pool::runSegment(const Phase& phase, int k, int owner, int leave) {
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

// A thread's own segment to the end, then the others' while at least half of one is unclaimed. A chunk
// taken over carries its data to another core, and back in the next pass (the same ranges go to the
// same threads call after call): with the VM's two vCPUs placed far apart (a 400 ns cache-line round
// trip) taking over the last chunks of each pass made the 2-thread dumbbell step slower than never
// taking over (speed-up 1.40–1.50 against 1.53–1.58), and this rule 1.54–1.61. It still takes over a
// segment whose thread is far behind (woken late, or descheduled).
void ThreadPoolTaskSystem::Pool::runPhase(const Phase& phase, int k, int self) {
  for (int d = 0; d < phase.segments; ++d) {
    const int owner = (self + d) % phase.segments;
    runSegment(phase, k, owner, owner == self ? 0 : (phase.end(owner) - phase.begin(owner)) / 2);
  }
}

// Before w's segment of phase k can be claimed: set by the caller for phases 0 and 1, then during phase
// k − 1 by w itself once it is in the job and by the caller while it may not be, when no one claims
// from that counter (it last served phase k − 2, which everyone in the job finished before the barrier
// ahead of phase k − 1).
void ThreadPoolTaskSystem::Pool::resetClaims(const Job& job, int k, int w) {
  if (k >= job.phaseCount) return;
  mailboxes_[static_cast<size_t>(w)].next[k & 1].store(phaseOf(job, k).begin(w), std::memory_order_relaxed);
}

// Whether worker w is in phase k of the job (it took the job at a gate ≤ k). Read by a worker once the
// caller has finished phase k, which settles it (see runJob).
bool ThreadPoolTaskSystem::Pool::inPhase(const Job& job, int w, int k) const {
  const unsigned long state = mailboxes_[static_cast<size_t>(w)].state.load(std::memory_order_acquire);
  return (state & ~kFlagAndGateMask) == job.number && (state & kFlagMask) == kTaken && gateOf(state) <= k;
}

// The barrier after phase k (k < 0: none): every thread in phase k has finished it. `present` caches, for
// the first 64 threads, those known to be in the job (they stay in it).
void ThreadPoolTaskSystem::Pool::waitForPhase(const Job& job, int k, int self, std::uint64_t& present) {
  if (k < 0) return;
  const unsigned long target = job.firstPhase + static_cast<unsigned long>(k) + 1;
  // Spin, then yield the core (a thread descheduled mid-range may be waiting for it), then after 1 ms
  // sleep. A wait past kStallMicroseconds is a loss if the thread waited for spent most of it queued for
  // a core, which is known once it has finished (it had to get a core back to finish).
  auto await = [&](int w) {
    const std::atomic<unsigned long>& finished = mailboxes_[static_cast<size_t>(w)].finished;
    const long tid = tids_[static_cast<size_t>(w)].load(std::memory_order_relaxed);
    std::chrono::steady_clock::time_point since;
    long queuedSince = -1;
    for (int spin = 0; finished.load(std::memory_order_acquire) < target; ++spin) {
      if (spin < 4096) {
        cpuRelax();
        continue;
      }
      if (spin == 4096) {
        since = std::chrono::steady_clock::now();
        queuedSince = queuedNs(tid);
      }
      if (std::chrono::steady_clock::now() - since < std::chrono::milliseconds(1)) {
        std::this_thread::yield();
      } else {
        std::this_thread::sleep_for(std::chrono::microseconds(20));
      }
    }
    if (queuedSince < 0) return;
    const long waitedNs =
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - since).count();
    if (waitedNs < 1000L * kStallMicroseconds) return;
    const long queued = queuedNs(tid);
    if (queued >= 0 && 2 * (queued - queuedSince) > waitedNs) stalled_.store(true, std::memory_order_relaxed);
  };
  if (self != 0) await(0);  // first the caller: after it, who is in phase k is settled
  for (int w = 1; w < job.postCount; ++w) {
    if (w == self) continue;
    const bool known = w < 64 && (present >> w & 1) != 0;
    if (!known) {
      if (self == 0 ? !callerSeesIn_[static_cast<size_t>(w)] : !inPhase(job, w, k)) continue;
      if (w < 64) present |= std::uint64_t{1} << w;
    }
    await(w);
  }
}

// Every phase of the job from `gate` on, with the barriers between them. The caller (self 0) runs all of
// them; a worker from the gate at which it took the job. At the end of each phase the caller moves the
// gate of each worker that has not taken the job one phase on (or withdraws the job from it after the
// last) and runs what is left of its segment; a worker that took the job meanwhile is in that phase.
void ThreadPoolTaskSystem::Pool::runJob(const Job& job, int self, int gate) {
  Mailbox& box = mailboxes_[static_cast<size_t>(self)];
  const int phaseCount = job.phaseCount;
  std::uint64_t present = 1;  // the caller
  waitForPhase(job, gate - 1, self, present);
  for (int k = gate; k < phaseCount; ++k) {
    if (k > 0) resetClaims(job, k + 1, self);
    if (self == 0 && k > 0)
      for (int w = 1; w < job.postCount; ++w)
        if (!callerSeesIn_[static_cast<size_t>(w)]) resetClaims(job, k + 1, w);
    const Phase phase = phaseOf(job, k);
    runPhase(phase, k, self);
    if (self == 0) {
      const bool last = k + 1 == phaseCount;
      for (int w = 1; w < job.postCount; ++w) {
        if (callerSeesIn_[static_cast<size_t>(w)]) continue;
        Mailbox& m = mailboxes_[static_cast<size_t>(w)];
        unsigned long posted = job.number | gateBits(k) | kPosted;
        const unsigned long moved = last ? job.number | gateBits(k) | kWithdrawn : job.number | gateBits(k + 1) | kPosted;
        if (m.state.compare_exchange_strong(posted, moved, std::memory_order_acq_rel)) {
          if (w < phase.segments) runSegment(phase, k, w, 0);  // (others may still take chunks of it)
        } else {
          callerSeesIn_[static_cast<size_t>(w)] = 1;  // it took the job at gate k or before
        }
      }
    }
    // After its last phase a worker is done with the job, which the caller may then end: no more reads.
    box.finished.store(job.firstPhase + static_cast<unsigned long>(k) + 1, std::memory_order_release);
    if (self != 0 && k + 1 == phaseCount) return;
    waitForPhase(job, k, self, present);
  }
}

// In ascending order on the calling thread, with the ranges the pool would give.
void ThreadPoolTaskSystem::Pool::runInline(const Job& job) {
  for (int k = 0; k < job.phaseCount; ++k) {
    const Phase phase = phaseOf(job, k);
    SerialTaskSystem().parallelFor(phase.loop->count, phase.grain,
                                   [&phase](int b, int e) { (*phase.loop->body)(phase.round, b, e); });
  }
}

void ThreadPoolTaskSystem::Pool::workerLoop(int self) {
  tlsActivePool = this;
#if defined(__linux__)
  tids_[static_cast<size_t>(self)].store(static_cast<long>(syscall(SYS_gettid)), std::memory_order_relaxed);
#endif
  Mailbox& box = mailboxes_[static_cast<size_t>(self)];
  for (;;) {
    // Poll the mailbox for a posted job for a while, then sleep until one is posted. Woken, it polls
    // again even if that job is gone (the caller ran it while it woke): the next one is near.
    unsigned long state = box.state.load(std::memory_order_acquire);
    auto spinUntil = std::chrono::steady_clock::now() + std::chrono::microseconds(kSpinMicroseconds);
    for (int k = 0; (state & kFlagMask) != kPosted && !stop_.load(std::memory_order_relaxed); ++k) {
      cpuRelax();
      if ((k & 255) == 255 && std::chrono::steady_clock::now() > spinUntil) {
        {
          std::unique_lock<std::mutex> lock(mutex_);
          sleepers_.fetch_add(1);  // seq_cst: before re-reading the mailbox (see parallelRounds)
          wakeSent_ = false;       // a notify sent before this worker waits would not wake it
          if (!stop_.load() && (box.state.load() & kFlagMask) != kPosted) wake_.wait(lock);
          sleepers_.fetch_sub(1);
        }
        spinUntil = std::chrono::steady_clock::now() + std::chrono::microseconds(kSpinMicroseconds);
      }
      state = box.state.load(std::memory_order_acquire);
    }
    if (stop_.load()) return;
    // Take the job at its gate unless the caller has moved the gate or withdrawn the job meanwhile.
    if (!box.state.compare_exchange_strong(state, (state & ~kFlagMask) | kTaken, std::memory_order_acq_rel)) continue;
    runJob(*box.job, self, gateOf(state));
  }
}

void ThreadPoolTaskSystem::Pool::parallelFor(int count, int grainSize, const std::function<void(int, int)>& body) {
  if (count <= 0) return;
  const std::function<void(int, int, int)> roundBody = [&body](int, int b, int e) { body(b, e); };
  const RoundLoop loop{count, grainSize, &roundBody};
  parallelRounds(1, &loop, 1);
}

void ThreadPoolTaskSystem::Pool::parallelRounds(int rounds, const RoundLoop* loops, int loopCount) {
  if (rounds <= 0 || loopCount <= 0) return;
  if (rounds > kMaxPhases / loopCount) throw std::invalid_argument("parallelRounds: rounds × loops exceeds 2^20");
  Job job;
  job.loops = loops;
  job.loopCount = loopCount;
  job.phaseCount = rounds * loopCount;
  for (int l = 0; l < loopCount; ++l) job.postCount = std::max(job.postCount, phaseOf(job, l).segments);
  if (threads_.empty() || job.postCount <= 1 || tlsActivePool == this) {
    runInline(job);
    return;
  }

  std::unique_lock<std::mutex> submit(submitMutex_);
  if (serialJobs_ > 0) {
    // The workers lost their cores lately: the caller alone, with the same ranges (so the same results).
    --serialJobs_;
    submit.unlock();
    const void* const previous = tlsActivePool;
    tlsActivePool = this;  // a nested call runs inline too, instead of waiting for submitMutex_
    try {
      runInline(job);
    } catch (...) {
      tlsActivePool = previous;
      throw;
    }
    tlsActivePool = previous;
    return;
  }
  stalled_.store(false, std::memory_order_relaxed);
#if defined(__linux__)
  tids_[0].store(static_cast<long>(syscall(SYS_gettid)), std::memory_order_relaxed);  // published with the job
#endif
  // No worker touches a mailbox now: the last job ended with each of its workers done or withdrawn from.
  job.number = ++jobNumber_ << kJobShift;
  job.firstPhase = phaseNumber_ + 1;
  phaseNumber_ += static_cast<unsigned long>(job.phaseCount);
  failed_.store(false, std::memory_order_relaxed);
  error_ = nullptr;
  for (int w = 0; w < job.postCount; ++w) {
    Mailbox& m = mailboxes_[static_cast<size_t>(w)];
    resetClaims(job, 0, w);
    resetClaims(job, 1, w);
    m.job = &job;
    callerSeesIn_[static_cast<size_t>(w)] = 0;
  }
  // seq_cst: publishes every mailbox's counters with the job. A worker increments sleepers_ before its
  // last look at its mailbox (all seq_cst), so either it sees the job or we see it sleeping; locking
  // the mutex orders the notify after its wait.
  for (int w = 1; w < job.postCount; ++w) mailboxes_[static_cast<size_t>(w)].state.store(job.number | gateBits(0) | kPosted);
  if (sleepers_.load() > 0) {
    bool notify = false;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      notify = !std::exchange(wakeSent_, true);
    }
    if (notify) wake_.notify_all();
  }

  const void* const previous = tlsActivePool;  // the caller may be another pool's worker
  tlsActivePool = this;
  runJob(job, 0, 0);            // returns once every worker in the job has finished its last phase
  tlsActivePool = previous;     // only now: the withdrawn segments' bodies may nest parallelFor too
  if (stalled_.load(std::memory_order_relaxed) && runAloneAfterStalls_) {
    serialSpell_ = std::clamp(2 * serialSpell_, kMinSerialJobs, kMaxSerialJobs);
    serialJobs_ = serialSpell_;
    cleanJobs_ = 0;
  } else if (++cleanJobs_ >= 2 * std::max(serialSpell_, kMinSerialJobs)) {  // a calm spell halves the next
    serialSpell_ /= 2;
    cleanJobs_ = 0;
  }
  if (failed_.load(std::memory_order_relaxed)) {
    std::exception_ptr error;
    {
      const std::lock_guard<std::mutex> lock(errorMutex_);
      error = std::exchange(error_, nullptr);
    }
    std::rethrow_exception(error);
  }
}

ThreadPoolTaskSystem::ThreadPoolTaskSystem(int threads, bool runAloneAfterStalls)
    : pool_(std::make_unique<Pool>(threads, runAloneAfterStalls)) {}
ThreadPoolTaskSystem::~ThreadPoolTaskSystem() = default;
int ThreadPoolTaskSystem::workerCount() const { return pool_->workerCount_; }
void ThreadPoolTaskSystem::parallelFor(int count, int grainSize, const std::function<void(int, int)>& body) {
  pool_->parallelFor(count, grainSize, body);
}
void ThreadPoolTaskSystem::parallelRounds(int rounds, const RoundLoop* loops, int loopCount) {
  pool_->parallelRounds(rounds, loops, loopCount);
}

}  // namespace cleave
