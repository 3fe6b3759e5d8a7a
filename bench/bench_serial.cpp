// cleave-bench-serial: what bounds T5 (the dumbbell pull 1-ring 30 it on 2 threads), measured on one
// thread, so a busy machine changes the times but hardly the shares (issue 28 acceptance 2).
//
//   serial share   the step's time outside the task system's parallel phases (code that runs on one
//                  thread however many the pool has), over the step
//   hand-overs     jobs posted and phases run per step (each phase ends at a barrier of the threads)
//   ready share    of the phases' time, the chunks a thread may run before the barrier ahead of their
//                  phase (their RoundLoop::reach lies in its own half of the phase before)
//   imbalance      per phase, the longer of the two halves a 2-thread pool gives (its segments, the same
//                  chunk geometry) minus the mean of the two, summed over the step, over the step
//   phase cost     one phase's hand-over on a real 2-thread pool (a 60-phase job of two 5 µs ranges a
//                  phase, less the 5 µs), beside the cache-line round trip between the two CPUs
//                  measured in the same run (both need the machine idle)
//
// Predicted T5 = step / (serial + Σ longer half + phases × phase cost) (Amdahl with the barrier's cost).
// The step runs on a profiling TaskSystem that says it has two workers (so every loop is chunked as on a
// 2-thread pool) and runs the halves one after the other on the calling thread, timing each.
//
// usage: cleave-bench-serial [--steps N] [--out DIR]   (DIR: writes serial.csv)
#include <pthread.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cleave/thread_pool.h"
#include "harness.h"
#include "scenes.h"

using namespace cleave;
using namespace cleave::bench;

namespace {

// Runs every phase on the calling thread as two timed halves, the segments of a 2-thread pool.
class ProfilingTaskSystem final : public TaskSystem {
 public:
  int workerCount() const override { return 2; }
  void parallelFor(int count, int grainSize, const std::function<void(int, int)>& body) override {
    if (count <= 0) return;
    const std::function<void(int, int, int)> roundBody = [&body](int, int b, int e) { body(b, e); };
    const RoundLoop loop{count, grainSize, &roundBody};
    parallelRounds(1, &loop, 1);
  }
  void parallelRounds(int rounds, const RoundLoop* loops, int loopCount) override {
    bool posted = false;
    const RoundLoop* prev = nullptr;
    for (int r = 0; r < rounds; ++r)
      for (int l = 0; l < loopCount; ++l) {
        posted = phase(r, loops[l], prev) || posted;
        prev = &loops[l];
      }
    if (posted) ++jobs;
  }
  // Per step: reset by the caller.
  double parallelMs = 0, longerHalfMs = 0, imbalanceMs = 0;
  bool perChunk = false;  // time each chunk too (for readyMs; the other figures then include the clock reads)
  double readyMs = 0;     // of the parallel time, in chunks a thread may run before the phase's barrier
  int jobs = 0, phases = 0;

 private:
  struct Geometry {
    int grain = 1, chunks = 0, segments = 0;
    Geometry(const RoundLoop& loop) {
      if (loop.count <= 0) return;
      grain = chunkSize(loop.count, loop.grainSize, 2);
      chunks = (loop.count + grain - 1) / grain;
      segments = std::min(2, chunks);
    }
    int begin(int w) const { return w < segments ? static_cast<int>(static_cast<long>(chunks) * w / segments) : 0; }
    int end(int w) const { return w < segments ? static_cast<int>(static_cast<long>(chunks) * (w + 1) / segments) : 0; }
  };
  // As the pool's: chunk c of `loop` (segment w) needs of `prev` only what segment w of it wrote.
  static bool ready(const RoundLoop& loop, const Geometry& g, int c, const RoundLoop* prev, int w) {
    if (!prev || !loop.reach) return false;
    const Geometry pg(*prev);
    if (w >= pg.segments) return false;
    const int lo = pg.begin(w) * pg.grain, hi = std::min(pg.end(w) * pg.grain, prev->count);
    for (int i = c * g.grain; i < std::min(loop.count, (c + 1) * g.grain); ++i)
      if (loop.reach[2 * i] < loop.reach[2 * i + 1] && (loop.reach[2 * i] < lo || loop.reach[2 * i + 1] > hi)) return false;
    return true;
  }
  // One loop of round r in the pool's ranges (ThreadPoolTaskSystem: chunks of chunkSize(count, grain, 2),
  // segment w = chunks [w·C/S, (w+1)·C/S), S = min(2, C)); true when it had two segments (a barrier).
  bool phase(int round, const RoundLoop& loop, const RoundLoop* prev) {
    if (loop.count <= 0) return false;
    const Geometry g(loop);
    const int segments = g.segments;
    double half[2] = {0, 0}, early = 0;
    for (int w = 0; w < segments; ++w) {
      const double t0 = nowMs();
      for (int c = g.begin(w); c < g.end(w); ++c) {
        if (!perChunk) {
          (*loop.body)(round, c * g.grain, std::min(loop.count, (c + 1) * g.grain));
          continue;
        }
        const double t1 = nowMs();
        (*loop.body)(round, c * g.grain, std::min(loop.count, (c + 1) * g.grain));
        if (ready(loop, g, c, prev, w)) early += nowMs() - t1;
      }
      half[w] = nowMs() - t0;
    }
    if (segments < 2) return false;  // the pool runs it inline: serial time
    ++phases;
    parallelMs += half[0] + half[1];
    readyMs += early;
    longerHalfMs += std::max(half[0], half[1]);
    imbalanceMs += std::max(half[0], half[1]) - 0.5 * (half[0] + half[1]);
    return true;
  }
};

Body dumbbellBody() {
  auto asset = cookBody(paperDumbbell(), CookSettings{.density = 1000, .rings = 1, .particleOrder = ParticleOrder::Slabs}).value();
  Body body = Body::create(asset, dumbbellPullSettings(30)).value();
  pinDumbbellPull(body);
  body.prepareFracture();
  return body;
}

// Median cost (µs) of one phase's hand-over on a 2-thread pool: a job of `rounds` × 2 loops of two
// chunks that each spin kSpinUs (so both threads take part), its time per phase less kSpinUs.
constexpr double kSpinUs = 5;
double phaseCostUs(ThreadPoolTaskSystem& pool, int rounds, int repeats) {
  const std::function<void(int, int, int)> spin = [](int, int, int) {
    const double t0 = nowMs();
    while (nowMs() - t0 < 1e-3 * kSpinUs) {
    }
  };
  const TaskSystem::RoundLoop loops[] = {{2, 1, &spin}, {2, 1, &spin}};
  std::vector<double> us;
  for (int k = 0; k < repeats; ++k) {
    const double t0 = nowMs();
    pool.parallelRounds(rounds, loops, 2);
    us.push_back(1e3 * (nowMs() - t0) / (2 * rounds) - kSpinUs);
  }
  return summarize(us).median;
}

}  // namespace

