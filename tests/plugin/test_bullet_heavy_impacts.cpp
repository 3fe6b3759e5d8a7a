// Heavy balls at the particles (BulletCouplingSettings::particleContacts, contactLock): a ball as heavy as a
// soft floating body, or lighter, does not plough through it; momentum is exchanged exactly and the kinetic
// energy never grows, at every mass ratio (issue 23; docs/coupling.md, "Heavy balls: the compression lock").
#include <cstdio>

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
Hit throwAt(const Target& t, double ratio, double contactLock) {
  TestWorld w(false, btVector3(0, 0, 0));
  BulletCouplingSettings c;
  c.particleContacts = true;
  c.contactLock = contactLock;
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

}  // namespace
}  // namespace cleave::bullet::test
