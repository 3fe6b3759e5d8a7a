// FractureBodyGroup (see fracture_body_group.h): read Bullet, one pass of core steps, write Bullet.
#include "cleave/bullet/fracture_body_group.h"

#include <algorithm>

#include "cleave/step_bodies.h"

namespace cleave::bullet {

FractureBodyGroup::~FractureBodyGroup() {
  removeFromWorld();
  for (FractureBody* b : members_) b->group_ = nullptr;
}

void FractureBodyGroup::addToWorld(btDiscreteDynamicsWorld* world) {
  if (world == world_) return;
  if (world_) world_->removeAction(this);
  world_ = world;
  if (world_) world_->addAction(this);
}

void FractureBodyGroup::add(FractureBody& body) {
  if (body.group_ == this) return;
  if (body.group_) body.group_->remove(body);
  body.group_ = this;
  members_.push_back(&body);
}

void FractureBodyGroup::remove(FractureBody& body) {
  const auto it = std::find(members_.begin(), members_.end(), &body);
  if (it == members_.end()) return;
  members_.erase(it);
  body.group_ = nullptr;
}

void FractureBodyGroup::updateAction(btCollisionWorld* world, btScalar dt) {
  std::vector<FractureBody*> stepping;
  std::vector<BodyStep> steps;
  for (FractureBody* b : members_) {
    // A member that needs contact substeps (a fast body near, or a substep over the core's longest)
    // takes them now, alone; the others step in one pass.
    if (b->world() != world || !b->beforeCoreStep(dt) || b->stepInSubstepsIfNeeded(dt)) continue;
    stepping.push_back(b);
    b->startPushes(double(dt));
    steps.push_back({&b->body_, b->contacts_, b->substepHook()});
  }
  stepBodies(steps, double(dt), *tasks_);
  for (FractureBody* b : stepping) b->afterCoreStep(dt);
}

}  // namespace cleave::bullet
