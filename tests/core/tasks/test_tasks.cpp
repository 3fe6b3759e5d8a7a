// TaskSystem: coverage of [0, count), exception propagation, nesting and clean shutdown.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#include <pthread.h>
#include <sched.h>

#include <gtest/gtest.h>

#include "cleave/tasks.h"
#include "cleave/thread_pool.h"

namespace cleave {
namespace {

// Runs parallelFor and checks every index in [0, count) is visited exactly once, by ranges that
// are non-empty, in bounds and at most the chunk size long.
void expectExactCover(TaskSystem& tasks, int count, int grain) {
  std::vector<std::atomic<int>> hits(static_cast<size_t>(std::max(count, 0)));
  std::atomic<int> badRanges{0};
  const int maxLen = chunkSize(count, grain, tasks.workerCount());
  tasks.parallelFor(count, grain, [&](int begin, int end) {
    if (begin < 0 || end > count || begin >= end || end - begin > maxLen) {
      ++badRanges;
      return;
    }
    for (int i = begin; i < end; ++i) hits[static_cast<size_t>(i)].fetch_add(1);
  });
  EXPECT_EQ(badRanges.load(), 0) << "count " << count << " grain " << grain;
  for (int i = 0; i < count; ++i) {
    ASSERT_EQ(hits[static_cast<size_t>(i)].load(), 1)
        << "index " << i << " count " << count << " grain " << grain << " workers " << tasks.workerCount();
  }
}

const int kCounts[] = {0, 1, 2, 3, 7, 16, 17, 100, 1000, 4097};
const int kGrains[] = {-1, 0, 1, 2, 3, 16, 64, 1000, 100000};

TEST(SerialTaskSystem, CoversEachIndexOnceInOrder) {
  for (int count : kCounts) {
    for (int grain : kGrains) expectExactCover(serialTaskSystem(), count, grain);
  }
  std::vector<int> order;
  serialTaskSystem().parallelFor(10, 3, [&](int b, int e) {
    order.push_back(b);
    order.push_back(e);
  });
  EXPECT_EQ(order, (std::vector<int>{0, 3, 3, 6, 6, 9, 9, 10}));
  EXPECT_EQ(serialTaskSystem().workerCount(), 1);
  EXPECT_EQ(&serialTaskSystem(), &serialTaskSystem());
}

TEST(SerialTaskSystem, NegativeCountCallsNothing) {
  int calls = 0;
  serialTaskSystem().parallelFor(-5, 1, [&](int, int) { ++calls; });
  EXPECT_EQ(calls, 0);
}

TEST(ThreadPoolTaskSystem, CoversEachIndexOnce) {
  for (int threads : {-3, 0, 1, 2, 3, 4, 8}) {
    ThreadPoolTaskSystem pool(threads);
    EXPECT_EQ(pool.workerCount(), std::max(1, threads));
    for (int count : kCounts) {
      for (int grain : kGrains) expectExactCover(pool, count, grain);
    }
  }
}

TEST(ThreadPoolTaskSystem, ManyConsecutiveCallsOnOnePool) {
  ThreadPoolTaskSystem pool(4);
  for (int round = 0; round < 2000; ++round) expectExactCover(pool, round % 50, 1 + round % 5);
}

TEST(ThreadPoolTaskSystem, ChunkingIsAPureFunction) {
  EXPECT_EQ(chunkSize(100, 7, 4), 7);
  EXPECT_EQ(chunkSize(100, 0, 4), 7);  // ceil(100 / 16)
  EXPECT_EQ(chunkSize(100, -1, 1), 25);
  EXPECT_EQ(chunkSize(1, 0, 8), 1);
  EXPECT_EQ(chunkSize(0, 0, 8), 1);
  // Same ranges on every run, whichever thread runs them.
  ThreadPoolTaskSystem pool(3);
  auto ranges = [&] {
    std::vector<std::atomic<int>> ends(1000);
    pool.parallelFor(1000, 0, [&](int b, int e) { ends[static_cast<size_t>(b)] = e; });
    std::vector<int> out;
    for (auto& e : ends) out.push_back(e.load());
    return out;
  };
  const std::vector<int> first = ranges();
  for (int k = 0; k < 20; ++k) EXPECT_EQ(ranges(), first);
}

TEST(ThreadPoolTaskSystem, ThrowingBodyRethrowsOnCaller) {
  ThreadPoolTaskSystem pool(4);
  for (int round = 0; round < 50; ++round) {
    EXPECT_THROW(pool.parallelFor(1000, 10,
                                  [&](int begin, int end) {
                                    if (begin <= 500 && 500 < end) throw std::runtime_error("boom");
                                  }),
                 std::runtime_error);
    // Every range throws: still exactly one exception, no deadlock.
    EXPECT_THROW(pool.parallelFor(100, 1, [](int, int) { throw std::logic_error("all"); }), std::logic_error);
    // The pool remains usable afterwards.
    expectExactCover(pool, 777, 13);
  }
  // Serial path (single chunk / one worker) propagates too.
  EXPECT_THROW(pool.parallelFor(5, 100, [](int, int) { throw std::runtime_error("inline"); }), std::runtime_error);
  EXPECT_THROW(serialTaskSystem().parallelFor(5, 1, [](int, int) { throw std::runtime_error("serial"); }),
               std::runtime_error);
}

TEST(ThreadPoolTaskSystem, NestedParallelForRunsInline) {
  ThreadPoolTaskSystem pool(3);
  std::vector<std::atomic<int>> hits(40 * 40);
  pool.parallelFor(40, 1, [&](int b, int e) {
    for (int i = b; i < e; ++i) {
      pool.parallelFor(40, 4, [&](int b2, int e2) {
        for (int j = b2; j < e2; ++j) hits[static_cast<size_t>(i * 40 + j)].fetch_add(1);
      });
    }
  });
  for (auto& h : hits) ASSERT_EQ(h.load(), 1);
}

TEST(ThreadPoolTaskSystem, ConcurrentCallersAreSerialised) {
  ThreadPoolTaskSystem pool(3);
  std::vector<std::thread> callers;
  std::atomic<int> failures{0};
  for (int t = 0; t < 3; ++t) {
    callers.emplace_back([&] {
      for (int round = 0; round < 200; ++round) {
        std::vector<std::atomic<int>> hits(300);
        pool.parallelFor(300, 7, [&](int b, int e) {
          for (int i = b; i < e; ++i) hits[static_cast<size_t>(i)].fetch_add(1);
        });
        for (auto& h : hits) {
          if (h.load() != 1) ++failures;
        }
      }
    });
  }
  for (std::thread& c : callers) c.join();
  EXPECT_EQ(failures.load(), 0);
}

TEST(ThreadPoolTaskSystem, UsesSeveralThreads) {
  ThreadPoolTaskSystem pool(4);
  std::mutex m;
  std::vector<std::thread::id> ids;
  pool.parallelFor(64, 1, [&](int, int) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    const std::lock_guard<std::mutex> lock(m);
    ids.push_back(std::this_thread::get_id());
  });
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  EXPECT_GE(ids.size(), 2u);
  EXPECT_LE(ids.size(), 4u);
}

// Workers asleep (idle past their spin) are woken for each job, again and again: every chunk of a job
// whose chunks wait for each other to start runs on its own thread. (A pool that skipped a needed
// notify would leave them asleep: the caller would run every chunk after the wait's time-out.)
TEST(ThreadPoolTaskSystem, SleepingWorkersAreWokenForEveryJob) {
  for (int threads : {2, 4}) {
    ThreadPoolTaskSystem pool(threads, false);
    int together = 0;
    constexpr int kJobs = 20;
    for (int job = 0; job < kJobs; ++job) {
      std::this_thread::sleep_for(std::chrono::milliseconds(3));  // far past the workers' spin: they sleep
      std::atomic<int> started{0};
      std::mutex m;
      std::vector<std::thread::id> ids;
      pool.parallelFor(threads, 1, [&](int, int) {
        {
          const std::lock_guard<std::mutex> lock(m);
          ids.push_back(std::this_thread::get_id());
        }
        started.fetch_add(1);
        const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
        while (started.load() < threads && std::chrono::steady_clock::now() < until) std::this_thread::yield();
      });
      std::sort(ids.begin(), ids.end());
      together += std::unique(ids.begin(), ids.end()) - ids.begin() == threads;
    }
    EXPECT_GE(together, kJobs / 2) << threads << " threads: jobs whose chunks each had a thread";
  }
}

// A thread far behind (here: its first chunk sleeps) is taken over from: the caller runs more than
// its own half of the chunks, and every chunk still runs once. (With each chunk taking 0.2 ms, the
// worker has taken the job long before the caller is done with its segment.)
TEST(ThreadPoolTaskSystem, ASegmentFarBehindIsTakenOver) {
  ThreadPoolTaskSystem pool(2);
  const std::thread::id caller = std::this_thread::get_id();
  for (int round = 0; round < 3; ++round) {
    std::atomic<int> byCaller{0}, byWorker{0};
    std::vector<std::atomic<int>> hits(64);
    pool.parallelFor(64, 1, [&](int b, int e) {
      if (std::this_thread::get_id() == caller) {
        byCaller.fetch_add(1);
      } else if (byWorker.fetch_add(1) == 0) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));  // the worker takes the job meanwhile
      for (int i = b; i < e; ++i) hits[static_cast<size_t>(i)].fetch_add(1);
    });
    for (auto& h : hits) ASSERT_EQ(h.load(), 1);
    EXPECT_GT(byCaller.load(), 32) << "round " << round;
  }
}

