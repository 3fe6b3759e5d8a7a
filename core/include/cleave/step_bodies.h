// stepBodies: many bodies stepped in one parallel pass instead of one after another.
#pragma once

#include <span>

#include "cleave/body.h"
#include "cleave/contact.h"
#include "cleave/tasks.h"

namespace cleave {

// Bodies with at least this many particles keep their own loops on `tasks` (one after another); the
// smaller ones are spread over the threads, one task per body, each stepping serially.
constexpr int kStepBodiesLargeBody = 2048;

// One body of the pass and the contacts of its step (as Body::step's; may be empty).
struct BodyStep {
  Body* body = nullptr;  // null: skipped
  std::span<const ParticleContact> contacts;
  Body::SubstepContacts afterSubstep = {};  // as Body::step's (empty: none); called on the thread stepping the body
};

// Advances every body by dt (as Body::step). The result is bit-identical to calling
// bodies[i].step(dt, contacts, afterSubstep, tasks) for each i in turn, for any thread count: bodies share nothing
// mutable, and a body's step does not depend on the TaskSystem it runs on. Nested inside one of
// `tasks`' own ranges the pass runs serially (as any nested parallelFor).
void stepBodies(std::span<const BodyStep> bodies, double dt, TaskSystem& tasks = serialTaskSystem());
// The same without contacts.
void stepBodies(std::span<Body> bodies, double dt, TaskSystem& tasks = serialTaskSystem());

}  // namespace cleave
