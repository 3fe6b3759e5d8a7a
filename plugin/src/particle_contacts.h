// Particle contacts against the objects of a Bullet world (static, kinematic and dynamic rigid bodies that
// are not the body's own, other cleave bodies' proxies and debris among them): Bullet's broadphase
// finds the objects overlapping each fragment's bounds, surface_distance.h gives each particle within
// reach its nearest surface point, and the core enforces them inside its passes (cleave::ParticleContact).
#pragma once

#include <cstdint>
#include <vector>

#include <BulletCollision/CollisionDispatch/btCollisionWorld.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>

#include "cleave/body.h"

namespace cleave::bullet {

struct ContactQuery {
  double dt = 0;              // s, the coming step
  double margin = 0;          // m, added to each particle's reach (what it can travel in dt)
  double friction = 0.5;      // the body's, times each object's (Bullet's combined friction)
  double rolling = 0;         // m: rolling resistance of every contact
  int collisionGroup = 1;     // the body's filter; an object collides when both group/mask tests pass
  int collisionMask = -1;
  double watch = 0.1;         // m: the fragments' bounds grow by this too when asking the broadphase
  std::uint64_t self = 0;     // the querying body's serial (OwnedRigidBody::ownerSerial)
};

// Appends to `out` one contact per particle and object within reach, for particles by ascending index
// and, per particle, objects by their index in the world (a fixed order, whatever the broadphase's).
// Particles with skip[i] set (debris) get none; held ones (pinned, asleep) meet dynamic bodies only,
// which take all of each push. `objects` gets every object the broadphase found
// near a fragment (its bounds grown by reach and watch) whose shape has a surface query. `movers` gets,
// per contact, the dynamic rigid body it is with (nullptr for static and kinematic objects); those
// contacts carry its effective inverse mass at the point times the number of its contacts that touch or
// will within the step (mass splitting, at least 1).
void findParticleContacts(btCollisionWorld& world, const Body& body, const std::vector<int>& group, int groupCount,
                          const std::vector<std::uint8_t>& skip, const ContactQuery& query,
                          std::vector<ParticleContact>& out, std::vector<btRigidBody*>& movers,
                          std::vector<const btCollisionObject*>* objects = nullptr);

// A cleave body's own rigid body (a fragment's proxy or debris), told apart by its type, so whatever a
// user stores in its user fields cannot change that. A body's particles never meet its own; they meet
// another body's debris, and another body's proxy when theirs is the smaller serial (each pair of cleave
// bodies is met once: one side's particles against the other's proxies, which Bullet then leaves alone).
class OwnedRigidBody final : public btRigidBody {
 public:
  OwnedRigidBody(const btRigidBodyConstructionInfo& info, std::uint64_t owner, bool proxy)
      : btRigidBody(info), ownerSerial(owner), isProxy(proxy) {}
  const std::uint64_t ownerSerial;  // the creation serial of the FractureBody that owns it
  const bool isProxy;               // a fragment's proxy (else debris)
};
// Whether a body of serial `self` meets `object` at its particles, as far as cleave ownership goes.
bool meetsAtParticles(const btCollisionObject& object, std::uint64_t self);

}  // namespace cleave::bullet
