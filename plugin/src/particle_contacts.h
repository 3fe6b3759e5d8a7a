// Particle contacts against the objects of a Bullet world (static, kinematic and dynamic rigid bodies: other
// cleave bodies' proxies and debris among them, and the body's own other fragments' proxies): Bullet's broadphase
// finds the objects overlapping each fragment's bounds, surface_distance.h gives each particle within
// reach its nearest surface point, and the core enforces them inside its passes (cleave::ParticleContact).
#pragma once

#include <cstdint>
#include <vector>

#include <BulletCollision/CollisionDispatch/btCollisionWorld.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>

#include "cleave/body.h"
#include "near_object.h"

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
  // Per fragment of the querying body: its place in the order its pairs are met in (lower: its particles meet
  // the other's proxy); empty: by index.
  std::vector<int> fragmentOrder;
};

// Appends to `out` one contact per particle and object within reach, for particles by ascending index
// and, per particle, objects by their index in the world (a fixed order, whatever the broadphase's).
// Particles with skip[i] set (debris) get none; held ones (pinned, asleep) meet dynamic bodies only,
// which take all of each push. `objects` gets every object the broadphase found
// near a fragment (its bounds grown by reach and watch) whose shape has a surface query. `movers` gets,
// per contact, the dynamic rigid body it is with (nullptr for static and kinematic objects); those
// contacts carry its effective inverse mass at the point times the number of its contacts that touch or
// will within the step (mass splitting, at least 1).
// `scratch`: the query's working arrays, kept by the querying body so that a warm query allocates nothing.
struct ContactScratch;
void findParticleContacts(btCollisionWorld& world, const Body& body, const std::vector<int>& group, int groupCount,
                          const std::vector<std::uint8_t>& skip, const ContactQuery& query,
                          std::vector<ParticleContact>& out, std::vector<btRigidBody*>& movers,
                          ContactScratch& scratch, std::vector<const btCollisionObject*>* objects = nullptr);

// One per querying body (FractureBody), so that its memory goes with the body.
struct ContactScratch {
  std::vector<std::uint8_t> touching;  // per new contact with a dynamic body: counted for its split
  std::vector<double> reach;           // per particle, m
  std::vector<Vec3> lo, hi;            // per fragment: its particles' bounds grown by their reach
  std::vector<double> farthest;        // per fragment: its particles' largest reach, m
  std::vector<NearObject> near;        // per fragment, its objects: near[nearOffsets[g] .. nearOffsets[g + 1])
  std::vector<int> nearOffsets;
  std::vector<std::pair<const btRigidBody*, int>> counts;  // per dynamic body: its touching contacts
  // FractureBody's own, around the query.
  std::vector<std::uint8_t> skip;
  std::vector<const btCollisionObject*> objects, listed;
  std::vector<std::uint8_t> present;
};

// A cleave body's own rigid body (a fragment's proxy or debris), told apart by its type, so whatever a
// user stores in its user fields cannot change that. A body's particles meet another body's debris, another
// body's proxy when theirs is the smaller serial, and, of their own body, the proxy of a fragment later than
// theirs in ContactQuery::fragmentOrder (each pair, of bodies or of one body's fragments, is met once: one
// side's particles against the other's proxies, which Bullet then leaves alone). Never their own fragment's
// proxy or their own body's debris.
class OwnedRigidBody final : public btRigidBody {
 public:
  OwnedRigidBody(const btRigidBodyConstructionInfo& info, std::uint64_t owner, bool proxy, int ofFragment)
      : btRigidBody(info), ownerSerial(owner), isProxy(proxy), fragment(ofFragment) {}
  const std::uint64_t ownerSerial;  // the creation serial of the FractureBody that owns it
  const bool isProxy;               // a fragment's proxy (else debris)
  const int fragment;               // the fragment (particle group) a proxy covers; -1 for debris
};
// Whether particles of fragment `fragment` (-1: none of their body's fragments) of the body of serial `self`
// meet `object`, as far as cleave ownership goes; `order` as ContactQuery::fragmentOrder.
bool meetsAtParticles(const btCollisionObject& object, std::uint64_t self, int fragment = -1,
                      const std::vector<int>& order = {});
// Whether `object` is a rigid body owned by the body of serial `self` (its proxy or debris).
bool ownedBy(const btCollisionObject& object, std::uint64_t self);

}  // namespace cleave::bullet
