// JobQueueTaskSystem: cleave's TaskSystem over a host's job queue (job_queue.h), the adapter a game
// writes once for its own job system.
//
// parallelFor cuts [0, count) into the chunks cleave::chunkSize gives, pushes one job per helping
// thread (each claims chunks from a shared counter until none is left), claims chunks itself, and then
// waits for its jobs by running queued jobs (never by blocking). Nesting rule: a body may itself call
// parallelFor (or step a body on this TaskSystem) from inside a job, on any thread, because a waiting
// thread always drains the queue instead of sleeping: every pushed job runs, so every wait ends. A host
// whose threads can block while waiting (a plain condition variable) must not nest; it should step each
// body on serialTaskSystem() inside its jobs instead (as stepBodies does for small bodies).
// parallelRounds is the TaskSystem's default: one parallelFor per loop and round.
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

#include "cleave/tasks.h"
#include "job_queue.h"

namespace cleave::example {

class JobQueueTaskSystem final : public TaskSystem {
 public:
  explicit JobQueueTaskSystem(JobQueue& queue) : queue_(queue) {}
  int workerCount() const override { return queue_.workerCount() + 1; }  // the caller helps

  void parallelFor(int count, int grainSize, const std::function<void(int begin, int end)>& body) override {
    if (count <= 0) return;
    const int grain = chunkSize(count, grainSize, workerCount());
    const int chunks = (count + grain - 1) / grain;
    struct Shared {  // on the caller's stack: it returns only once every job pushed below has ended
      std::atomic<int> next{0}, ended{0};
      std::atomic<bool> failed{false};
      std::mutex errorMutex;
      std::exception_ptr error;
    } shared;
    auto claim = [&] {
      for (int c; (c = shared.next.fetch_add(1)) < chunks;) {
        if (shared.failed.load()) continue;  // after a throw: ranges not yet started are skipped
        try {
          body(c * grain, std::min(count, (c + 1) * grain));
        } catch (...) {
          const std::lock_guard<std::mutex> lock(shared.errorMutex);
          if (!shared.error) shared.error = std::current_exception();
          shared.failed.store(true);
        }
      }
    };
    const int helpers = std::min(chunks, workerCount()) - 1;
    for (int h = 0; h < helpers; ++h)
      queue_.push([&shared, &claim] {
        claim();
        shared.ended.fetch_add(1, std::memory_order_release);
      });
    claim();
    while (shared.ended.load(std::memory_order_acquire) < helpers)
      if (!queue_.runOne()) std::this_thread::yield();
    if (shared.error) std::rethrow_exception(shared.error);
  }

 private:
  JobQueue& queue_;
};

}  // namespace cleave::example