int main(int argc, char** argv) {
  checkArgs(argc, argv, "what bounds T5, measured on one thread (issue 28)",
            {{"--steps", ArgKind::Int, "timed steps (90)"}, {"--out", ArgKind::Text, "directory for serial.csv (none)"}});
  const int steps = argInt(argc, argv, "--steps", 90);
  const std::string out = argString(argc, argv, "--out", "");
  cpu_set_t wholeMask;
  sched_getaffinity(0, sizeof wholeMask, &wholeMask);
  const int mainCpu = pinCallingThread();
  std::unique_ptr<ThreadPoolTaskSystem> pool;
  {  // the worker on the whole mask (as cleave-bench-threads)
    cpu_set_t pinned;
    pthread_getaffinity_np(pthread_self(), sizeof pinned, &pinned);
    pthread_setaffinity_np(pthread_self(), sizeof wholeMask, &wholeMask);
    pool = std::make_unique<ThreadPoolTaskSystem>(2, false);  // every phase on both threads
    pthread_setaffinity_np(pthread_self(), sizeof pinned, &pinned);
  }
  std::printf("main thread pinned to CPU %d\n", mainCpu);

  Body body = dumbbellBody();
  ProfilingTaskSystem prof;
  std::vector<double> stepMs, serialShare, imbalanceShare, longerMs, serialMs, readyShare;
  std::vector<int> jobs, phases;
  for (int k = 0; k < 2 * steps + 1; ++k) {
    prof.parallelMs = prof.longerHalfMs = prof.imbalanceMs = prof.readyMs = 0;
    prof.jobs = prof.phases = 0;
    prof.perChunk = k % 2 == 0;  // alternate steps: the ready share from these, the rest from the others
    const double t0 = nowMs();
    body.step(1.0 / 60, prof);
    const double ms = nowMs() - t0;
    if (k == 0) continue;  // warm-up
    if (prof.perChunk) {
      readyShare.push_back(prof.readyMs / prof.parallelMs);
      continue;
    }
    stepMs.push_back(ms);
    serialMs.push_back(ms - prof.parallelMs);
    serialShare.push_back((ms - prof.parallelMs) / ms);
    imbalanceShare.push_back(prof.imbalanceMs / ms);
    longerMs.push_back(prof.longerHalfMs);
    jobs.push_back(prof.jobs);
    phases.push_back(prof.phases);
  }
  auto med = [](const std::vector<double>& v) { return summarize(v).median; };
  auto medInt = [](std::vector<int> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double roundTrip = crossCpuRoundTripNs();
  const double phaseUs = phaseCostUs(*pool, 30, 200);
  const double step = med(stepMs), serial = med(serialMs), longer = med(longerMs);
  const int perStepPhases = medInt(phases), perStepJobs = medInt(jobs);
  const double predicted = step / (serial + longer + perStepPhases * phaseUs * 1e-3);
  const double ideal = step / (serial + longer);
  std::printf("dumbbell 1-ring 30 it, 2 x %d steps on one thread (medians): step %.3f ms, serial %.3f ms (share %.4f), "
              "imbalance share %.4f\n",
              steps, step, serial, med(serialShare), med(imbalanceShare));
  std::printf("per step: %d jobs, %d phases (barriers); a phase's hand-over on 2 threads %.2f us, cache-line round trip %.0f ns\n",
              perStepJobs, perStepPhases, phaseUs, roundTrip);
  std::printf("predicted T5: %.3f (without the barriers' cost %.3f)\n", predicted, ideal);
  std::printf("of the parallel phases' time, %.4f may run before the barrier ahead of its phase (RoundLoop::reach)\n",
              med(readyShare));
  if (!out.empty()) {
    Csv csv(out + "/serial.csv",
            "issue 28 acceptance 2: what bounds T5, dumbbell pull 1-ring 30 it on one thread (medians over the steps); "
            "predicted_t5 = step / (serial + longer halves + phases x phase cost)",
            "step_ms,serial_ms,serial_share,imbalance_share,jobs_per_step,phases_per_step,phase_cost_us,"
            "cpu_round_trip_ns,predicted_t5,predicted_t5_free_barriers,ready_before_barrier_share");
    csv.row(fmt("%.4f,%.4f,%.4f,%.4f,%d,%d,%.3f,%.0f,%.3f,%.3f,%.4f", step, serial, med(serialShare), med(imbalanceShare),
                perStepJobs, perStepPhases, phaseUs, roundTrip, predicted, ideal, med(readyShare)));
  }
  return 0;
}
