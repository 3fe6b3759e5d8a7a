// An outside user of cleave::bullet: a FractureBody dropped in a Bullet world onto a static plane must
// land and rest on it (neither stay up nor fall through).
#include <cstdio>
#include <memory>

#include <btBulletDynamicsCommon.h>

#include "cleave/bullet/fracture_body.h"
#include "cleave/mesh_generators.h"

int main() {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, -9.81f, 0));
  btStaticPlaneShape planeShape(btVector3(0, 1, 0), 0);
  btRigidBody ground(btRigidBody::btRigidBodyConstructionInfo(0, nullptr, &planeShape));
  world.addRigidBody(&ground);

  auto asset = cleave::cookBody(cleave::makeBox(cleave::Vec3(0.3, 0.3, 0.3), 0.1).value(), {.density = 1000, .rings = 1});
  if (!asset) return std::printf("cookBody: %s\n", asset.error().c_str()), 1;
  btTransform start = btTransform::getIdentity();
  start.setOrigin(btVector3(0, 1, 0));
  auto body = cleave::bullet::FractureBody::create(asset.value(), cleave::BodySettings{}, {}, start);
  if (!body) return std::printf("FractureBody::create: %s\n", body.error().c_str()), 1;
  body.value()->addToWorld(&world);
  btVector3 lo, hi;
  body.value()->aabb(lo, hi);
  const btScalar startBottom = lo.y();
  for (int k = 0; k < 120; ++k) world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60));
  body.value()->aabb(lo, hi);
  std::printf("outside_bullet: bottom of the body from %.3f m to %.3f m after 2 s on a plane at 0\n", double(startBottom),
              double(lo.y()));
  body.value()->removeFromWorld();
  world.removeRigidBody(&ground);
  if (!(lo.y() > -0.05f && lo.y() < 0.05f)) return std::printf("FAIL: not resting on the plane\n"), 1;
  return 0;
}
