// cleave-job-system: cleave on a host's own job system. A game-style job queue (job_queue.h) with the
// host's threads, cleave's TaskSystem over it (job_queue_task_system.h), and a frame loop that steps a
// mid-sized body and a crowd of small ones from inside a job of the host's, nested as a game would.
// The states must equal stepping every body alone on one thread; exit status 1 if they do not.
//
// usage: cleave-job-system [--threads N] [--steps N]
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <vector>

#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "cleave/step_bodies.h"
#include "job_queue_task_system.h"

using namespace cleave;

namespace {

std::vector<Body> makeBodies() {
  auto bar = cookBody(makeBox(Vec3(0.8, 0.2, 0.2), Eigen::Vector3i(24, 6, 6)).value(), {.density = 1000, .rings = 1}).value();
  auto crate = cookBody(makeBox(Vec3(0.3, 0.3, 0.3), Eigen::Vector3i(3, 3, 3)).value(), {.density = 1000, .rings = 1}).value();
  BodySettings s;
  s.fracture.enabled = true;
  std::vector<Body> bodies;
  for (int b = 0; b < 41; ++b) {
    Body body = Body::create(b == 0 ? bar : crate, s).value();
    for (int i = 0; i < body.particleCount(); ++i)
      body.setVelocity(i, (1.0 + 0.1 * b) * Vec3(0.3, 1, 0.2).normalized().cross(body.positions()[i]));
    bodies.push_back(std::move(body));
  }
  for (int i = 0; i < bodies[0].particleCount(); ++i)
    if (bodies[0].positions()[i].x() < -0.399) bodies[0].pin(i);  // the bar: clamped at one end, sagging
  return bodies;
}

int argValue(int argc, char** argv, const char* name, int fallback) {
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], name) == 0) return std::atoi(argv[i + 1]);
  return fallback;
}

}  // namespace

int main(int argc, char** argv) {
  const int threads = argValue(argc, argv, "--threads", 3);
  const int steps = argValue(argc, argv, "--steps", 60);
  if (threads < 1 || steps < 1) {
    std::fprintf(stderr, "cleave-job-system: --threads and --steps must be at least 1\n");
    return 2;
  }
  example::JobQueue queue(threads - 1);  // the host's threads; the frame's own thread helps too
  example::JobQueueTaskSystem tasks(queue);

  std::vector<Body> hosted = makeBodies(), alone = makeBodies();
  for (int k = 0; k < steps; ++k) {
    // The host's frame: physics is one job among the game's; inside it cleave uses the same queue.
    std::atomic<bool> done{false};
    queue.push([&] {
      stepBodies(hosted, 1.0 / 60, tasks);
      done.store(true, std::memory_order_release);
    });
    while (!done.load(std::memory_order_acquire))
      if (!queue.runOne()) std::this_thread::yield();
    for (Body& b : alone) b.step(1.0 / 60);
  }
  int differ = 0, split = 0;
  for (std::size_t i = 0; i < hosted.size(); ++i) {
    differ += hosted[i].stateHash() != alone[i].stateHash();
    split += hosted[i].clusters().count() != hosted[i].asset().clusters.count();
  }
  std::printf("cleave-job-system: %zu bodies, %d steps on %d host threads: %d differ from one thread; %d bodies broke\n",
              hosted.size(), steps, threads, differ, split);
  return differ == 0 ? 0 : 1;
}
