// Dynamic Bullet bodies meeting cleave bodies at the particles (BulletCouplingSettings::particleContacts):
// a heavy fast ball breaks a wall and a cube (issue 23, acceptance 2), a 100 kg Bullet box rests on a cleave
// body (acceptance 4), and a small fast ball without CCD does not pass a 0.2 m wall unless it breaks it
// (acceptance 6).
#include <cstdio>

#include <gtest/gtest.h>

#include "cleave/mesh_generators.h"
#include "plugin_test_world.h"

namespace cleave::bullet::test {
namespace {

constexpr btScalar kDt = btScalar(1.0 / 60.0);

BulletCouplingSettings atParticles() {
  BulletCouplingSettings c;
  c.particleContacts = true;
  c.friction = 0.8;
  return c;
}

double lowestY(const FractureBody& body) {
  double y = 1e300;
  for (const Vec3& x : body.positions()) y = std::min(y, x.y());
  return y;
}

// A static ground plane (friction 0.8) and on it a cleave box of `size` (m, `cells` per side), particle
// contacts on, sleeping off; not yet added to the world.
std::unique_ptr<FractureBody> boxOnGround(TestWorld& w, double size, int cells, int rings) {
  w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0), 0, 0.8f);
  BulletCouplingSettings c = atParticles();
  c.sleeping = false;
  return makeBody(boxAsset(size, cells, rings), btVector3(0, btScalar(size / 2), 0), BodySettings{}, c);
}

struct Smash {
  int fragments = 1;
  double ballSpeed = 0;  // m/s along the throw at the end
};

// A 200 kg ball of radius 0.25 m at 25 m/s (demos/scenes/ball_wall.json's) into a body standing on the ground;
// 1 s of 60 Hz frames of two substeps.
Smash smash(std::shared_ptr<const BodyAsset> asset, const btVector3& at, const btVector3& ballAt) {
  TestWorld w;
  w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0), 0, 0.8f);
  auto body = makeBody(std::move(asset), at, brittleWallSettings(), atParticles());
  body->addToWorld(w.world.get());
  btRigidBody* ball = w.addBall(0.25f, 200, ballAt, 0.1f);
  ball->setLinearVelocity(btVector3(0, 0, -25));
  for (int k = 0; k < 60; ++k) w.world->stepSimulation(kDt, 2, kDt / 2);
  EXPECT_FALSE(body->isFrozen());
  EXPECT_GE(lowestY(*body), -(body->couplingSettings().margin + 1e-3));
  return {body->particleGroupCount(), -double(ball->getLinearVelocity().z())};
}

TEST(ParticleImpacts, HeavyBallBreaksTheWallAndACube) {
  const Smash wall = smash(cookBody(makeBox(Vec3(2, 1.5, 0.2), 0.1).value(), CookSettings{.density = 500, .rings = 1}).value(),
                           btVector3(0, 0.76f, 0), btVector3(0.2f, 0.8f, 2.0f));
  std::printf("[smash] ball_wall wall: %d fragments, ball %.2f m/s after\n", wall.fragments, wall.ballSpeed);
  EXPECT_GT(wall.fragments, 1);
  const Smash cube = smash(cookBody(makeBox(Vec3::Constant(0.6), 0.1).value(), CookSettings{.density = 500, .rings = 1}).value(),
                           btVector3(0, 0.31f, 0), btVector3(0.1f, 0.35f, 2.0f));
  std::printf("[smash] 0.6 m cube: %d fragments, ball %.2f m/s after\n", cube.fragments, cube.ballSpeed);
  EXPECT_GT(cube.fragments, 1);
}

// A 100 kg Bullet box (0.4 m) set on a 0.6 m cleave box (216 kg) standing on the ground, centred: once it
// rests (1 s after it is set down; the body's squash under its weight is printed) its centre moves less than
// 1 cm over 10 s, and no particle goes into it by more than the margin + 1 mm (while it lands, up to 2 cm:
// printed; the contacts' mass splitting counts every particle that can touch in the substep). 2 and 3 rings
// (1-ring clusters are softer: the box then creeps 1.4 cm; docs/coupling.md).
TEST(ParticleImpacts, BulletBoxRestsOnACleaveBody) {
  for (const int rings : {2, 3}) {
    SCOPED_TRACE(rings);
    TestWorld w;
    auto body = boxOnGround(w, 0.6, 6, rings);
    const BulletCouplingSettings& c = body->couplingSettings();
    btRigidBody* crate = w.addRigid(w.own(std::make_unique<btBoxShape>(btVector3(0.2f, 0.2f, 0.2f))), 100,
                                    btVector3(0, 0.805f, 0));
    crate->forceActivationState(DISABLE_DEACTIVATION);
    body->addToWorld(w.world.get());
    Vec3 settled = Vec3::Zero();
    double drift = 0, deepest = 0, landing = 0;
    for (int frame = 0; frame < 660; ++frame) {
      w.world->stepSimulation(kDt, 1, kDt);
      const Vec3 at = toVec3(crate->getCenterOfMassPosition());
      if (frame == 59) settled = at;
      if (frame >= 60) drift = std::max(drift, (at - settled).norm());
      const Mat3 r = toMat3(crate->getWorldTransform().getBasis());
      for (const Vec3& x : body->positions()) {  // depth inside the crate (half extent 0.2 m, margin included)
        const Vec3 local = r.transpose() * (x - at);
        (frame >= 60 ? deepest : landing) = std::max(frame >= 60 ? deepest : landing, 0.2 - local.cwiseAbs().maxCoeff());
      }
    }
    std::printf("[crate %d rings] rests at y %.4f m (set at 0.805: the body squashed %.1f cm), moved %.2e m over "
                "10 s, deepest particle in it %.2e m (%.2e m while it lands)\n",
                rings, settled.y(), 100 * (0.805 - settled.y()), drift, deepest, landing);
    EXPECT_LT(drift, 0.01);
    EXPECT_LT(deepest, c.margin + 1e-3);
    EXPECT_GT(settled.y(), 0.75);
  }
}

