// cleave-bench-threads: threads against a busy machine and many small bodies (issue 28).
//
//   scenes: the dumbbell pull 1-ring 30 it (as T5) and 200 boxes of 64 particles, 10 it (stretched,
//           spinning, free fall; fracture detection on, too tough to break)
//   rows:   per scene and competitor (off, on): the 1-thread and the 2-thread step medians and their
//           ratio; the boxes stepped one by one (each body's loops over the pool) and in one pass across
//           the bodies (stepBodies); the per-membership cost of one iteration on one thread, of the
//           200 boxes and of the first 20 of them (the same bodies, a tenth of the memory: tells the
//           cache's share apart from the per-body work)
//
// The competitor is one CPU-bound thread pinned to every CPU of the process's mask other than the main
// thread's (a game's render, audio and job threads), started and stopped by this program. The 1-thread
// and the 2-thread runs are interleaved step by step, so both see the same load; every ratio is of
// medians taken in the same rounds.
//
// usage: cleave-bench-threads --out DIR [--steps N] [--rounds R]   (--rounds 0: the per-membership rows only)
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "cleave/step_bodies.h"
#include "cleave/thread_pool.h"
#include "harness.h"
#include "scenes.h"

using namespace cleave;
using namespace cleave::bench;

namespace {

// One spinning thread on each CPU of `allowed` (the process's mask at start: the main thread is pinned by
// then) except `mainCpu`, from construction to destruction.
class Competitor {
 public:
  Competitor(const cpu_set_t& allowed, int mainCpu) {
    for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
      if (!CPU_ISSET(cpu, &allowed) || cpu == mainCpu) continue;
      threads_.emplace_back([this, cpu] {
        cpu_set_t one;
        CPU_ZERO(&one);
        CPU_SET(cpu, &one);
        pthread_setaffinity_np(pthread_self(), sizeof one, &one);
        volatile double x = 1;
        while (!stop_.load(std::memory_order_relaxed))
          for (int i = 0; i < 10000; ++i) x = x * 0.9999999 + 1e-9;  // tends to 0.01: never overflows
      });
    }
  }
  ~Competitor() {
    stop_.store(true);
    for (std::thread& t : threads_) t.join();
  }
  int threads() const { return static_cast<int>(threads_.size()); }

 private:
  std::atomic<bool> stop_{false};
  std::vector<std::thread> threads_;
};

long membershipsOf(const Body& body) { return static_cast<long>(body.clusters().members.size()); }

// A scene: one or more bodies and how one step of all of them is taken.
struct Scene {
  std::vector<Body> bodies;
  int iterations = 0;
  long memberships() const {
    long m = 0;
    for (const Body& b : bodies) m += membershipsOf(b);
    return m;
  }
};

Scene dumbbell(int iterations) {
  Scene s;
  s.iterations = iterations;
  auto asset = cookBody(paperDumbbell(), CookSettings{.density = 1000, .rings = 1, .particleOrder = ParticleOrder::Slabs}).value();
  Body body = Body::create(asset, dumbbellPullSettings(iterations)).value();
  pinDumbbellPull(body);
  body.prepareFracture();
  s.bodies.push_back(std::move(body));
  return s;
}

// As cleave-bench-scaling's many-small-bodies scene (default rotation), with fracture detection on;
// `count` boxes (the first `count` of the 200: the same bodies whatever the count).
Scene boxes(int count = 200) {
  Scene s;
  s.iterations = 10;
  auto mesh = makeBox(Vec3(0.3, 0.3, 0.3), Eigen::Vector3i(3, 3, 3)).value();
  auto asset = cookBody(std::move(mesh), CookSettings{.density = 1000, .rings = 1}).value();
  BodySettings settings;
  settings.iterations = 10;
  settings.fracture.enabled = true;
  settings.fracture.toughness = 10;
  settings.fracture.deformationLimit = 20;
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 1);
  for (int b = 0; b < count; ++b) {
    Body body = Body::create(asset, settings).value();
    const Vec3 stretch = Vec3(n(rng), n(rng), n(rng)).normalized(), axis = Vec3(n(rng), n(rng), n(rng)).normalized();
    for (int i = 0; i < body.particleCount(); ++i) {
      const Vec3 x = body.positions()[i];
      body.setPosition(i, x + 0.1 * stretch.dot(x) * stretch);
      body.setVelocity(i, 3.0 * axis.cross(x));
    }
    s.bodies.push_back(std::move(body));
  }
  return s;
}

enum class Mode { OneByOne, Across };

void stepScene(Scene& s, TaskSystem& tasks, Mode mode) {
  if (mode == Mode::Across) {
    stepBodies(s.bodies, 1.0 / 60, tasks);
  } else {
    for (Body& b : s.bodies) b.step(1.0 / 60, tasks);
  }
}

struct Pair {
  double oneMs = 0, twoMs = 0;
  double ratio() const { return twoMs / oneMs; }
};

