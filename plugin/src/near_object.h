// What the particle contacts' loop needs of one object near a fragment, read once per query
// (particle_contacts.cpp fills it; ContactScratch keeps the list).
#pragma once

#include <BulletCollision/CollisionDispatch/btCollisionObject.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>

#include "cleave/types.h"

namespace cleave::bullet {

struct NearObject {
  const btCollisionObject* object = nullptr;
  Mat3 r;                               // its rotation and origin
  Vec3 origin;
  Vec3 lo, hi;                          // its shape's bounds (m, world), grown by kBoundsSlack (.cpp)
  const btRigidBody* rigid = nullptr;   // as a rigid body (static, kinematic or dynamic), else null
  const btRigidBody* moving = nullptr;  // a rigid body that is not static, when the step has a length
  double radius = 0;                    // m: its shape's bounding radius, when moving
  Mat3 startR;                          // its rotation and origin at the step's start, when moving
  Vec3 startOrigin;
  Vec3 localLo, localHi;                // its shape's bounds in its own frame, grown by a slack (.cpp), when moving
  // When moving: a plane of its frame that its bounds lie behind, facing the querying fragment (m·q ≤ side
  // for its frame's points q of them), as world planes at the step's end and start: m·q = n·x − c there.
  bool facing = false;
  Vec3 endNormal, startNormal;
  double endOffset = 0, startOffset = 0, side = 0;
  btRigidBody* mover = nullptr;         // a dynamic rigid body with mass: gets the contacts' impulses
  Mat3 inverseInertia;                  // its world inverse inertia, when a mover
  bool own = false;                     // a proxy of the querying body's own (another fragment's)
  bool plane = false;                   // a static plane: n·x − offset (world) is a particle's height over it
  Vec3 planeNormal = Vec3::UnitY();
  double planeOffset = 0;
  // A plane's unit normal and constant in its own frame, and its contacts' world normal (as the surface
  // query and the contact take them, once per query instead of per particle).
  Vec3 planeLocalNormal = Vec3::UnitY();
  double planeConstant = 0;
  Vec3 planeContactNormal = Vec3::UnitY();
};

}  // namespace cleave::bullet