// A thread takes over only from a segment at least half unclaimed, so the last half of each segment
// stays with its own thread (and its data in that thread's caches), unless the caller withdrew the job
// from a worker that had not taken it and ran that whole segment itself.
TEST(ThreadPoolTaskSystem, TheLastHalfOfASegmentStaysWithItsThread) {
  ThreadPoolTaskSystem pool(2, false);  // its sleeping ranges must not make the caller run alone
  const std::thread::id caller = std::this_thread::get_id();
  int workerCalls = 0;
  for (int call = 0; call < 300; ++call) {
    std::vector<std::atomic<int>> byCaller(78), byWorker(78);
    pool.parallelFor(78, 1, [&](int b, int) {
      (std::this_thread::get_id() == caller ? byCaller : byWorker)[static_cast<size_t>(b)].fetch_add(1);
      if (call % 3 == 0) std::this_thread::sleep_for(std::chrono::microseconds(b % 7));  // some uneven load
    });
    // Segment 0 is chunks 0..38 (the caller's), segment 1 chunks 39..77 (the worker's).
    bool workerRan = false;
    for (int c = 0; c < 78; ++c) {
      ASSERT_EQ(byCaller[c].load() + byWorker[c].load(), 1) << "chunk " << c;
      workerRan = workerRan || byWorker[c].load() > 0;
    }
    workerCalls += workerRan;
    for (int c = 39 - 19; c < 39; ++c) {
      EXPECT_EQ(byWorker[c].load(), 0) << "call " << call << " chunk " << c;
    }
    if (workerRan) {
      for (int c = 78 - 19; c < 78; ++c) EXPECT_EQ(byCaller[c].load(), 0) << "call " << call << " chunk " << c;
    }
  }
  EXPECT_GT(workerCalls, 0);  // the worker did take jobs
}

