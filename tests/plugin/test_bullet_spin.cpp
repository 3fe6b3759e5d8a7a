// A cleave body thrown spinning in a Bullet world without gravity turns like a btRigidBody of the same
// mass and inertia (issue 25, acceptance 2): the core step keeps a free body's angular momentum.
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "cleave/presets.h"
#include "plugin_test_world.h"

namespace cleave::bullet::test {
namespace {

constexpr btScalar kDt = btScalar(1.0 / 60.0);

struct SpinCase {
  const char* name;
  BodySettings settings;
  btVector3 axis;  // unit
};

void PrintTo(const SpinCase& c, std::ostream* os) { *os << c.name; }

class ThrownSpin : public ::testing::TestWithParam<SpinCase> {};

TEST_P(ThrownSpin, TurnsLikeARigidBodyOfTheSameMassAndInertia) {
  const SpinCase& c = GetParam();
  TestWorld w(false, btVector3(0, 0, 0));
  auto body = makeBody(boxAsset(1.0, 4), btVector3(0, 0, 0), c.settings);
  body->addToWorld(w.world.get());
  ASSERT_EQ(body->proxyCount(), 1);
  btRigidBody* proxy = body->proxy(0);

  // The reference: a box with the proxy's mass, principal inertia and transform, 10 m away.
  btBoxShape* shape = w.own(std::make_unique<btBoxShape>(btVector3(0.5f, 0.5f, 0.5f)));
  const btScalar mass = 1 / proxy->getInvMass();
  btRigidBody::btRigidBodyConstructionInfo info(mass, nullptr, shape, proxy->getLocalInertia());
  btTransform start = proxy->getWorldTransform();
  start.setOrigin(start.getOrigin() + btVector3(10, 0, 0));
  info.m_startWorldTransform = start;
  w.bodies.push_back(std::make_unique<btRigidBody>(info));
  btRigidBody* rigid = w.bodies.back().get();
  w.world->addRigidBody(rigid);

  // Thrown: both get the same linear and angular velocity (the proxy passes its change on to the
  // particles as dv + dω × (x − c) in the next substep).
  const btVector3 omega = btScalar(5) * c.axis, v(1, 0.5f, 0);
  for (btRigidBody* b : {proxy, rigid}) {
    b->setLinearVelocity(v);
    b->setAngularVelocity(omega);
    b->setActivationState(DISABLE_DEACTIVATION);
  }
  for (int step = 0; step < 120; ++step) w.world->stepSimulation(kDt, 0);

  const btVector3 cleave = body->proxy(0)->getAngularVelocity(), reference = rigid->getAngularVelocity();
  const double error = double((cleave - reference).length() / reference.length());
  std::printf("[ thrown spin ] %s: ω cleave (%.4f %.4f %.4f), rigid (%.4f %.4f %.4f) rad/s, |Δω|/|ω| = %.1e\n", c.name,
              double(cleave.x()), double(cleave.y()), double(cleave.z()), double(reference.x()), double(reference.y()),
              double(reference.z()), error);
  EXPECT_LE(error, 0.01);
  EXPECT_LE(double((body->proxy(0)->getLinearVelocity() - rigid->getLinearVelocity()).length()), 0.01 * v.length());
}

BodySettings balanced() { return presetSettings(Preset::Balanced).body; }

INSTANTIATE_TEST_SUITE_P(
    Settings, ThrownSpin,
    ::testing::Values(SpinCase{"default_about_y", BodySettings{}, btVector3(0, 1, 0)},
                      SpinCase{"default_skew", BodySettings{}, btVector3(1, 2, 3).normalized()},
                      SpinCase{"balanced_about_y", balanced(), btVector3(0, 1, 0)},
                      SpinCase{"balanced_skew", balanced(), btVector3(1, 2, 3).normalized()}),
    [](const auto& param) { return std::string(param.param.name); });

}  // namespace
}  // namespace cleave::bullet::test
