// TaskSystem: injectable data parallelism for the solver's per-particle / per-cluster loops.
// A host (game engine, Bullet plugin) may implement it on its own job system; the core ships a
// serial one here and a small std::thread pool in thread_pool.h.
//
// Determinism: kernels write per-index output slots only, so results do not depend on which thread
// runs which range nor on timing. Chunking is nonetheless a pure function of (count, grainSize,
// workerCount) — never of timing — so a body that accumulates per chunk also sees identical ranges
// from run to run with the same worker count.
#pragma once

#include <functional>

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

// The process-wide serial instance (the default argument of solver entry points).
TaskSystem& serialTaskSystem();

// Chunk size parallelFor implementations use: grainSize if > 0, else ceil(count / (4·workers)).
int chunkSize(int count, int grainSize, int workerCount);

}  // namespace cleave
