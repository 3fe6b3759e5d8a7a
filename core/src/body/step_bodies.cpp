// stepBodies (see step_bodies.h): large bodies over the tasks one by one, the small ones across threads.
#include "cleave/step_bodies.h"

#include <vector>

namespace cleave {

void stepBodies(std::span<const BodyStep> bodies, double dt, TaskSystem& tasks) {
  std::vector<const BodyStep*> small;
  small.reserve(bodies.size());
  for (const BodyStep& s : bodies) {
    if (!s.body) continue;
    if (s.body->particleCount() >= kStepBodiesLargeBody || tasks.workerCount() <= 1) {
      s.body->step(dt, s.contacts, s.afterSubstep, tasks);
    } else {
      small.push_back(&s);
    }
  }
  // One body per range: a small body's step (tens of microseconds and more) is far above the cost of
  // claiming a range, and whoever is free takes the next body.
  tasks.parallelFor(static_cast<int>(small.size()), 1, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      const BodyStep& s = *small[static_cast<size_t>(i)];
      s.body->step(dt, s.contacts, s.afterSubstep, serialTaskSystem());
    }
  });
}

void stepBodies(std::span<Body> bodies, double dt, TaskSystem& tasks) {
  std::vector<BodyStep> steps;
  steps.reserve(bodies.size());
  for (Body& body : bodies) steps.push_back({&body, {}});
  stepBodies(std::span<const BodyStep>(steps), dt, tasks);
}

}  // namespace cleave
