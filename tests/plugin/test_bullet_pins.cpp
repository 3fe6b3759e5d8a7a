// Pins through the plugin: a body held at its top hangs in a Bullet world, keeps colliding, and
// the pin survives Bullet's sleeping.
#include <cstdio>

#include <gtest/gtest.h>

#include "plugin_test_world.h"

using namespace cleave;
using namespace cleave::bullet;
using namespace cleave::bullet::test;

// With either coupling: at the particles the held top takes the ball's contacts as a support does (the
// ball gives way by all of each push), at the proxies Bullet meets the body's hull.
TEST(BulletPins, AHeldBodyHangsAndAFallingBallStillHitsIt) {
  for (const bool particles : {true, false}) {
    SCOPED_TRACE(particles ? "particle contacts" : "proxies");
    TestWorld w;
    BulletCouplingSettings coupling;
    coupling.particleContacts = particles;
    auto body = makeBody(boxAsset(1.0, 4, 2), btVector3(0, 2, 0), BodySettings{}, coupling);
    body->addToWorld(w.world.get());
    const Body& core = body->body();
    std::vector<int> top;
    for (int i = 0; i < core.particleCount(); ++i)
      if (core.asset().mesh.rest[i].y() > 0.49) {
        body->pin(i);
        top.push_back(i);
      }
    const std::vector<Vec3> held(core.positions().begin(), core.positions().end());
    const double radius = 0.2;
    btRigidBody* ball = w.addBall(btScalar(radius), 50, btVector3(0, 4, 0));
    double lowestBall = 10;
    for (int k = 0; k < 240; ++k) {
      w.world->stepSimulation(1.0f / 60, 1, 1.0f / 60);
      lowestBall = std::min(lowestBall, double(ball->getCenterOfMassPosition().y()));
    }
    for (int i : top) EXPECT_LT((core.positions()[i] - held[i]).norm(), 1e-9) << "pinned particle " << i << " moved";
    const double ballY = double(ball->getCenterOfMassPosition().y());
    std::printf("[pins %s] ball lowest %.4f m, at 4 s %.4f m at %.2e m/s (top 2.5 m + radius %.1f m)\n",
                particles ? "particles" : "proxies", lowestBall, ballY, double(ball->getLinearVelocity().length()), radius);
    // The body (top at y = 2.5 m) stopped the ball above it: the pinned body still collides (at the proxies
    // the ball dips 5 cm while it lands, at the particles not at all), and the ball rests one radius above
    // its top (within the margins and 1 cm).
    EXPECT_GT(lowestBall, 2.5);
    EXPECT_NEAR(ballY, 2.5 + radius, 2 * coupling.margin + 0.01);
    EXPECT_LT(double(ball->getLinearVelocity().length()), 0.01);
    body->removeFromWorld();
  }
}

TEST(BulletPins, UnpinLetsItFall) {
  TestWorld w;
  auto body = makeBody(boxAsset(1.0, 3, 1), btVector3(0, 2, 0));
  body->addToWorld(w.world.get());
  for (int i = 0; i < body->body().particleCount(); ++i) body->pin(i);
  for (int k = 0; k < 30; ++k) w.world->stepSimulation(1.0f / 60, 1, 1.0f / 60);
  const double y0 = body->body().centreOfMass().y();
  EXPECT_NEAR(y0, 2.0, 1e-9);
  for (int i = 0; i < body->body().particleCount(); ++i) body->unpin(i);
  for (int k = 0; k < 30; ++k) w.world->stepSimulation(1.0f / 60, 1, 1.0f / 60);
  EXPECT_LT(body->body().centreOfMass().y(), y0 - 0.5);  // about ½ g t² = 1.2 m
  body->removeFromWorld();
}

// FractureBody::setSettings while a body hangs from its pins: fewer iterations make it softer (its
// centre hangs lower than its twin's), the world's gravity stays the body's whatever the settings say,
// and settings out of range are refused with a message, the old ones kept.
TEST(BulletPins, SetSettingsSoftensAHangingBodyAndKeepsTheWorldsGravity) {
  double hang[2] = {0, 0};
  for (int soft = 0; soft < 2; ++soft) {
    TestWorld w;
    auto body = makeBody(boxAsset(1.0, 4, 1), btVector3(0, 2, 0));
    body->addToWorld(w.world.get());
    for (int i = 0; i < body->body().particleCount(); ++i)
      if (body->body().asset().mesh.rest[i].y() > 0.49) body->pin(i);
    for (int k = 0; k < 5; ++k) w.world->stepSimulation(1.0f / 60, 1, 1.0f / 60);
    const Vec3 gravity = body->body().settings().gravity;
    if (soft) {
      BodySettings s = body->body().settings();
      s.iterations = 1;
      s.stiffness = 0.5;
      s.gravity = Vec3(0, 50, 0);
      ASSERT_TRUE(body->setSettings(s));
      EXPECT_EQ(body->body().settings().iterations, 1);
      EXPECT_EQ(body->body().settings().gravity, gravity);
      s.stiffness = 2;
      const auto refused = body->setSettings(s);
      ASSERT_FALSE(refused);
      EXPECT_NE(refused.error().find("stiffness"), std::string::npos) << refused.error();
      EXPECT_EQ(body->body().settings().stiffness, 0.5);
    }
    for (int k = 0; k < 120; ++k) w.world->stepSimulation(1.0f / 60, 1, 1.0f / 60);
    EXPECT_EQ(body->body().settings().gravity, gravity);
    hang[soft] = body->body().centreOfMass().y();
    body->removeFromWorld();
  }
  EXPECT_LT(hang[1], hang[0] - 1e-3) << "stiff " << hang[0] << " m, soft " << hang[1] << " m";
}
