// The README's "Using the Bullet plugin" example, compiled and run as a test so it cannot rot
// (tests/check_readme_example.sh checks that the copy below is the README's, line for line).
// What it must do: the 0.6 m body falls 0.2 m onto the floor, the 20 kg ball lands on it, and after
// 3 s both are at rest, the body on the floor (within the proxy margin), the ball on the body's top.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <btBulletDynamicsCommon.h>

#include "cleave/bullet/fracture_body.h"
#include "cleave/mesh_generators.h"

TEST(ReadmeBulletExample, RunsAsWrittenAndComesToRest) {
  // --- README begin ---
  btDefaultCollisionConfiguration config;                          // the world, as in Bullet's own demos
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, -9.81f, 0));                       // the body follows the world's gravity
  btStaticPlaneShape groundShape(btVector3(0, 1, 0), 0);           // the floor y = 0
  btRigidBody ground(0, nullptr, &groundShape);
  world.addRigidBody(&ground);

  auto mesh  = cleave::makeBox(cleave::Vec3(0.6, 0.6, 0.6), 0.1);  // 0.6 m cube, 7×7×7 particles
  auto asset = cleave::cookBody(mesh.value(), {.density = 500, .rings = 2});  // 108 kg
  cleave::BodySettings settings;
  settings.fracture.enabled = true;
  cleave::bullet::BulletCouplingSettings coupling;                 // contacts at the particles, friction, filter, sleeping
  btTransform start(btQuaternion::getIdentity(), btVector3(0, 0.5f, 0));
  auto body = cleave::bullet::FractureBody::create(asset.value(), settings, coupling, start).value();
  body->addToWorld(&world);                                        // its proxies, then itself as an action

  btSphereShape ballShape(0.15f);                                  // a 20 kg ball dropped onto the body
  btVector3 ballInertia(0, 0, 0);
  ballShape.calculateLocalInertia(20, ballInertia);
  btRigidBody::btRigidBodyConstructionInfo ballInfo(20, nullptr, &ballShape, ballInertia);
  ballInfo.m_startWorldTransform.setOrigin(btVector3(0.1f, 2, 0));
  btRigidBody ball(ballInfo);
  world.addRigidBody(&ball);

  for (int frame = 0; frame < 180; ++frame) {                     // 3 s at 60 Hz
    world.stepSimulation(1.0f / 60);                               // the body steps once per Bullet substep
    for (const cleave::bullet::FractureEvent& e : body->fractureEvents())  // sound and dust
      std::printf("crack at (%.2f, %.2f, %.2f), impulse %.1f N·s\n", double(e.position.x()), double(e.position.y()),
                  double(e.position.z()), double(e.impulse));
    if (body->frozeThisFrame())                                    // quarantine: a non-finite state was caught
    std::printf("body frozen; its proxies are static now\n");
    body->clearFractureEvents();                                   // once per frame
  }
  const cleave::BodySurface& surface = body->body().surface();     // to draw: triangles per fragment, faces tagged
  world.removeRigidBody(&ball);                                    // Bullet bodies leave before the world goes;
  world.removeRigidBody(&ground);                                  // the FractureBody removes itself when deleted
  // --- README end ---
  ASSERT_GT(body->body().stepCount(), 0);
  EXPECT_FALSE(body->body().isFrozen());
  EXPECT_GT(surface.triangles.size(), 0u);
  // The body on the floor: no particle below it by more than 5 mm, none higher than the margin + 5 cm.
  double lowest = 1e9, highest = -1e9, fastest = 0;
  for (const cleave::Vec3& x : body->positions()) {
    lowest = std::min(lowest, x.y());
    highest = std::max(highest, x.y());
  }
  for (const cleave::Vec3& v : body->body().velocities()) fastest = std::max(fastest, v.norm());
  const double ballY = double(ball.getWorldTransform().getOrigin().y());
  const double ballX = double(ball.getWorldTransform().getOrigin().x());
  const double ballSpeed = double(ball.getLinearVelocity().length());
  std::printf("[readme bullet] body lowest y %.4f m, top %.4f m, fastest particle %.2e m/s; ball y %.4f m "
              "(top + radius %.4f m), speed %.2e m/s; fragments %d\n",
              lowest, highest, fastest, ballY, highest + 0.15, ballSpeed, body->particleGroupCount());
  EXPECT_GT(lowest, -0.005);
  EXPECT_LT(lowest, coupling.margin + 0.05);
  EXPECT_LT(fastest, 0.01) << "the body is not at rest";
  // The ball on the body: its centre one radius above the body's top (within the two margins + 1 cm),
  // over the body's footprint, and still.
  EXPECT_NEAR(ballY, highest + 0.15, 2 * coupling.margin + 0.01);
  EXPECT_LT(std::abs(ballX), 0.3);
  EXPECT_LT(ballSpeed, 0.01) << "the ball is not at rest";
}