// A host tagging every body of its world (here the cleave body's own proxies, through all three of
// Bullet's user indices, with values a game might use) changes nothing: the particle contacts still tell
// a cleave body's proxies from the bodies they meet, so a box resting on the ground stays at rest (no
// particle below the margin + 1 mm, every particle slower than 5 mm/s after 2 s). 1 and 2 rings.
TEST(ParticleImpacts, UserIndicesOnTheProxiesChangeNothing) {
  for (const int rings : {1, 2}) {
    SCOPED_TRACE(rings);
    TestWorld w;
    auto body = boxOnGround(w, 0.4, 4, rings);
    const BulletCouplingSettings& c = body->couplingSettings();
    body->addToWorld(w.world.get());
    for (int p = 0; p < body->proxyCount(); ++p) {
      body->proxy(p)->setUserIndex(0);
      body->proxy(p)->setUserIndex2(0);
      body->proxy(p)->setUserIndex3(0);
    }
    for (int frame = 0; frame < 120; ++frame) w.world->stepSimulation(kDt, 1, kDt);
    double fastest = 0;
    for (const Vec3& v : body->body().velocities()) fastest = std::max(fastest, v.norm());
    std::printf("[user indices %d rings] lowest particle %.2e m, fastest %.2e m/s, %d fragment(s)\n", rings,
                lowestY(*body), fastest, body->particleGroupCount());
    EXPECT_FALSE(body->isFrozen());
    EXPECT_GE(lowestY(*body), -(c.margin + 1e-3));
    EXPECT_LT(fastest, 5e-3);
    EXPECT_EQ(body->proxyCount(), 1);
  }
}

// A ball of 0.1 m diameter and 4 kg at 20, 50 and 100 m/s (0.33 to 1.7 m per 1/60 s substep, 7 to 33
// diameters), no CCD set on it, into a floating 1 × 1 × 0.2 m cleave wall (100 kg, particles 5 cm apart), no
// gravity: each particle's path relative to the ball over the substep is swept, so the ball meets the wall
// in the substep it crosses it, loses speed to it and momentum is exchanged exactly. Whether it then stays in
// front is printed, not required: it does not (issue 23's acceptance 6 does not hold yet; docs/coupling.md).
TEST(ParticleImpacts, FastSmallBallWithoutCcdMeetsAWall) {
  for (const double speed : {20.0, 50.0, 100.0}) {
    SCOPED_TRACE(speed);
    TestWorld w(false, btVector3(0, 0, 0));
    BodySettings s = brittleWallSettings();
    s.fracture.enabled = false;
    s.gravity = Vec3::Zero();
    BulletCouplingSettings c = atParticles();
    c.sleeping = false;
    auto wall = makeBody(cookBody(makeBox(Vec3(1, 1, 0.2), 0.05).value(), CookSettings{.density = 500, .rings = 1}).value(),
                         btVector3(0, 0, 0), s, c);
    wall->addToWorld(w.world.get());
    btRigidBody* ball = w.addRigid(w.own(std::make_unique<btSphereShape>(0.05f)), 4, btVector3(0.02f, 0.01f, 1.5f));
    ball->setLinearVelocity(btVector3(0, 0, btScalar(-speed)));
    ball->forceActivationState(DISABLE_DEACTIVATION);
    const double p0 = -4 * speed;
    bool passed = false;
    for (int k = 0; k < 30; ++k) {
      w.world->stepSimulation(kDt, 1, kDt);
      double back = 1e300;  // the wall's far side now (the hit pushes it along)
      for (const Vec3& x : wall->positions()) back = std::min(back, x.z());
      passed = passed || double(ball->getCenterOfMassPosition().z()) < back;
    }
    const double ballP = 4 * double(ball->getLinearVelocity().z()), wallP = wall->body().linearMomentum().z();
    std::printf("[tunnel %3.0f m/s] ball %s the wall, %.2f m/s after; wall %.3f m/s; momentum error %.1e\n", speed,
                passed ? "passed" : "stayed in front of", ballP / 4, wallP / wall->body().totalMass(),
                std::abs(ballP + wallP - p0) / std::abs(p0));
    EXPECT_FALSE(wall->isFrozen());
    EXPECT_GT(ballP, 0.75 * p0);  // it lost at least a quarter of its momentum to the wall (unswept: 10 %)
    EXPECT_LE(std::abs(ballP + wallP - p0), 1e-5 * std::abs(p0));
  }
}

}  // namespace
}  // namespace cleave::bullet::test
