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
// the others', so under even load a thread gets the same ranges from call to call (its caches keep
// its part of the body) and under uneven load the fast ones take over. Low latency for the solver's many short
// loops (tens per step): a new job is published with one atomic store; idle workers poll for it for
// ~kSpinMicroseconds after their last job and only then sleep on a condition variable (so a
// stepping body keeps them awake, an idle pool costs nothing); the caller waits for the last ranges
// by polling, yielding the core if they take long. A nested parallelFor from inside a body (on any of
// this pool's threads) runs serially inline instead of deadlocking; concurrent calls from different
// outside threads are serialised. The pool must not be destroyed while a parallelFor on it is running.
class ThreadPoolTaskSystem final : public TaskSystem {
 public:
  explicit ThreadPoolTaskSystem(int threads);
  ~ThreadPoolTaskSystem() override;
  ThreadPoolTaskSystem(const ThreadPoolTaskSystem&) = delete;
  ThreadPoolTaskSystem& operator=(const ThreadPoolTaskSystem&) = delete;

  int workerCount() const override { return workerCount_; }
  void parallelFor(int count, int grainSize, const std::function<void(int begin, int end)>& body) override;

  struct Job;  // one parallelFor in flight (implementation detail)
  struct alignas(64) Segment {  // one thread's share of a job's chunks, on its own cache line
    std::atomic<int> next{0};
    int end = 0;
  };
  static constexpr int kSpinMicroseconds = 100;

 private:
  void workerLoop(int self);

  int workerCount_ = 1;
  std::vector<std::thread> threads_;
  std::vector<Segment> segments_;  // #threads; set up by parallelFor before it publishes a job
  std::mutex submitMutex_;  // one parallelFor at a time
  std::mutex mutex_;        // with wake_: sleeping workers
  std::condition_variable wake_;
  // Each on its own cache line: workers poll generation_ while the caller writes job_ and reads busy_.
  alignas(64) std::atomic<Job*> job_{nullptr};
  alignas(64) std::atomic<unsigned long> generation_{0};
  alignas(64) std::atomic<int> busyWorkers_{0};  // workers between "saw a job" and "done with it"
  alignas(64) std::atomic<int> sleepers_{0};     // workers waiting on wake_
  std::atomic<bool> stop_{false};
};

// The process-wide serial instance (the default argument of solver entry points).
TaskSystem& serialTaskSystem();

// Chunk size parallelFor implementations use: grainSize if > 0, else ceil(count / (4·workers)).
int chunkSize(int count, int grainSize, int workerCount);

}  // namespace cleave