// Fresh copies of the scene on 1 thread and on the pool, interleaved step by step; medians of the
// timed steps (after `warmup` untimed ones).
Pair measure(const std::function<Scene()>& make, TaskSystem& pool, Mode mode, int warmup, int steps) {
  Scene one = make(), two = make();
  SerialTaskSystem serial;
  std::vector<double> a, b;
  for (int k = 0; k < warmup + steps; ++k) {
    const double t0 = nowMs();
    stepScene(one, serial, mode);
    const double t1 = nowMs();
    stepScene(two, pool, mode);
    const double t2 = nowMs();
    if (k >= warmup) {
      a.push_back(t1 - t0);
      b.push_back(t2 - t1);
    }
  }
  return {summarize(a).median, summarize(b).median};
}

// Per membership-iteration on one thread: the dumbbell, `boxes` and `few` stepped alternately (the
// same machine speed for all), each step's time over its memberships × iterations.
struct PerMembership {
  double dumbbellNs = 0, boxesNs = 0, fewNs = 0;  // medians
  double ratio = 0, fewRatio = 0;                 // medians of each step's boxes (few) / dumbbell
};
PerMembership perMembership(int steps, Scene d, Scene b, Scene few) {
  SerialTaskSystem serial;
  std::vector<double> dn, bn, fn, ratio, fewRatio;
  auto work = [](const Scene& s) { return static_cast<double>(s.memberships()) * s.iterations; };
  auto timed = [&](Scene& s) {
    const double t0 = nowMs();
    stepScene(s, serial, Mode::OneByOne);
    return 1e6 * (nowMs() - t0) / work(s);
  };
  for (int k = 0; k < steps + 2; ++k) {
    const double td = timed(d), tb = timed(b), tf = timed(few);
    if (k < 2) continue;
    dn.push_back(td);
    bn.push_back(tb);
    fn.push_back(tf);
    ratio.push_back(tb / td);
    fewRatio.push_back(tf / td);
  }
  auto med = [](const std::vector<double>& v) { return summarize(v).median; };
  return {med(dn), med(bn), med(fn), med(ratio), med(fewRatio)};
}

}  // namespace

