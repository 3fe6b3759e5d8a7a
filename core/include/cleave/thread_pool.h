// ThreadPoolTaskSystem: the core's own TaskSystem on a fixed set of std::threads.
#pragma once

#include <memory>

#include "cleave/tasks.h"

namespace cleave {

// A fixed pool: `threads − 1` background threads plus the calling thread (threads < 1 → 1).
// parallelFor blocks the caller, which also runs ranges. Chunks are split into one contiguous segment
// per thread (the caller first); each thread claims from its own segment first and then helps with
// another's while at least half of it is unclaimed, so under even load a thread gets the same ranges
// from call to call (its caches keep its part of the body) and a thread far behind (woken late,
// descheduled) is taken over from. Low latency for the solver's many short
// loops (tens per step): each background thread has a mailbox, one cache line holding its segment and
// the job, and a job is posted to it with one store into that line; idle workers poll their mailbox for
// a short while after their last job (kSpinMicroseconds in thread_pool.cpp) and only then sleep on a
// condition variable (so a stepping body keeps them awake, an idle pool costs nothing). A worker takes a posted job by marking its mailbox;
// once the caller has run out of chunks it withdraws the job from workers that have not taken it
// and waits, polling (yielding the core if it takes long), for those that have. parallelRounds is one
// such job of several loops: the threads that took it meet at a barrier after each loop, and a worker
// that takes it late joins at a later loop. A nested parallelFor or parallelRounds from inside a body (on
// any of this pool's threads) runs serially inline instead of deadlocking; concurrent calls from
// different outside threads are serialised. The pool must not be destroyed while a call on it is running.
//
// Busy machines: barrier waits spin, then yield, then sleep. A thread that has waited at a barrier for a
// while checks whether the thread it waited for spent most of that time queued for a core (descheduled:
// a game's render or audio thread, another process, had it); if so, the caller runs the next calls alone
// on its own thread (a spell that doubles at each such loss and shortens when calm), so a second thread
// never costs much more than it brings. Calls run alone give the same ranges, so the same results. A
// range that blocks (sleeps, waits on I/O) is not queued and is not a loss.
class ThreadPoolTaskSystem final : public TaskSystem {
 public:
  // runAloneAfterStalls false: the caller never runs calls alone (every call uses the workers it gets).
  explicit ThreadPoolTaskSystem(int threads, bool runAloneAfterStalls = true);
  ~ThreadPoolTaskSystem() override;
  ThreadPoolTaskSystem(const ThreadPoolTaskSystem&) = delete;
  ThreadPoolTaskSystem& operator=(const ThreadPoolTaskSystem&) = delete;

  int workerCount() const override;
  void parallelFor(int count, int grainSize, const std::function<void(int begin, int end)>& body) override;
  // One job: the threads in it run every loop of every round, each its own segment of each loop (the
  // same rule as parallelFor), and wait for each other between loops (a thread's finish is a store to
  // its own cache line, which the others poll). A worker that has not taken the job by the end of a
  // loop is left out of that loop (the caller runs what is left of its segment) and may join at the next.
  void parallelRounds(int rounds, const RoundLoop* loops, int loopCount) override;

 private:
  struct Pool;  // the threads, their mailboxes and the job in flight (core/src/tasks/thread_pool.cpp)
  std::unique_ptr<Pool> pool_;
};

}  // namespace cleave
