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
// and waits, polling (yielding the core if it takes long), for those that have. A nested parallelFor
// from inside a body (on any of this pool's threads) runs serially inline instead of deadlocking;
// concurrent calls from different outside threads are serialised. The pool must not be destroyed
// while a parallelFor on it is running.
class ThreadPoolTaskSystem final : public TaskSystem {
 public:
  explicit ThreadPoolTaskSystem(int threads);
  ~ThreadPoolTaskSystem() override;
  ThreadPoolTaskSystem(const ThreadPoolTaskSystem&) = delete;
  ThreadPoolTaskSystem& operator=(const ThreadPoolTaskSystem&) = delete;

  int workerCount() const override { return workerCount_; }
  void parallelFor(int count, int grainSize, const std::function<void(int begin, int end)>& body) override;

  // One thread's share of a job and, for a background thread, the job itself: everything a worker
  // reads to start lies on the first cache line, written by the caller just before it posts. The
  // worker reports the job done on a second line, which the caller polls without taking the first
  // from the worker while it still claims chunks there.
  struct alignas(64) Mailbox {
    std::atomic<unsigned long> state{0};  // 8 × job number + phase (posted, taken, withdrawn)
    std::atomic<int> next{0};             // the next chunk of this thread's segment
    int begin = 0;                        // its first chunk
    int end = 0;                          // one past its last chunk
    const std::function<void(int, int)>* body = nullptr;
    int count = 0, grain = 1, segmentCount = 0;
    alignas(64) std::atomic<unsigned long> done{0};  // 8 × the number of the last job it finished
  };
  static constexpr int kSpinMicroseconds = 100;

 private:
  void workerLoop(int self);
  void runChunks(int self);  // own segment, then help where another is far behind
  void runSegment(const Mailbox& job, Mailbox& seg, int leave);

  int workerCount_ = 1;
  std::vector<std::thread> threads_;
  std::vector<Mailbox> mailboxes_;  // #threads; [0] holds the caller's segment
  unsigned long jobNumber_ = 0;     // of the last job posted (under submitMutex_)
  std::mutex submitMutex_;          // one parallelFor at a time
  std::mutex mutex_;                // with wake_: sleeping workers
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
