// TaskSystem: injectable data parallelism for the solver's per-particle / per-cluster loops.
// A host (game engine, Bullet plugin) may implement it on its own job system; the core ships a
// serial one and a small std::thread pool.
//
// Determinism: kernels write per-index output slots only, so results do not depend on which thread
// runs which range nor on timing. Chunking is nonetheless a pure function of (count, grainSize,
// workerCount) — never of timing — so a body that accumulates per chunk also sees identical ranges
// from run to run with the same worker count.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace cleave {

class TaskSystem {
 public:
  virtual ~TaskSystem();
  // Number of threads that may run bodies concurrently (≥ 1, the calling thread included).
  virtual int workerCount() const = 0;
  // Calls body(begin, end) on disjoint contiguous ranges covering [0, count) exactly once and
  // returns when all have finished. Ranges have at most grainSize indices (grainSize ≤ 0: chosen
  // automatically, ~4 ranges per worker). count ≤ 0: body is not called. If a body throws, the
  // first exception is rethrown on the calling thread after all running ranges have finished;
  // ranges not yet started are then skipped.
  virtual void parallelFor(int count, int grainSize, const std::function<void(int begin, int end)>& body) = 0;

  // One loop of parallelRounds: body(round, begin, end) over [0, count) in ranges of at most grainSize.
  struct RoundLoop {
    int count = 0;
    int grainSize = 0;
    const std::function<void(int round, int begin, int end)>* body = nullptr;
  };
  // Runs, for round = 0, 1, …, rounds − 1, each of the loops in turn, as that many consecutive
  // parallelFor calls would: every range of one loop finishes before any range of the next starts,
  // and the ranges are the ones parallelFor(count, grainSize, …) gives. If a body throws, the later
  // loops are skipped and the first exception is rethrown as by parallelFor. The default makes those
  // parallelFor calls; a pool may run the whole sequence as one job, its threads meeting at a barrier
  // between loops instead of being handed a new job each time (the solver's iterations: two short
  // loops per iteration, tens of iterations per step).
  virtual void parallelRounds(int rounds, const RoundLoop* loops, int loopCount);
};

// Runs every range inline on the calling thread, in ascending order.
class SerialTaskSystem final : public TaskSystem {
 public:
  int workerCount() const override { return 1; }
  void parallelFor(int count, int grainSize, const std::function<void(int begin, int end)>& body) override;
};

// A fixed pool: `threads − 1` background threads plus the calling thread (threads < 1 → 1).
// parallelFor blocks the caller, which also runs ranges. Chunks are split into one contiguous segment
// per thread (the caller first); each thread claims from its own segment first and then helps with
// another's while at least half of it is unclaimed, so under even load a thread gets the same ranges
// from call to call (its caches keep its part of the body) and a thread far behind (woken late,
// descheduled) is taken over from. Low latency for the solver's many short
// loops (tens per step): each background thread has a mailbox, one cache line holding its segment and
// the job, and a job is posted to it with one store into that line; idle workers poll their mailbox for
// ~kSpinMicroseconds after their last job and only then sleep on a condition variable (so a stepping
// body keeps them awake, an idle pool costs nothing). A worker takes a posted job by marking its mailbox;
// once the caller has run out of chunks it withdraws the job from workers that have not taken it
// and waits, polling (yielding the core if it takes long), for those that have. parallelRounds is one
// such job of several loops: the threads that took it meet at a barrier after each loop, and a worker
// that takes it late joins at a later loop. A nested parallelFor or parallelRounds from inside a body (on
// any of this pool's threads) runs serially inline instead of deadlocking; concurrent calls from
// different outside threads are serialised. The pool must not be destroyed while a call on it is running.
class ThreadPoolTaskSystem final : public TaskSystem {
 public:
  explicit ThreadPoolTaskSystem(int threads);
  ~ThreadPoolTaskSystem() override;
  ThreadPoolTaskSystem(const ThreadPoolTaskSystem&) = delete;
  ThreadPoolTaskSystem& operator=(const ThreadPoolTaskSystem&) = delete;

  int workerCount() const override { return workerCount_; }
  void parallelFor(int count, int grainSize, const std::function<void(int begin, int end)>& body) override;
  // One job: the threads in it run every loop of every round, each its own segment of each loop (the
  // same rule as parallelFor), and wait for each other between loops (a thread's finish is a store to
  // its own cache line, which the others poll). A worker that has not taken the job by the end of a
  // loop is left out of that loop (the caller runs what is left of its segment) and may join at the next.
  void parallelRounds(int rounds, const RoundLoop* loops, int loopCount) override;

  static constexpr int kSpinMicroseconds = 100;

 private:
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
  void resetClaims(const Job& job, int k, int w);                   // w's counter for phase k
  bool inPhase(const Job& job, int w, int k) const;
  void waitForPhase(const Job& job, int k, int self, std::uint64_t& present);
  void workerLoop(int self);

  int workerCount_ = 1;
  std::vector<std::thread> threads_;
  std::vector<Mailbox> mailboxes_;       // #threads; [0] holds the caller's segment
  std::vector<unsigned char> callerSeesIn_;  // the caller's: workers known to be in the job in flight
  unsigned long jobNumber_ = 0;          // of the last job posted (under submitMutex_)
  unsigned long phaseNumber_ = 0;        // of the last phase posted (under submitMutex_)
  std::mutex submitMutex_;               // one job at a time
  std::mutex mutex_;                     // with wake_: sleeping workers
  std::condition_variable wake_;
  std::mutex errorMutex_;  // with error_: the first exception of the job in flight
  std::exception_ptr error_;
  alignas(64) std::atomic<bool> failed_{false};  // a body of the job in flight has thrown
  alignas(64) std::atomic<int> sleepers_{0};     // workers waiting on wake_
  std::atomic<bool> stop_{false};
};

// The process-wide serial instance (the default argument of solver entry points).
TaskSystem& serialTaskSystem();

// Chunk size parallelFor implementations use: grainSize if > 0, else ceil(count / (4·workers)).
int chunkSize(int count, int grainSize, int workerCount);

}  // namespace cleave
