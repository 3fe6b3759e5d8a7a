// FractureBodyGroup: a world's FractureBodies stepped together, their core steps in one parallel pass.
//
// Added to a btDiscreteDynamicsWorld as one action, the group does, once per Bullet substep, what each
// member's own updateAction would do, in three passes: every member reads Bullet (its proxies, its
// particle contacts) in the order added, then all the core steps run in one pass over the group's
// TaskSystem (stepBodies: small bodies one task each, large ones with their own loops split), then every
// member writes Bullet back in the order added. A member's own action does nothing meanwhile (it stays
// in the world for its proxies and debris); members not in the group's world are not stepped.
// The result equals stepping the members one by one, bit for bit, as long as no member's particle
// contacts (BulletCouplingSettings::particleContacts) touch another member's proxies: such a member
// then sees the other's proxies as Bullet left them, not as the other's earlier write of the substep.
#pragma once

#include <vector>

#include <BulletDynamics/Dynamics/btActionInterface.h>
#include <BulletDynamics/Dynamics/btDiscreteDynamicsWorld.h>

#include "cleave/bullet/fracture_body.h"
#include "cleave/tasks.h"

namespace cleave::bullet {

class FractureBodyGroup : public btActionInterface {
 public:
  // `tasks` runs the core steps; it must outlive the group (serial by default).
  explicit FractureBodyGroup(TaskSystem& tasks = serialTaskSystem()) : tasks_(&tasks) {}
  ~FractureBodyGroup() override;  // leaves its world and lets its members step themselves again
  FractureBodyGroup(const FractureBodyGroup&) = delete;
  FractureBodyGroup& operator=(const FractureBodyGroup&) = delete;

  // Adds this action to `world` (removing it from a previous one); null: only removes it.
  void addToWorld(btDiscreteDynamicsWorld* world);
  void removeFromWorld() { addToWorld(nullptr); }
  // Steps `body` from now on (it leaves any other group); remove hands it back to its own action.
  void add(FractureBody& body);
  void remove(FractureBody& body);
  int size() const { return static_cast<int>(members_.size()); }

  void updateAction(btCollisionWorld* world, btScalar dt) override;
  void debugDraw(btIDebugDraw*) override {}  // each member draws itself

 private:
  TaskSystem* tasks_;
  btDiscreteDynamicsWorld* world_ = nullptr;
  std::vector<FractureBody*> members_;  // in the order added
};

}  // namespace cleave::bullet
