// Heavy balls at the particles (BulletCouplingSettings::particleContacts, contactLock): a ball as heavy as a
// soft floating body, or lighter, does not plough through it; momentum is exchanged exactly and the kinetic
// energy never grows, at every mass ratio (issue 23; docs/coupling.md, "Heavy balls: the compression lock").
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "bunny_mesh.h"
#include "cleave/mesh_generators.h"
#include "plugin_test_world.h"
#include "tetgen_box.h"

namespace cleave::bullet::test {
namespace {

constexpr btScalar kDt = btScalar(1.0 / 60.0);

struct Target {
  const char* name;
  std::shared_ptr<const BodyAsset> asset;
  bool heldAtEqualMass = true;  // false: the 1:1 ball still gets in (the bunny; docs/coupling.md)
};

struct Hit {
  double deepest = -1e9;      // m: the largest radius − (signed distance of the ball's centre to the surface)
  bool inside = false;        // the ball's centre got inside the body's surface
  double momentumError = 0;   // |ΔP| / |P|
  double angularError = 0;    // |ΔL| / (|P|·ℓ), about the world origin (ℓ: the ball's start distance from the common centre)
  double energy = 0;          // the largest kinetic energy after a frame over the throw's
  double ballVx = 0, bodyVx = 0;  // m/s at the end
};

// A ball of radius 0.15 m, `ratio` times the body's mass, no CCD, thrown at 20 m/s from 1.5 m in front of the
// floating body's centre (0.1 m and 0.05 m off its axis), no gravity, 60 frames of one 1/60 s substep, contacts
// at the particles (the coupling's other settings the defaults).
Hit throwAt(const Target& t, double ratio, double contactLock, bool heavySubsteps = false) {
  TestWorld w(false, btVector3(0, 0, 0));
  BulletCouplingSettings c;
  c.particleContacts = true;
  c.contactLock = contactLock;
  c.heavyContactSubsteps = heavySubsteps;
  auto body = makeBody(t.asset, btVector3(0, 0, 0), BodySettings{}, c);
  body->addToWorld(w.world.get());
  const Vec3 com = body->body().centreOfMass();
  const double radius = 0.15, ballMass = ratio * body->body().totalMass();
  btRigidBody* ball = w.addRigid(w.own(std::make_unique<btSphereShape>(btScalar(radius))), btScalar(ballMass),
                                 toBt(com + Vec3(-1.5, 0.1, 0.05)));
  ball->setLinearVelocity(btVector3(20, 0, 0));
  const double inertia = 0.4 * ballMass * radius * radius;
  auto momentum = [&] { return Vec3(body->body().linearMomentum() + ballMass * toVec3(ball->getLinearVelocity())); };
  auto angular = [&] {
    const Vec3 l = body->body().angularMomentum(Vec3::Zero());
    const Vec3 c = toVec3(ball->getWorldTransform().getOrigin());
    return Vec3(l + c.cross(ballMass * toVec3(ball->getLinearVelocity())) + inertia * toVec3(ball->getAngularVelocity()));
  };
  const Vec3 p0 = momentum(), l0 = angular();
  const double e0 = body->body().kineticEnergy() + rigidKineticEnergy(*ball);
  const Vec3 centre0 = (body->body().totalMass() * com + ballMass * toVec3(ball->getWorldTransform().getOrigin())) /
                       (body->body().totalMass() + ballMass);
  const double arm = (toVec3(ball->getWorldTransform().getOrigin()) - centre0).norm();
  Hit h;
  for (int k = 0; k < 60; ++k) {
    w.world->stepSimulation(kDt, 0);
    const double distance = signedSurfaceDistance(*body, toVec3(ball->getWorldTransform().getOrigin()));
    h.deepest = std::max(h.deepest, radius - distance);
    h.inside = h.inside || distance < 0;
    h.momentumError = std::max(h.momentumError, (momentum() - p0).norm() / p0.norm());
    h.angularError = std::max(h.angularError, (angular() - l0).norm() / (p0.norm() * arm));
    h.energy = std::max(h.energy, (body->body().kineticEnergy() + rigidKineticEnergy(*ball)) / e0);
  }
  h.ballVx = double(ball->getLinearVelocity().x());
  h.bodyVx = body->body().linearMomentum().x() / body->body().totalMass();
  return h;
}

std::vector<Target> targets() {
  const Result<TetMesh> bunny = tetrahedralisedBunny(1.0, 900);
  const Result<TetMesh> cube = cleave::test::tetgenBox(Vec3::Constant(1.0), 0.002, "heavy");
  EXPECT_TRUE(bunny) << (bunny ? "" : bunny.error());
  EXPECT_TRUE(cube) << (cube ? "" : cube.error());
  std::vector<Target> out = {{"1 m box, 1 ring", boxAsset()}, {"1 m box, 2 rings", boxAsset(1.0, 6, 2)}};
  if (cube) out.push_back({"tetgen 1 m cube, 1 ring", cookBody(cube.value(), CookSettings{.density = 1000, .rings = 1}).value()});
  if (bunny) out.push_back({"bunny 1 m, 2 rings", cookBody(bunny.value(), CookSettings{.density = 1000, .rings = 2}).value(), false});
  return out;
}

// Issue 23: a ball 0.1 times the body's mass at 20 m/s, and 1 times it but for the bunny, never gets its centre
// inside the body's surface, and the surface never gets into it by more than half its radius (with
// contactLock 0 the 1:1 ball ploughs into the 1-ring box and the tetgen cube); at every ratio the laws hold
// (|ΔP|/|P| ≤ 1e-5, |ΔL|/(|P|ℓ) ≤ 1e-3, kinetic energy never above the throw's by 0.5 %). Where the 10:1 and
// 100:1 balls and the bunny's 1:1 end is printed: the lock does not hold those yet (docs/coupling.md).
// Fracture is off: a ball that got inside pushed its way in, it did not break in.
TEST(HeavyImpacts, BallsAsHeavyAsASoftBodyDoNotPloughThroughIt) {
  for (const Target& t : targets())
    for (const double ratio : {0.1, 1.0, 10.0, 100.0}) {
      SCOPED_TRACE(testing::Message() << t.name << ", ball " << ratio << " of its mass");
      const Hit h = throwAt(t, ratio, BulletCouplingSettings{}.contactLock);
      std::printf("[heavy] %-24s %5.1f:1  deepest %.3f m, centre inside %s, ball vx %6.2f, body vx %6.2f, |dP|/|P| %.1e, "
                  "|dL|/(|P|l) %.1e, KE max/KE0 %.4f\n",
                  t.name, ratio, h.deepest, h.inside ? "yes" : "no", h.ballVx, h.bodyVx, h.momentumError, h.angularError,
                  h.energy);
      EXPECT_LT(h.momentumError, 1e-5);
      EXPECT_LT(h.angularError, 1e-3);
      EXPECT_LT(h.energy, 1.005);
      if (ratio < 1.0 || (ratio == 1.0 && t.heldAtEqualMass)) {
        EXPECT_FALSE(h.inside) << "the ball got inside the body";
        EXPECT_LT(h.deepest, 0.5 * 0.15);
      }
    }
}

// With heavyContactSubsteps the 10:1 and 100:1 balls do not get inside the lattice boxes or the bunny either
// (the tetgen cube still lets the 10:1 one in; docs/coupling.md), and the laws hold at every ratio.
TEST(HeavyImpacts, HeavySubstepsHoldBallsTenAndAHundredTimesTheBodysMass) {
  for (const Target& t : targets())
    for (const double ratio : {0.1, 1.0, 10.0, 100.0}) {
      SCOPED_TRACE(testing::Message() << t.name << ", ball " << ratio << " of its mass");
      const Hit h = throwAt(t, ratio, BulletCouplingSettings{}.contactLock, true);
      std::printf("[heavy substeps] %-24s %5.1f:1  deepest %.3f m, centre inside %s, ball vx %6.2f, body vx %6.2f, "
                  "|dP|/|P| %.1e, |dL|/(|P|l) %.1e, KE max/KE0 %.4f\n",
                  t.name, ratio, h.deepest, h.inside ? "yes" : "no", h.ballVx, h.bodyVx, h.momentumError, h.angularError,
                  h.energy);
      EXPECT_LT(h.momentumError, 1e-5);
      EXPECT_LT(h.angularError, 1e-3);
      EXPECT_LT(h.energy, 1.005);
      const bool tetgen = std::string(t.name).find("tetgen") != std::string::npos;
      if (ratio > 1.0 && !(tetgen && ratio == 10.0)) {
        EXPECT_FALSE(h.inside) << "the ball got inside the body";
        EXPECT_LT(h.deepest, 0.5 * 0.15);
      }
    }
}

// A ball 10 and 100 times the body's mass, at rest, 1 or 10 m/s, falls onto a body resting on static ground
// and squeezes it there, with heavyContactSubsteps (more contact substeps the faster the ball moves
// relative to the body). The kinetic energy of body and ball never exceeds the start's plus gravity's work
// by more than 2 % (the extremes matrix's bound): a contact substep shorter than the last one while the
// ball presses the body would stiffen its dent by (h_old/h_new)² and throw it off (contact_substeps.cpp).
TEST(HeavyImpacts, ABodySqueezedOntoTheGroundByAHeavyBallGainsNoEnergy) {
  // Coarse bodies (4 particles a side, a tetgen cube of at most 0.02 m³ tetrahedra): the ball fills much of
  // their cells, and without the rule the shrinking substeps gain up to ×2.1 (lattice, 1 ring), ×9.9 (2 rings)
  // and ×2.4 (tetgen, 2 rings) here; finer ones (6 cells, the 0.002 m³ cube) did not gain either way.
  const Result<TetMesh> coarse = cleave::test::tetgenBox(Vec3::Constant(1.0), 0.02, "squeeze");
  ASSERT_TRUE(coarse) << coarse.error();
  const std::vector<Target> bodies = {{"1 m box, 3 cells, 1 ring", boxAsset(1.0, 3)},
                                      {"1 m box, 3 cells, 2 rings", boxAsset(1.0, 3, 2)},
                                      {"tetgen coarse cube, 1 ring", cookBody(coarse.value(), CookSettings{.density = 1000, .rings = 1}).value()},
                                      {"tetgen coarse cube, 2 rings", cookBody(coarse.value(), CookSettings{.density = 1000, .rings = 2}).value()}};
  for (const Target& t : bodies)
    for (const double ratio : {10.0, 100.0})
      for (const double speed : {0.0, 1.0, 10.0}) {
        SCOPED_TRACE(testing::Message() << t.name << ", ball " << ratio << " of its mass at " << speed << " m/s");
        const btVector3 gravity(0, -9.81f, 0);
        TestWorld w(false, gravity);
        w.addRigid(w.own(std::make_unique<btBoxShape>(btVector3(5, 0.5f, 5))), 0, btVector3(0, -0.5f, 0));
        BulletCouplingSettings c;
        c.particleContacts = true;
        c.heavyContactSubsteps = true;
        double low = 1e9, high = -1e9;
        for (const Vec3& r : t.asset->mesh.rest) {
          low = std::min(low, r.y());
          high = std::max(high, r.y());
        }
        auto body = makeBody(t.asset, btVector3(0, btScalar(c.margin - low), 0), BodySettings{}, c);
        body->addToWorld(w.world.get());
        const double bodyMass = body->body().totalMass(), ballMass = ratio * bodyMass;
        const btScalar radius = 0.2f;
        btRigidBody* ball = w.addBall(radius, btScalar(ballMass),
                                      btVector3(0.1f, btScalar(high - low + c.margin) + radius + 0.05f, 0.05f));
        ball->setLinearVelocity(btVector3(0, -btScalar(speed), 0));
        ball->setActivationState(DISABLE_DEACTIVATION);
        const Vec3 g = toVec3(gravity), com0 = body->body().centreOfMass(), ball0 = toVec3(ball->getWorldTransform().getOrigin());
        const double ke0 = body->body().kineticEnergy() + rigidKineticEnergy(*ball);
        const double floor = 0.5 * (bodyMass + ballMass) * 1e-6 + 1e-3;
        double worst = 0;
        int most = 1;
        for (int k = 0; k < 90; ++k) {
          w.world->stepSimulation(kDt, 0);
          most = std::max(most, body->contactSubstepCount());
          const double work = bodyMass * g.dot(body->body().centreOfMass() - com0) +
                              ballMass * g.dot(toVec3(ball->getWorldTransform().getOrigin()) - ball0);
          const double ke = body->body().kineticEnergy() + rigidKineticEnergy(*ball);
          const double input = ke0 + work;
          if (input > floor) worst = std::max(worst, ke / input);
          if (!(ke <= input + 0.02 * (ke0 + std::abs(work)) + floor)) {
            ADD_FAILURE() << "frame " << k << ": " << ke << " J, input " << input << " J";
            break;
          }
        }
        std::printf("[squeeze] %-26s %5.0f:1 at %.0f m/s: KE max / input %.4f, contact substeps up to %d\n", t.name, ratio,
                    speed, worst, most);
      }
}

}  // namespace
}  // namespace cleave::bullet::test
