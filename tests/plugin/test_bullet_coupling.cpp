// Two-way coupling against the real Bullet: momentum and energy in impacts, fast impacts, rest.
#include <cstdio>

#include <gtest/gtest.h>

#include "plugin_test_world.h"

namespace cleave::bullet::test {
namespace {

constexpr btScalar kDt = btScalar(1.0 / 60.0);

struct ImpactParam {
  double massRatio;  // ball mass / body mass
  double restitution;
};

class BallImpact : public ::testing::TestWithParam<ImpactParam> {};

// A ball hits a free-floating 1 m box (343 particles, 1000 kg) at 5 m/s in zero gravity.
TEST_P(BallImpact, ConservesMomentumAndNeverGainsEnergy) {
  const ImpactParam param = GetParam();
  TestWorld w(false, btVector3(0, 0, 0));
  BulletCouplingSettings coupling;
  coupling.restitution = param.restitution;
  auto body = makeBody(boxAsset(), btVector3(0, 0, 0), BodySettings{}, coupling);
  body->addToWorld(w.world.get());
  const double ballMass = param.massRatio * body->body().totalMass();
  const btScalar radius = 0.2f;
  btRigidBody* ball = w.addBall(radius, btScalar(ballMass), btVector3(-1.5f, 0.1f, 0.05f), btScalar(param.restitution));
  ball->setLinearVelocity(btVector3(5, 0, 0));

  auto momentum = [&]() -> Vec3 { return body->body().linearMomentum() + ballMass * toVec3(ball->getLinearVelocity()); };
  auto energy = [&]() -> double { return body->body().kineticEnergy() + rigidKineticEnergy(*ball); };
  const Vec3 p0 = momentum();
  const double e0 = energy();
  double eMax = e0, pErrMax = 0;
  for (int step = 0; step < 120; ++step) {
    w.world->stepSimulation(kDt, 0);
    eMax = std::max(eMax, energy());
    pErrMax = std::max(pErrMax, (momentum() - p0).norm() / p0.norm());
  }
  const double bodyVx = body->body().linearMomentum().x() / body->body().totalMass();
  std::printf("[impact] ratio %.1f e %.1f: |dP|/|P| max %.2e, KE max/KE0 %.5f, KE end/KE0 %.4f, ball vx %.3f, body vx %.3f\n",
              param.massRatio, param.restitution, pErrMax, eMax / e0, energy() / e0, double(ball->getLinearVelocity().x()),
              bodyVx);
  EXPECT_LT(pErrMax, 0.01);
  EXPECT_LT(eMax, 1.01 * e0);
  EXPECT_GT(bodyVx, 0.1) << "the body was not hit";
  EXPECT_LT(double(ball->getLinearVelocity().x()), bodyVx + 0.5) << "the ball passed through";
}

INSTANTIATE_TEST_SUITE_P(MassRatios, BallImpact,
                         ::testing::Values(ImpactParam{0.1, 0}, ImpactParam{1, 0}, ImpactParam{10, 0},
                                           ImpactParam{0.1, 0.5}, ImpactParam{1, 0.5}, ImpactParam{10, 0.5}));

// 20 m/s (0.33 m per 1/60 s step, 2.2 ball radii) into the soft 1-ring box, default coupling (contacts at
// the particles). A ball ten times the body's mass needs heavyContactSubsteps: under the default it pushes
// the front through the box (0.385 m in; a documented limit, docs/limits.md), so that case sets it.
TEST(FastImpact, BallNeverPassesThroughAndPenetrationStaysSmall) {
  for (const double massRatio : {0.1, 1.0, 10.0}) {
    TestWorld w(false, btVector3(0, 0, 0));
    BulletCouplingSettings coupling;
    coupling.heavyContactSubsteps = massRatio > 1;
    auto body = makeBody(boxAsset(), btVector3(0, 0, 0), BodySettings{}, coupling);
    body->addToWorld(w.world.get());
    const double radius = 0.15;
    btRigidBody* ball = w.addBall(btScalar(radius), btScalar(massRatio * body->body().totalMass()), btVector3(-1.5f, 0.1f, 0.05f));
    ball->setLinearVelocity(btVector3(20, 0, 0));
    double maxPenetration = 0;
    bool passed = false;
    for (int step = 0; step < 60; ++step) {
      w.world->stepSimulation(kDt, 0);
      const Vec3 c = toVec3(ball->getWorldTransform().getOrigin());
      btVector3 lo, hi;
      body->aabb(lo, hi);
      passed = passed || c.x() > double(hi.x());
      maxPenetration = std::max(maxPenetration, radius - signedSurfaceDistance(*body, c));
    }
    std::printf("[fast impact] ratio %.1f: max penetration %.3f m = %.2f ball radii, ball vx %.2f, body vx %.2f\n", massRatio,
                maxPenetration, maxPenetration / radius, double(ball->getLinearVelocity().x()),
                body->body().linearMomentum().x() / body->body().totalMass());
    EXPECT_FALSE(passed);
    EXPECT_LT(maxPenetration, 0.5 * radius);
  }
}

// Sphere (≈1.4k particles, 5-ring clusters) dropped 0.5 m onto a static plane comes to rest on it.
TEST(Rest, SphereOnPlaneSettles) {
  TestWorld w;
  w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
  BodySettings settings;
  settings.linearDamping = 0.5;  // 1/s: damps the shape-matching wobble, not needed for contact
  auto body = makeBody(sphereAsset(), btVector3(0, 1.0f, 0), settings);
  body->addToWorld(w.world.get());
  const double margin = body->couplingSettings().margin;
  double lowest = 1e9, maxSpeedAt5 = 0, maxMotionAt5 = 0, speedBeforeSleep = 0;
  int sleptAt = -1;
  std::vector<Vec3> before;
  for (int step = 0; step < 300; ++step) {
    if (step == 299) before.assign(body->positions().begin(), body->positions().end());
    w.world->stepSimulation(kDt, 0);
    for (const Vec3& x : body->positions()) lowest = std::min(lowest, x.y());
    if (sleptAt < 0 && body->isGroupSleeping(0)) sleptAt = step;
    if (sleptAt < 0) speedBeforeSleep = maxParticleSpeed(*body);
  }
  maxSpeedAt5 = maxParticleSpeed(*body);
  for (int i = 0; i < body->particleCount(); ++i)
    maxMotionAt5 = std::max(maxMotionAt5, (body->positions()[i] - before[i]).norm() / double(kDt));
  double restLowest = 1e9;
  for (const Vec3& x : body->positions()) restLowest = std::min(restLowest, x.y());
  std::printf("[rest] %d particles: lowest y during fall %.4f m, at rest %.4f m (margin %.3f), max speed at 5 s %.2e m/s, "
              "displacement speed %.2e m/s, asleep from step %d (max speed just before: %.2e m/s)\n",
              body->particleCount(), lowest, restLowest, margin, maxSpeedAt5, maxMotionAt5, sleptAt, speedBeforeSleep);
  EXPECT_LT(maxSpeedAt5, 1e-3);
  EXPECT_LT(maxMotionAt5, 1e-3);
  EXPECT_GT(lowest, -(margin + 0.005));
  EXPECT_GT(body->body().centreOfMass().y(), 0.3);
}

// A box body resting on a static box with a ball resting on top stays put for 10 s.
TEST(Rest, BallOnBodyOnBoxIsStable) {
  TestWorld w;
  w.addRigid(w.own(std::make_unique<btBoxShape>(btVector3(2, 0.5f, 2))), 0, btVector3(0, -0.5f, 0));
  auto body = makeBody(boxAsset(), btVector3(0, 0.5f + 0.02f, 0));
  body->addToWorld(w.world.get());
  btRigidBody* ball = w.addBall(0.2f, 100, btVector3(0, 1.0f + 0.2f + 0.05f, 0));
  const Vec3 com0 = body->body().centreOfMass();
  double maxDrift = 0, maxBallSpeedLate = 0, lowestBall = 1e9;
  for (int step = 0; step < 600; ++step) {
    w.world->stepSimulation(kDt, 0);
    if (step > 120) {
      maxDrift = std::max(maxDrift, (body->body().centreOfMass() - com0).norm());
      maxBallSpeedLate = std::max(maxBallSpeedLate, double(ball->getLinearVelocity().length()));
      lowestBall = std::min(lowestBall, double(ball->getWorldTransform().getOrigin().y()));
    }
  }
  btVector3 lo, hi;
  body->aabb(lo, hi);
  std::printf("[stack] body COM drift %.4f m, ball speed after 2 s max %.2e m/s, ball lowest y %.4f (body top %.4f)\n",
              maxDrift, maxBallSpeedLate, lowestBall, double(hi.y()));
  EXPECT_LT(maxDrift, 0.05);
  EXPECT_LT(maxBallSpeedLate, 0.05);
  EXPECT_GT(lowestBall, double(hi.y()) + 0.2 - 0.03);
  EXPECT_LT(std::abs(double(ball->getWorldTransform().getOrigin().x())), 0.05);
}

}  // namespace
}  // namespace cleave::bullet::test
