// Dynamic Bullet bodies meeting cleave bodies at the particles (BulletCouplingSettings::particleContacts):
// a heavy fast ball breaks a wall and a cube (issue 23, acceptance 2), a 100 kg Bullet box rests on a cleave
// body (acceptance 4), and a small fast ball without CCD does not pass a 0.2 m wall unless it breaks it
// (acceptance 6).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include <gtest/gtest.h>

#include "bunny_mesh.h"
#include "cleave/mesh_generators.h"
#include "cleave/mesh_io.h"
#include "plugin_test_world.h"
#include "tetgen_box.h"

namespace cleave::bullet::test {
namespace {

namespace fs = std::filesystem;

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

// A ball dropped onto a cleave body standing on static ground comes to rest on it (issue 23: Bullet bodies
// resting on a cleave body rest too): over the last second of 5 s its centre moves less than 5 mm, it ends
// slower than 1 cm/s (the README example's bound for its ball) and over the body, and no particle is inside
// it by more than the margin + 1 mm. A 20 kg ball of radius 0.15 m dropped from 2 m onto the centre of the
// README's 0.6 m box of 108 kg, 2 rings (the README drops it 0.1 m off the centre, where it still rolls off:
// docs/coupling.md); a 50 kg ball of radius 0.1 m dropped from 1.5 m, 0.1 m off the centre of a 0.6 m box
// of 0.15 m cells (it sits between the particles, on triangles), 1 and 2 rings; a 100 kg ball of radius
// 0.2 m set 5 cm above a 1 m box of 1000 kg on a static box, 1 and 2 rings. Particle contacts on, sleeping
// off. Held by the rolling couple between the ball and the fragment (without it the 20 and 100 kg balls
// still roll at 1.1–14 cm/s) and by the friction of the face contacts (without it the small ball slides off).
struct BallRest {
  double lateMotion = 0;  // m: the ball's largest distance from where it was 1 s before the end
  double speed = 0;       // m/s at the end
  double offBody = 0;     // m: how far its centre is outside the body's horizontal bounds (0: over it)
  double deepest = 0;     // m: the deepest particle inside the ball over the last second
};

BallRest dropBallOnBody(double size, double cell, double density, int rings, bool staticBox, double ballRadius,
                        double ballMass, const btVector3& ballAt) {
  TestWorld w;
  if (staticBox) {
    w.addRigid(w.own(std::make_unique<btBoxShape>(btVector3(2, 0.5f, 2))), 0, btVector3(0, -0.5f, 0));
  } else {
    w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
  }
  BulletCouplingSettings c;
  c.particleContacts = true;
  c.sleeping = false;
  auto asset = cookBody(makeBox(Vec3::Constant(size), cell).value(), CookSettings{.density = density, .rings = rings}).value();
  auto body = makeBody(asset, btVector3(0, btScalar(size / 2 + 0.02), 0), BodySettings{}, c);
  body->addToWorld(w.world.get());
  btVector3 inertia(0, 0, 0);
  auto* shape = w.own(std::make_unique<btSphereShape>(btScalar(ballRadius)));
  btRigidBody* ball = w.addRigid(shape, btScalar(ballMass), ballAt);
  ball->forceActivationState(DISABLE_DEACTIVATION);
  BallRest r;
  Vec3 before = Vec3::Zero();
  for (int frame = 0; frame < 300; ++frame) {
    w.world->stepSimulation(kDt, 1, kDt);
    const Vec3 at = toVec3(ball->getCenterOfMassPosition());
    if (frame == 239) before = at;
    if (frame < 240) continue;
    r.lateMotion = std::max(r.lateMotion, (at - before).norm());
    for (const Vec3& x : body->positions()) r.deepest = std::max(r.deepest, ballRadius - (x - at).norm());
  }
  const Vec3 at = toVec3(ball->getCenterOfMassPosition());
  btVector3 lo, hi;
  body->aabb(lo, hi);
  r.speed = double(ball->getLinearVelocity().length());
  r.offBody = std::max({0.0, double(lo.x()) - at.x(), at.x() - double(hi.x()), double(lo.z()) - at.z(), at.z() - double(hi.z())});
  return r;
}

// Balls dropped one after another onto a box, each removed from the world and deleted after 10 frames: the
// proxies forget them (Bullet searches a proxy's ignore list for every pair test, and a new object at a freed
// address must not be ignored), while every ball still lands on the particles.
TEST(ParticleImpacts, RemovedObjectsLeaveTheProxiesIgnoreLists) {
  TestWorld w;
  auto body = boxOnGround(w, 0.6, 4, 1);
  body->addToWorld(w.world.get());
  w.world->stepSimulation(kDt, 1, kDt);  // the ground is found: the proxies ignore it
  ASSERT_EQ(body->proxyCount(), 1);
  const int atStart = body->proxy(0)->getNumObjectsWithoutCollision();
  EXPECT_EQ(atStart, 1);
  for (int k = 0; k < 30; ++k) {
    btRigidBody* ball = w.addBall(0.1f, 2, btVector3(btScalar(0.1 * (k % 3 - 1)), 0.75f, 0));
    double lowest = 1e300;
    for (int f = 0; f < 10; ++f) {
      w.world->stepSimulation(kDt, 1, kDt);
      lowest = std::min(lowest, double(ball->getCenterOfMassPosition().y()));
    }
    EXPECT_GT(lowest, 0.6 + 0.1 - 0.03) << "ball " << k << " sank into the box";
    w.world->removeRigidBody(ball);
    w.bodies.erase(std::find_if(w.bodies.begin(), w.bodies.end(), [&](const auto& b) { return b.get() == ball; }));
  }
  w.world->stepSimulation(kDt, 1, kDt);
  ASSERT_EQ(body->proxyCount(), 1);
  EXPECT_EQ(body->proxy(0)->getNumObjectsWithoutCollision(), atStart);
}

TEST(ParticleImpacts, DroppedBallsComeToRestOnACleaveBody) {
  struct Case {
    const char* name;
    int rings;
    BallRest r;
  };
  const Case cases[] = {
      {"20 kg ball on a 0.6 m box", 2, dropBallOnBody(0.6, 0.1, 500, 2, false, 0.15, 20, btVector3(0, 2, 0))},
      {"50 kg ball of 0.1 m on a 0.6 m box of 0.15 m cells", 1,
       dropBallOnBody(0.6, 0.15, 1000, 1, false, 0.1, 50, btVector3(0.1f, 1.5f, 0))},
      {"50 kg ball of 0.1 m on a 0.6 m box of 0.15 m cells", 2,
       dropBallOnBody(0.6, 0.15, 1000, 2, false, 0.1, 50, btVector3(0.1f, 1.5f, 0))},
      {"100 kg ball on a 1 m box", 1, dropBallOnBody(1.0, 1.0 / 6, 1000, 1, true, 0.2, 100, btVector3(0, 1.27f, 0))},
      {"100 kg ball on a 1 m box", 2, dropBallOnBody(1.0, 1.0 / 6, 1000, 2, true, 0.2, 100, btVector3(0, 1.27f, 0))}};
  for (const Case& k : cases) {
    const BallRest& r = k.r;
    std::printf("[ball rest] %s, %d ring(s): moved %.2e m in the last second, speed %.2e m/s, %.3f m off the "
                "body, deepest particle in it %.2e m\n", k.name, k.rings, r.lateMotion, r.speed, r.offBody, r.deepest);
    EXPECT_LT(r.lateMotion, 5e-3) << k.name << ", " << k.rings << " ring(s)";
    EXPECT_LT(r.speed, 0.01) << k.name << ", " << k.rings << " ring(s)";
    EXPECT_EQ(r.offBody, 0) << k.name << ", " << k.rings << " ring(s)";
    EXPECT_LT(r.deepest, 0.01 + 1e-3) << k.name << ", " << k.rings << " ring(s)";
  }
}

// A ball (r 0.15 m, no CCD) thrown at a floating soft body (0.1 of its mass at 10 and 20 m/s, 0.3 at 10 m/s),
// no gravity, 60 frames of one substep: it must neither end inside the body nor pass through it, and the
// momentum and energy laws hold. Without the face contacts that keep the side the ball came from (a face that
// pushed it holds it out even once its centre is behind the triangle's plane) the 0.3 throw ended 0.41 m
// inside the 1-ring box's surface and the 20 m/s one passed through the bunny. At 0.3 and 20 m/s the ball
// still passes the bunny (docs/coupling.md).
TEST(ParticleImpacts, ThrownBallsNeitherStayInsideNorPassASoftBody) {
  const Result<TetMesh> bunny = tetrahedralisedBunny(1.0, 900);
  ASSERT_TRUE(bunny) << bunny.error();
  struct Target {
    const char* name;
    std::shared_ptr<const BodyAsset> asset;
  };
  const Target targets[] = {
      {"1 m box, 1 ring", boxAsset()},
      {"1 m box, 2 rings", boxAsset(1.0, 6, 2)},
      {"sphere r 0.5 m, 3 rings", sphereAsset(3, 0.5, 0.12)},
      {"bunny 1 m, 2 rings", cookBody(bunny.value(), CookSettings{.density = 1000, .rings = 2}).value()},
  };
  for (const Target& t : targets)
    for (const auto& [ratio, speed] : {std::pair{0.1, 10.0}, std::pair{0.1, 20.0}, std::pair{0.3, 10.0}}) {
        SCOPED_TRACE(testing::Message() << t.name << ", ball " << ratio << " of its mass at " << speed << " m/s");
        TestWorld w(false, btVector3(0, 0, 0));
        auto body = makeBody(t.asset, btVector3(0, 0, 0), BodySettings{}, atParticles());
        body->addToWorld(w.world.get());
        const Vec3 com = body->body().centreOfMass();
        const double radius = 0.15, ballMass = ratio * body->body().totalMass();
        btRigidBody* ball = w.addBall(btScalar(radius), btScalar(ballMass), toBt(com + Vec3(-1.5, 0.1, 0.05)));
        ball->setLinearVelocity(btVector3(btScalar(speed), 0, 0));
        const Vec3 p0 = body->body().linearMomentum() + ballMass * toVec3(ball->getLinearVelocity());
        const double e0 = body->body().kineticEnergy() + rigidKineticEnergy(*ball);
        double deepest = -1e9, momentumError = 0, energyMax = e0;
        for (int k = 0; k < 60; ++k) {
          w.world->stepSimulation(kDt, 0);
          const Vec3 c = toVec3(ball->getWorldTransform().getOrigin());
          deepest = std::max(deepest, radius - signedSurfaceDistance(*body, c));
          const Vec3 p = body->body().linearMomentum() + ballMass * toVec3(ball->getLinearVelocity());
          momentumError = std::max(momentumError, (p - p0).norm() / p0.norm());
          energyMax = std::max(energyMax, body->body().kineticEnergy() + rigidKineticEnergy(*ball));
        }
        const Vec3 c = toVec3(ball->getWorldTransform().getOrigin());
        const double end = radius - signedSurfaceDistance(*body, c);
        const double ballVx = double(ball->getLinearVelocity().x());
        const double bodyVx = body->body().linearMomentum().x() / body->body().totalMass();
        std::printf("[thrown ball] %s, %.1f of its mass at %.0f m/s: deepest %.3f m, at the end %.3f m, ball vx %.2f, "
                    "body vx %.2f m/s, |dP|/|P| %.1e, KE max/KE0 %.4f\n",
                    t.name, ratio, speed, deepest, end, ballVx, bodyVx, momentumError, energyMax / e0);
        EXPECT_LT(end, 0.0) << "the ball ended inside the body's surface";
        EXPECT_LE(ballVx, bodyVx) << "the ball went through the body";
        EXPECT_LT(c.x(), body->body().centreOfMass().x()) << "the ball went through the body";
        EXPECT_LT(momentumError, 1e-5);
        EXPECT_LT(energyMax, 1.005 * e0);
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

// A 1 × 1 × 0.2 m slab meshed by the real tetgen (`-pq1.4a0.0005`: edges 0.115 m long on average, up to
// 0.23 m, wider than the ball below); an error when tetgen is missing or fails.
Result<TetMesh> tetgenSlab() { return cleave::test::tetgenBox(Vec3(1, 1, 0.2), 0.0005, "tunnel"); }

enum class Throw { Stays, BreaksThrough, Passes };
const char* name(Throw t) {
  return t == Throw::Stays ? "stays" : t == Throw::BreaksThrough ? "breaks through" : "passes";
}

struct ThrowResult {
  Throw outcome = Throw::Stays;
  double speed = 0;  // m/s along the throw at the end (negative: it bounced back)
  int fragments = 1;
  double momentumError = 0;  // |ΔP|/|P|
  double energy = 0;         // the largest kinetic energy after a frame over the ball's at the start
};

// A 4 kg ball of 0.1 m diameter thrown at `speed` with no CCD (from z = 1.5 m, 2 cm off the axis) at a
// floating wall at the origin, no gravity, 30 frames of 60 Hz, one Bullet substep a frame. The ball passed
// if its centre got behind the wall's far side (the lowest particle z) at the end of a frame.
ThrowResult throwAtWall(std::shared_ptr<const BodyAsset> asset, double speed, bool brittle) {
  TestWorld w(false, btVector3(0, 0, 0));
  BodySettings s = brittleWallSettings();
  s.fracture.enabled = brittle;
  s.gravity = Vec3::Zero();
  BulletCouplingSettings c = atParticles();
  c.sleeping = false;
  auto wall = makeBody(std::move(asset), btVector3(0, 0, 0), s, c);
  wall->addToWorld(w.world.get());
  btRigidBody* ball = w.addRigid(w.own(std::make_unique<btSphereShape>(0.05f)), 4, btVector3(0.02f, 0.01f, 1.5f));
  ball->setLinearVelocity(btVector3(0, 0, btScalar(-speed)));
  ball->forceActivationState(DISABLE_DEACTIVATION);
  const double p0 = -4 * speed, e0 = 2 * speed * speed;
  bool passed = false;
  double energy = 0;  // the largest kinetic energy of ball and wall after a frame, over e0
  for (int k = 0; k < 30; ++k) {
    w.world->stepSimulation(kDt, 1, kDt);
    double back = 1e300;  // the wall's far side now (the hit pushes it along)
    for (const Vec3& x : wall->positions()) back = std::min(back, x.z());
    passed = passed || double(ball->getCenterOfMassPosition().z()) < back;
    energy = std::max(energy, (rigidKineticEnergy(*ball) + wall->body().kineticEnergy()) / e0);
  }
  EXPECT_FALSE(wall->isFrozen());
  ThrowResult r;
  r.fragments = wall->particleGroupCount();
  r.outcome = !passed ? Throw::Stays : r.fragments > 1 ? Throw::BreaksThrough : Throw::Passes;
  const double ballP = 4 * double(ball->getLinearVelocity().z()), wallP = wall->body().linearMomentum().z();
  r.speed = -ballP / 4;
  r.momentumError = std::abs(ballP + wallP - p0) / std::abs(p0);
  r.energy = energy;
  return r;
}

// Issue 23's acceptance 6: that ball at 20, 50 and 100 m/s (0.33 to 1.7 m per substep, 7 to 33 diameters)
// into floating 1 × 1 × 0.2 m walls of 100 kg: the lattice with particles 5 cm apart at 1 and 2 rings and
// the tetgen slab at 1 and 2 rings, each unbreakable and brittle (the ball_wall wall's settings). It never
// passes a whole wall (it stays in front or breaks through; which is printed), momentum is exchanged exactly
// and the kinetic energy never grows. The contact substeps and the face contacts hold it (with contactTravel
// 0 it passes in 17 of the table's 18 cases; docs/coupling.md).
TEST(ParticleImpacts, FastSmallBallWithoutCcdDoesNotPassAWall) {
  const Result<TetMesh> slab = tetgenSlab();
  ASSERT_TRUE(slab.ok()) << slab.error();
  double longest = 0, sum = 0;
  for (const Edge& e : slab->edges) {
    const double l = (slab->rest[e[0]] - slab->rest[e[1]]).norm();
    longest = std::max(longest, l), sum += l;
  }
  std::printf("[tunnel] tetgen slab: %d particles, edges %.3f m long on average, up to %.3f m\n", slab->vertexCount(),
              sum / double(slab->edges.size()), longest);
  const TetMesh lattice = makeBox(Vec3(1, 1, 0.2), 0.05).value();
  struct Wall {
    const char* name;
    const TetMesh* mesh;
    int rings;
  } walls[] = {{"lattice 1 ring", &lattice, 1}, {"lattice 2 rings", &lattice, 2}, {"slab 1 ring", &*slab, 1},
               {"slab 2 rings", &*slab, 2}};
  for (const Wall& wall : walls) {
    auto asset = cookBody(*wall.mesh, CookSettings{.density = 500, .rings = wall.rings});
    ASSERT_TRUE(asset.ok()) << asset.error();
    std::shared_ptr<const BodyAsset> shared = std::move(asset).value();
    for (const bool brittle : {false, true})
      for (const double speed : {20.0, 50.0, 100.0}) {
        SCOPED_TRACE(std::string(wall.name) + (brittle ? " brittle " : " unbreakable ") + std::to_string(speed));
        const ThrowResult r = throwAtWall(shared, speed, brittle);
        std::printf("[tunnel] %-15s %-11s %3.0f m/s: %s (%d fragments), ball %.2f m/s after, momentum error %.1e, "
                    "kinetic energy at most %.3f of the throw's\n",
                    wall.name, brittle ? "brittle" : "unbreakable", speed, name(r.outcome), r.fragments, r.speed,
                    r.momentumError, r.energy);
        EXPECT_NE(r.outcome, Throw::Passes);
        EXPECT_LT(r.momentumError, 1e-5);
        EXPECT_LE(r.energy, 1.005);
      }
  }
}

// The contact substeps cost nothing until a fast body is near: the ball of the test above thrown at the
// lattice wall (1 ring) with contactTravel 0.5 and 0 steps bit for bit alike (wall state hash, ball pose)
// until the first frame the wall takes contact substeps, in which the ball reaches it, and takes
// ⌈|v|·dt / (0.5 R)⌉ of them (R the ball's bounding radius, 0.087 m: 8 at 20 m/s, 20 at 50, 39 at 100).
TEST(ParticleImpacts, ContactSubstepsOnlyWhileAFastBodyIsNear) {
  const auto asset = cookBody(makeBox(Vec3(1, 1, 0.2), 0.05).value(), CookSettings{.density = 500, .rings = 1}).value();
  for (const double speed : {20.0, 50.0, 100.0}) {
    SCOPED_TRACE(speed);
    struct Run {
      TestWorld w{false, btVector3(0, 0, 0)};
      std::unique_ptr<FractureBody> wall;
      btRigidBody* ball = nullptr;
    } runs[2];
    for (int r = 0; r < 2; ++r) {
      BodySettings s = brittleWallSettings();
      s.gravity = Vec3::Zero();
      BulletCouplingSettings c = atParticles();
      c.sleeping = false;
      c.contactTravel = r == 0 ? 0.5 : 0.0;
      runs[r].wall = makeBody(asset, btVector3(0, 0, 0), s, c);
      runs[r].wall->addToWorld(runs[r].w.world.get());
      btSphereShape* shape = runs[r].w.own(std::make_unique<btSphereShape>(0.05f));
      runs[r].ball = runs[r].w.addRigid(shape, 4, btVector3(0.02f, 0.01f, 1.5f));
      runs[r].ball->setLinearVelocity(btVector3(0, 0, btScalar(-speed)));
      runs[r].ball->forceActivationState(DISABLE_DEACTIVATION);
    }
    int first = -1;
    for (int k = 0; k < 30 && first < 0; ++k) {
      for (Run& r : runs) r.w.world->stepSimulation(kDt, 1, kDt);
      EXPECT_EQ(runs[1].wall->contactSubstepCount(), 1);
      if (runs[0].wall->contactSubstepCount() > 1) {
        first = k;
        btVector3 centre;
        btScalar radius = 0;  // Bullet's bounding sphere: half the bounds' diagonal, √3 × 0.05 m
        runs[0].ball->getCollisionShape()->getBoundingSphere(centre, radius);
        const int expected = std::min(64, int(std::ceil(speed * double(kDt) / (0.5 * double(radius)))));
        EXPECT_EQ(runs[0].wall->contactSubstepCount(), expected);
        EXPECT_LT(double(runs[0].ball->getCenterOfMassPosition().z()), 0.1 + 0.05 + speed * double(kDt));
        break;
      }
      EXPECT_EQ(runs[0].wall->body().stateHash(), runs[1].wall->body().stateHash()) << "frame " << k;
      EXPECT_EQ(runs[0].ball->getWorldTransform().getOrigin(), runs[1].ball->getWorldTransform().getOrigin());
    }
    std::printf("[contact substeps %3.0f m/s] first taken in frame %d\n", speed, first);
    EXPECT_GE(first, 0);
  }
}

}  // namespace
}  // namespace cleave::bullet::test
