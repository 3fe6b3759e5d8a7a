// TaskSystem: coverage of [0, count), exception propagation, nesting and clean shutdown.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "cleave/tasks.h"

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
  ThreadPoolTaskSystem pool(2);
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

}  // namespace
}  // namespace cleave