int main(int argc, char** argv) {
  checkArgs(argc, argv, "threads against a busy machine and many small bodies (issue 28)",
            {{"--out", ArgKind::Text, "directory for the CSVs (bench/results/local)"},
             {"--steps", ArgKind::Int, "timed steps per row (60)"},
             {"--rounds", ArgKind::Int, "rounds (3; 0: the per-membership rows only)"}});
  const std::string out = argString(argc, argv, "--out", "bench/results/local");
  const int steps = argInt(argc, argv, "--steps", 60);
  const int rounds = argInt(argc, argv, "--rounds", 3);
  cpu_set_t wholeMask;
  sched_getaffinity(0, sizeof wholeMask, &wholeMask);
  const int mainCpu = pinCallingThread();
  // A fresh pool per row (a pool that lost its workers runs alone for a while, which must not carry
  // over from one row to the next), its worker on the whole mask as the main thread had at start.
  auto freshPool = [&] {
    cpu_set_t pinned;
    pthread_getaffinity_np(pthread_self(), sizeof pinned, &pinned);
    pthread_setaffinity_np(pthread_self(), sizeof wholeMask, &wholeMask);
    auto pool = std::make_unique<ThreadPoolTaskSystem>(2);
    pthread_setaffinity_np(pthread_self(), sizeof pinned, &pinned);
    return pool;
  };
  std::printf("main thread pinned to CPU %d; load before start: ", mainCpu);
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    char line[128] = {};
    if (std::fgets(line, sizeof line, f)) std::printf("%s", line);
    std::fclose(f);
  }

  const long dumbbellMemberships = dumbbell(30).memberships();
  const long boxesMemberships = boxes().memberships();
  Csv csv(out + "/threads.csv",
          "issue 28: step medians (ms) on 1 thread and on a 2-thread pool, interleaved step by step, with and without "
          "a CPU-bound competitor thread pinned to every other CPU; dumbbell = pull 1-ring 30 it (T5), boxes200 = 200 "
          "boxes of 64 particles 10 it stretched and spinning in free fall (fracture detection on, no breaking); "
          "mode one_by_one = each body's loops over the pool, across = stepBodies (one pass across the bodies); "
          "ns_per_membership_iteration = 1-thread step / (memberships x iterations); cpu_round_trip_ns = a cache line's "
          "round trip between the two CPUs, measured at the start of the round (T5 moves with it on a VM)",
          "round,scene,mode,competitor,memberships,one_thread_ms,two_thread_ms,two_over_one,ns_per_membership_iteration,"
          "cpu_round_trip_ns");
  struct Row {
    const char* scene;
    Mode mode;
    bool competitor;
  };
  const Row rows[] = {{"dumbbell", Mode::OneByOne, false}, {"dumbbell", Mode::OneByOne, true},
                      {"boxes200", Mode::OneByOne, false}, {"boxes200", Mode::OneByOne, true},
                      {"boxes200", Mode::Across, false},   {"boxes200", Mode::Across, true}};
  constexpr int kRows = sizeof rows / sizeof rows[0];
  std::vector<double> ratio[kRows], one[kRows], two[kRows], roundTrips;
  for (int round = 1; round <= rounds; ++round) {
    roundTrips.push_back(crossCpuRoundTripNs());
    for (int r = 0; r < kRows; ++r) {
      const Row& row = rows[r];
      const bool isDumbbell = std::string(row.scene) == "dumbbell";
      const std::unique_ptr<ThreadPoolTaskSystem> pool = freshPool();
      std::unique_ptr<Competitor> competitor;
      if (row.competitor) {
        competitor = std::make_unique<Competitor>(wholeMask, mainCpu);
        if (competitor->threads() == 0) {
          std::fprintf(stderr, "cleave-bench-threads: no CPU besides the main thread's for the competitor\n");
          return 1;
        }
      }
      const Pair p = isDumbbell ? measure([] { return dumbbell(30); }, *pool, row.mode, 1, steps)
                                : measure([] { return boxes(); }, *pool, row.mode, 2, std::max(5, steps / 4));
      competitor.reset();
      const long m = isDumbbell ? dumbbellMemberships : boxesMemberships;
      const int it = isDumbbell ? 30 : 10;
      const double ns = 1e6 * p.oneMs / (static_cast<double>(m) * it);
      const char* mode = row.mode == Mode::Across ? "across" : "one_by_one";
      csv.row(fmt("%d,%s,%s,%s,%ld,%.4f,%.4f,%.4f,%.3f,%.0f", round, row.scene, mode, row.competitor ? "on" : "off", m,
                  p.oneMs, p.twoMs, p.ratio(), ns, roundTrips.back()));
      std::printf("round %d %-8s %-10s competitor %-3s: 1 thread %8.3f ms, 2 threads %8.3f ms, 2/1 %.3f, %.3f ns per "
                  "membership-iteration, round trip %.0f ns\n",
                  round, row.scene, mode, row.competitor ? "on" : "off", p.oneMs, p.twoMs, p.ratio(), ns,
                  roundTrips.back());
      std::fflush(stdout);
      ratio[r].push_back(p.ratio());
      one[r].push_back(ns);
    }
  }
  Csv summary(out + "/threads_summary.csv",
              "issue 28 acceptance: medians over the rounds of each round's ratio (threads.csv)",
              "measure,value,target,met");
  auto med = [](const std::vector<double>& v) { return summarize(v).median; };
  auto target = [&](const char* what, double v, const char* goal, bool met) {
    summary.row(fmt("%s,%.4f,%s,%s", what, v, goal, met ? "yes" : "no"));
    std::printf("%-70s %.3f (%s: %s)\n", what, v, goal, met ? "met" : "not met");
  };
  if (rounds > 0) {
    target("dumbbell 2-thread / 1-thread step with the competitor", med(ratio[1]), "<= 1.05", med(ratio[1]) <= 1.05);
    target("boxes200 one by one 2-thread / 1-thread step with the competitor", med(ratio[3]), "<= 1.05",
           med(ratio[3]) <= 1.05);
    target("boxes200 across 2-thread / 1-thread step with the competitor", med(ratio[5]), "<= 1.05",
           med(ratio[5]) <= 1.05);
    target("dumbbell speed-up 1-thread / 2-thread without the competitor (T5)", 1 / med(ratio[0]), ">= 1.8",
           1 / med(ratio[0]) >= 1.8);
    target("boxes200 across speed-up 1-thread / 2-thread without the competitor", 1 / med(ratio[4]), ">= 1.6",
           1 / med(ratio[4]) >= 1.6);
    summary.row(fmt("cache-line round trip between the CPUs (ns; median over the rounds),%.0f,,", med(roundTrips)));
    std::printf("%-70s %.0f ns\n", "cache-line round trip between the CPUs (median over the rounds)", med(roundTrips));
  }
  for (int it : {30, 10}) {
    const PerMembership pm = perMembership(std::max(10, steps / 2), dumbbell(it), boxes(), boxes(20));
    std::printf("1 thread, stepped alternately: dumbbell %d it %.3f ns, boxes200 10 it %.3f ns, boxes20 10 it %.3f ns "
                "per membership-iteration\n",
                it, pm.dumbbellNs, pm.boxesNs, pm.fewNs);
    target(fmt("boxes200 / dumbbell %d it ns per membership-iteration on 1 thread (stepped alternately; median)", it).c_str(),
           pm.ratio, "<= 1.3", pm.ratio <= 1.3);
    summary.row(fmt("boxes20 / dumbbell %d it ns per membership-iteration on 1 thread (the same boxes; a tenth of the memory),%.4f,,",
                    it, pm.fewRatio));
    std::printf("%-70s %.3f\n", fmt("boxes20 / dumbbell %d it (the same boxes, a tenth of the memory)", it).c_str(), pm.fewRatio);
  }
  return 0;
}
