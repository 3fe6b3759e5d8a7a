// The host job-system adapter (demos/job_system): a TaskSystem over a game-style job queue covers
// every index once, rethrows, nests from inside jobs, and steps bodies bit-identically to the serial
// system for 1, 2 and 4 threads while a competitor thread keeps a core busy.
#include <atomic>
#include <cstdint>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "cleave/step_bodies.h"
#include "cleave/thread_pool.h"
#include "competitor.h"
#include "job_system/job_queue_task_system.h"

namespace cleave {
namespace {

using example::JobQueue;
using example::JobQueueTaskSystem;

using test::Competitor;

TEST(JobQueueTaskSystem, CoversEveryIndexOnceWithChunkSizeRanges) {
  for (int workers : {0, 1, 3}) {
    JobQueue queue(workers);
    JobQueueTaskSystem tasks(queue);
    EXPECT_EQ(tasks.workerCount(), workers + 1);
    for (int count : {0, 1, 7, 100, 1000})
      for (int grain : {0, 1, 16}) {
        std::vector<std::atomic<int>> hits(static_cast<size_t>(count));
        std::atomic<int> bad{0};
        const int maxLen = chunkSize(count, grain, tasks.workerCount());
        tasks.parallelFor(count, grain, [&](int b, int e) {
          if (b < 0 || e > count || b >= e || e - b > maxLen || b % maxLen != 0) ++bad;
          for (int i = b; i < e; ++i) hits[static_cast<size_t>(i)].fetch_add(1);
        });
        EXPECT_EQ(bad.load(), 0);
        for (auto& h : hits) ASSERT_EQ(h.load(), 1) << workers << " workers, count " << count;
      }
  }
}

TEST(JobQueueTaskSystem, RethrowsTheFirstExceptionAndStaysUsable) {
  JobQueue queue(2);
  JobQueueTaskSystem tasks(queue);
  EXPECT_THROW(tasks.parallelFor(64, 1, [](int b, int) {
    if (b == 5) throw std::runtime_error("range 5");
  }),
               std::runtime_error);
  std::atomic<int> n{0};
  tasks.parallelFor(64, 1, [&](int b, int e) { n += e - b; });
  EXPECT_EQ(n.load(), 64);
}

// The nesting rule: a parallelFor from inside a job (on a host thread) waits by running queued jobs,
// so it finishes even when every host thread is inside an outer job.
TEST(JobQueueTaskSystem, NestedFromInsideJobsFinishes) {
  JobQueue queue(2);
  JobQueueTaskSystem tasks(queue);
  std::vector<std::atomic<int>> hits(16 * 50);
  tasks.parallelFor(16, 1, [&](int outer, int) {
    tasks.parallelFor(50, 1, [&](int b, int e) {
      for (int i = b; i < e; ++i) hits[static_cast<size_t>(outer * 50 + i)].fetch_add(1);
    });
  });
  for (auto& h : hits) ASSERT_EQ(h.load(), 1);
}

std::vector<Body> bodies() {
  std::vector<Body> out;
  BodySettings s;
  s.fracture.enabled = true;
  s.fracture.toughness = 0.02;
  auto big = cookBody(makeBox(Vec3(2, 1, 1), Eigen::Vector3i(10, 5, 5)).value(), {.density = 1000, .rings = 2}).value();
  auto small = cookBody(makeBox(Vec3(0.3, 0.3, 0.3), Eigen::Vector3i(3, 3, 3)).value(), {.density = 1000, .rings = 1}).value();
  for (int b = 0; b < 6; ++b) {
    Body body = Body::create(b == 0 ? big : small, s).value();
    for (int i = 0; i < body.particleCount(); ++i) {
      const Vec3 x = body.positions()[i];
      body.setPosition(i, x + Vec3(0.1 * x.x(), 0, 0));
      body.setVelocity(i, (1.0 + b) * Vec3(0, 0, 1).cross(x));
    }
    out.push_back(std::move(body));
  }
  out[0].pin(0);
  return out;
}

std::vector<std::uint64_t> run(TaskSystem& tasks, bool across) {
  std::vector<Body> b = bodies();
  for (int k = 0; k < 30; ++k) {
    if (across) {
      stepBodies(b, 1.0 / 60, tasks);
    } else {
      for (Body& body : b) body.step(1.0 / 60, tasks);
    }
  }
  std::vector<std::uint64_t> h;
  for (const Body& body : b) h.push_back(body.stateHash());
  return h;
}

TEST(JobQueueTaskSystem, BodiesBitIdenticalForOneTwoAndFourThreadsWithACompetitor) {
  const std::vector<std::uint64_t> expected = run(serialTaskSystem(), false);
  const Competitor competitor;
  for (int threads : {1, 2, 4}) {
    JobQueue queue(threads - 1);
    JobQueueTaskSystem tasks(queue);
    EXPECT_EQ(run(tasks, false), expected) << threads << " threads";
    EXPECT_EQ(run(tasks, true), expected) << threads << " threads, stepBodies";
    ThreadPoolTaskSystem pool(threads);
    EXPECT_EQ(run(pool, false), expected) << threads << " pool threads";
  }
}

}  // namespace
}  // namespace cleave