void busyFor(int us) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(us);
  while (std::chrono::steady_clock::now() < until) {
  }
}

// Busy for `us` microseconds of wall time on the calling thread's core, shared with seven spinning
// threads pinned there: the thread spends most of that time queued for its core, as when another
// process takes it.
void busyOnACrowdedCore(int us) {
  cpu_set_t own, one;
  pthread_getaffinity_np(pthread_self(), sizeof own, &own);
  CPU_ZERO(&one);
  CPU_SET(sched_getcpu(), &one);
  pthread_setaffinity_np(pthread_self(), sizeof one, &one);
  std::atomic<bool> stop{false};
  std::vector<std::thread> crowd;
  for (int i = 0; i < 7; ++i)
    crowd.emplace_back([&] {
      pthread_setaffinity_np(pthread_self(), sizeof one, &one);
      while (!stop.load(std::memory_order_relaxed)) {
      }
    });
  busyFor(us);
  stop.store(true);
  for (std::thread& t : crowd) t.join();
  pthread_setaffinity_np(pthread_self(), sizeof own, &own);
}

int cpusOfThisProcess() {
  cpu_set_t mask;
  return sched_getaffinity(0, sizeof mask, &mask) == 0 ? CPU_COUNT(&mask) : 1;
}

// A worker that loses its core while the caller waits for it (`crowded`: it is queued behind other
// threads, as when another process takes its core) or blocks (it sleeps in a range) once; returns how
// many of the next 10 calls ran with no part on a worker. Every call covers its ranges exactly once,
// with the pool's ranges.
enum class WorkerPause { Crowded, Sleeps };
int callsAloneAfter(ThreadPoolTaskSystem& pool, WorkerPause pause) {
  const std::thread::id caller = std::this_thread::get_id();
  std::atomic<bool> paused{false};
  for (int attempt = 0; attempt < 300 && !paused.load(); ++attempt)
    pool.parallelFor(16, 1, [&](int, int) {
      busyFor(200);  // the worker takes the job meanwhile
      if (std::this_thread::get_id() == caller || paused.exchange(true)) return;
      if (pause == WorkerPause::Crowded) {
        busyOnACrowdedCore(5000);
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    });
  EXPECT_TRUE(paused.load());
  int alone = 0;
  for (int call = 0; call < 10; ++call) {
    std::atomic<int> byWorker{0}, bad{0};
    std::vector<std::atomic<int>> hits(64);
    pool.parallelFor(64, 4, [&](int b, int e) {
      busyFor(50);
      byWorker += std::this_thread::get_id() != caller;
      bad += e - b != 4 || b % 4 != 0;
      for (int i = b; i < e; ++i) hits[static_cast<size_t>(i)].fetch_add(1);
    });
    alone += byWorker.load() == 0;
    EXPECT_EQ(bad.load(), 0);
    for (auto& h : hits) EXPECT_EQ(h.load(), 1);
  }
  return alone;
}

// The most calls run alone over up to five fresh pools: on a loaded machine the caller too may lose its
// core while it waits, so that the worker looks queued for less than half of the wait; a rule that never
// runs alone gives 0 every time.
int mostCallsAlone(WorkerPause pause) {
  int most = 0;
  for (int attempt = 0; attempt < 5 && most < 10; ++attempt) {
    ThreadPoolTaskSystem pool(2);
    most = std::max(most, callsAloneAfter(pool, pause));
  }
  return most;
}

TEST(ThreadPoolTaskSystem, AfterWaitingOnAThreadOffItsCoreTheCallerRunsAlone) {
  if (cpusOfThisProcess() < 2) GTEST_SKIP() << "needs two CPUs";
  EXPECT_EQ(mostCallsAlone(WorkerPause::Crowded), 10);
}

// The fewest calls run alone over up to five fresh pools: on a loaded machine a pool may also lose a core
// for real, or its worker miss a whole call; a rule that counted the pause runs all 10 alone every time.
int fewestCallsAlone(bool runAloneAfterStalls, WorkerPause pause) {
  int fewest = 10;
  for (int attempt = 0; attempt < 5 && fewest == 10; ++attempt) {
    ThreadPoolTaskSystem pool(2, runAloneAfterStalls);
    fewest = std::min(fewest, callsAloneAfter(pool, pause));
  }
  return fewest;
}

TEST(ThreadPoolTaskSystem, ARangeThatSleepsIsNotALostCore) {
  EXPECT_LT(fewestCallsAlone(true, WorkerPause::Sleeps), 10);  // 64 chunks of 50 µs each: the worker takes some
}

TEST(ThreadPoolTaskSystem, WithoutTheRunAloneRuleTheWorkersStayInUse) {
  if (cpusOfThisProcess() < 2) GTEST_SKIP() << "needs two CPUs";
  EXPECT_LT(fewestCallsAlone(false, WorkerPause::Crowded), 10);
}

TEST(ThreadPoolTaskSystem, DestroysCleanly) {
  // Never used, used once, destroyed right after work, destroyed after an exception.
  for (int k = 0; k < 50; ++k) {
    { ThreadPoolTaskSystem idle(4); }
    {
      ThreadPoolTaskSystem used(4);
      expectExactCover(used, 100, 3);
    }
    {
      auto pool = std::make_unique<ThreadPoolTaskSystem>(3);
      EXPECT_THROW(pool->parallelFor(50, 1, [](int, int) { throw std::runtime_error("x"); }), std::runtime_error);
      pool.reset();
    }
  }
}

TEST(TaskSystem, UsableThroughBaseReference) {
  ThreadPoolTaskSystem pool(2);
  for (TaskSystem* t : {static_cast<TaskSystem*>(&pool), &serialTaskSystem()}) {
    std::vector<double> out(500, 0.0);
    t->parallelFor(500, 16, [&](int b, int e) {
      for (int i = b; i < e; ++i) out[static_cast<size_t>(i)] = 2.0 * i;
    });
    for (int i = 0; i < 500; ++i) ASSERT_EQ(out[static_cast<size_t>(i)], 2.0 * i);
  }
}

// A host scheduler that implements parallelFor only (here on a pool): parallelRounds is the default.
class ParallelForOnly final : public TaskSystem {
 public:
  explicit ParallelForOnly(TaskSystem& inner) : inner_(inner) {}
  int workerCount() const override { return inner_.workerCount(); }
  void parallelFor(int count, int grainSize, const std::function<void(int, int)>& body) override {
    inner_.parallelFor(count, grainSize, body);
  }

 private:
  TaskSystem& inner_;
};

// parallelRounds over loops A and B: each round, every index of A once, then every index of B once;
// no range of a loop starts before every range of the loop ahead of it has finished, the round passed
// is the round running, and the ranges are non-empty, in bounds and at most the chunk size long.
void expectRoundsInOrder(TaskSystem& tasks, int rounds, int countA, int grainA, int countB, int grainB) {
  std::vector<std::atomic<int>> hitsA(static_cast<size_t>(std::max(countA, 0)));
  std::vector<std::atomic<int>> hitsB(static_cast<size_t>(std::max(countB, 0)));
  std::atomic<long> doneA{0}, doneB{0};
  std::atomic<int> bad{0};
  const long a = std::max(countA, 0), b = std::max(countB, 0);
  const int maxA = chunkSize(countA, grainA, tasks.workerCount());
  const int maxB = chunkSize(countB, grainB, tasks.workerCount());
  const std::function<void(int, int, int)> bodyA = [&](int r, int begin, int end) {
    if (begin < 0 || end > countA || begin >= end || end - begin > maxA) ++bad;
    if (doneB.load() != r * b || doneA.load() < r * a) ++bad;  // B of the round before has finished
    for (int i = begin; i < end; ++i) hitsA[static_cast<size_t>(i)].fetch_add(1);
    doneA.fetch_add(end - begin);
  };
  const std::function<void(int, int, int)> bodyB = [&](int r, int begin, int end) {
    if (begin < 0 || end > countB || begin >= end || end - begin > maxB) ++bad;
    if (doneA.load() != (r + 1) * a || doneB.load() < r * b) ++bad;  // A of this round has finished
    for (int i = begin; i < end; ++i) hitsB[static_cast<size_t>(i)].fetch_add(1);
    doneB.fetch_add(end - begin);
  };
  const TaskSystem::RoundLoop loops[] = {{countA, grainA, &bodyA}, {countB, grainB, &bodyB}};
  tasks.parallelRounds(rounds, loops, 2);
  EXPECT_EQ(bad.load(), 0) << "rounds " << rounds << " A " << countA << "/" << grainA << " B " << countB << "/"
                           << grainB << " workers " << tasks.workerCount();
  const int times = std::max(rounds, 0);
  for (auto& h : hitsA) ASSERT_EQ(h.load(), times);
  for (auto& h : hitsB) ASSERT_EQ(h.load(), times);
}

TEST(TaskSystem, RoundsRunEachLoopInTurnCoveringItOnce) {
  ThreadPoolTaskSystem two(2), three(3), four(4);
  ParallelForOnly host(two);
  for (TaskSystem* t : {static_cast<TaskSystem*>(&serialTaskSystem()), static_cast<TaskSystem*>(&two),
                        static_cast<TaskSystem*>(&three), static_cast<TaskSystem*>(&four),
                        static_cast<TaskSystem*>(&host)}) {
    for (int rounds : {0, 1, 2, 7, 30}) {
      expectRoundsInOrder(*t, rounds, 2489, 32, 2489, 64);
      expectRoundsInOrder(*t, rounds, 100, 1, 3, 1);   // the second loop has fewer chunks than threads
      expectRoundsInOrder(*t, rounds, 0, 1, 17, 0);    // an empty loop
      expectRoundsInOrder(*t, rounds, 1, 1, 1, 1);     // one chunk each: runs inline
      expectRoundsInOrder(*t, rounds, 4097, -1, 1000, 3);
    }
  }
}

// Each loop of a round gets the ranges parallelFor would give it.
TEST(ThreadPoolTaskSystem, RoundsGiveTheRangesOfParallelFor) {
  ThreadPoolTaskSystem pool(3);
  for (int count : {1, 7, 100, 4097}) {
    for (int grain : {-1, 1, 3, 64}) {
      std::mutex m;
      std::vector<std::pair<int, int>> byFor, byRounds;
      pool.parallelFor(count, grain, [&](int b, int e) {
        const std::lock_guard<std::mutex> lock(m);
        byFor.emplace_back(b, e);
      });
      const std::function<void(int, int, int)> body = [&](int r, int b, int e) {
        const std::lock_guard<std::mutex> lock(m);
        if (r == 1) byRounds.emplace_back(b, e);
      };
      const TaskSystem::RoundLoop loop{count, grain, &body};
      pool.parallelRounds(2, &loop, 1);
      std::sort(byFor.begin(), byFor.end());
      std::sort(byRounds.begin(), byRounds.end());
      EXPECT_EQ(byFor, byRounds) << "count " << count << " grain " << grain;
    }
  }
}

// A body that throws: the exception reaches the caller and no loop after the failing one starts.
TEST(ThreadPoolTaskSystem, AThrowingRoundSkipsTheLoopsAfterIt) {
  for (int threads : {1, 2, 4}) {
    ThreadPoolTaskSystem pool(threads);
    std::atomic<int> late{0};
    const std::function<void(int, int, int)> first = [&](int r, int, int) { late += r >= 2; };
    const std::function<void(int, int, int)> second = [&](int r, int b, int) {
      if (r == 1 && b == 0) throw std::runtime_error("round 1");
      late += r >= 2;
    };
    const TaskSystem::RoundLoop loops[] = {{500, 10, &first}, {500, 10, &second}};
    EXPECT_THROW(pool.parallelRounds(5, loops, 2), std::runtime_error);
    EXPECT_EQ(late.load(), 0) << threads << " threads";
    expectRoundsInOrder(pool, 3, 300, 7, 300, 5);  // the pool still works
  }
}

TEST(ThreadPoolTaskSystem, NestedRoundsRunInline) {
  ThreadPoolTaskSystem pool(3);
  std::atomic<long> inner{0};
  const std::function<void(int, int, int)> leaf = [&](int, int b, int e) { inner += e - b; };
  const TaskSystem::RoundLoop innerLoop{10, 1, &leaf};
  const std::function<void(int, int, int)> outer = [&](int, int b, int e) {
    for (int i = b; i < e; ++i) pool.parallelRounds(2, &innerLoop, 1);
  };
  const TaskSystem::RoundLoop outerLoop{40, 1, &outer};
  pool.parallelRounds(3, &outerLoop, 1);
  EXPECT_EQ(inner.load(), 3L * 40 * 2 * 10);
}

// A worker asleep when a job of rounds is posted wakes after the caller has given up on it for the first
// loop (chunks 0–2 here take nanoseconds: the caller runs them and then, the worker not in the job,
// moves it on to the second loop and runs chunk 3, which takes 2 ms); the worker joins at the second
// loop, but only once the first has finished. Every index runs once per round, no loop starts before the
// one ahead of it has finished, and the worker does join late.
TEST(ThreadPoolTaskSystem, AWorkerWokenLateJoinsAtALaterLoop) {
  // Without the run-alone rule: the sleeping range below looks like a descheduled worker, which would make
  // the caller run the next calls alone (AfterWaitingOnAThreadOffItsCoreTheCallerRunsAlone).
  ThreadPoolTaskSystem pool(2, false);
  const std::thread::id caller = std::this_thread::get_id();
  int joinedLate = 0;
  for (int call = 0; call < 20; ++call) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));  // the worker goes to sleep
    std::atomic<int> firstWorkerPhase{1000}, firstDone{0}, secondDone{0}, outOfOrder{0};
    std::vector<std::atomic<int>> hits(2 * 64);
    auto seen = [&](int phase) {
      if (std::this_thread::get_id() == caller) return;
      int first = firstWorkerPhase.load();
      while (phase < first && !firstWorkerPhase.compare_exchange_weak(first, phase)) {
      }
    };
    const std::function<void(int, int, int)> first = [&](int r, int b, int) {
      seen(2 * r);
      outOfOrder += secondDone.load() != 64 * r;
      if (b == 3) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      ++firstDone;
    };
    const std::function<void(int, int, int)> second = [&](int r, int b, int e) {
      seen(2 * r + 1);
      outOfOrder += firstDone.load() != 4 * (r + 1);
      std::this_thread::sleep_for(std::chrono::microseconds(20));
      for (int i = b; i < e; ++i) hits[static_cast<size_t>(r * 64 + i)].fetch_add(1);
      secondDone += e - b;
    };
    const TaskSystem::RoundLoop loops[] = {{4, 1, &first}, {64, 1, &second}};
    pool.parallelRounds(2, loops, 2);
    for (auto& h : hits) ASSERT_EQ(h.load(), 1) << "call " << call;
    ASSERT_EQ(outOfOrder.load(), 0) << "call " << call;
    joinedLate += firstWorkerPhase.load() == 1;
  }
  EXPECT_GT(joinedLate, 0);
}

}  // namespace
}  // namespace cleave
