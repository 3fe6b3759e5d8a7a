// The ends of the accepted ranges in a Bullet world: a body dropped onto a static ground at the
// smallest accepted stiffness, the largest accepted time step and the largest accepted gravity gains
// no energy (kinetic + potential never above the start's by more than 0.5 %) and no particle sinks
// below the ground by more than the proxies' margin + 1 mm; just past each end the value is refused,
// by name. Box, sphere and capsule, 1 and 2 rings, flat and tilted. (During the drop a body dips up
// to one step's travel below the margin before the contact stops it: checked at rest only.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "cleave/bullet/fracture_body_group.h"
#include "plugin_test_world.h"

namespace cleave::bullet::test {
namespace {

struct Drop {
  double energyRatio = 0;  // max over steps of (KE + PE) / the start's
  double lowest = 1e300;   // lowest particle y (m) over the whole drop; the ground's top is y = 0
  double restLowest = 1e300;  // the same over the last quarter (at rest)
};

std::shared_ptr<const BodyAsset> shapeAsset(const std::string& shape, int rings) {
  Result<TetMesh> mesh = shape == "box"      ? makeBox(Vec3(0.4, 0.4, 0.4), Eigen::Vector3i(4, 4, 4))
                         : shape == "sphere" ? makeSphere(0.2, 0.07)
                                             : makeCapsule(0.12, 0.3, 0.06);
  return cookBody(std::move(mesh).value(), CookSettings{.density = 1000, .rings = rings}).value();
}

// The body's lowest point starts `height` above the ground (top face y = 0); `seconds` of Bullet
// steps of dt (one core step each).
Drop drop(const std::string& shape, int rings, BodySettings settings, double dt, double gravity, double tilt = 0,
          double height = 0.2, double seconds = 2, const BulletCouplingSettings& coupling = {}) {
  TestWorld w(false, btVector3(0, btScalar(-gravity), 0));
  w.addRigid(w.own(std::make_unique<btBoxShape>(btVector3(20, 0.5f, 20))), 0, btVector3(0, -0.5f, 0));
  auto asset = shapeAsset(shape, rings);
  double minY = 1e300;
  for (const Vec3& x : asset->mesh.rest) minY = std::min(minY, x.y());
  settings.gravity = Vec3(0, -gravity, 0);
  btTransform t(btQuaternion(btVector3(1, 0, 1).normalized(), btScalar(tilt)), btVector3(0, btScalar(height - minY), 0));
  auto body = std::move(FractureBody::create(asset, settings, coupling, t)).value();
  body->addToWorld(w.world.get());
  const double m = body->body().totalMass();
  auto energy = [&] { return body->body().kineticEnergy() + m * gravity * body->body().centreOfMass().y(); };
  const double e0 = energy();
  Drop d;
  const int steps = static_cast<int>(seconds / dt + 0.5);
  for (int k = 0; k < steps; ++k) {
    w.world->stepSimulation(btScalar(dt), 0);
    d.energyRatio = std::max(d.energyRatio, energy() / e0);
    for (const Vec3& x : body->body().positions()) {
      d.lowest = std::min(d.lowest, x.y());
      if (4 * k >= 3 * steps) d.restLowest = std::min(d.restLowest, x.y());
    }
  }
  return d;
}

constexpr double kEnergyGain = 0.005;  // (KE + PE) may exceed the start's by this fraction at most
const BulletCouplingSettings kCoupling{};

// Every shape, 1 and 2 rings, dropped flat and tilted by 0.5 rad: no energy gain, and at rest no
// particle deeper than the margin + 1 mm below the ground. `label` names the range end.
void expectPhysical(const char* label, const BodySettings& settings, double dt, double gravity) {
  for (const char* shape : {"box", "sphere", "capsule"})
    for (int rings : {1, 2})
      for (double tilt : {0.0, 0.5}) {
        const Drop d = drop(shape, rings, settings, dt, gravity, tilt, 0.2, 1.0 + std::sqrt(0.4 / gravity));
        std::printf("[range end] %s, %s %d-ring tilt %.1f: max energy / start %.4f, lowest at rest %.4f m (during "
                    "the drop %.4f m)\n", label, shape, rings, tilt, d.energyRatio, d.restLowest, d.lowest);
        EXPECT_LE(d.energyRatio, 1 + kEnergyGain) << label << ", " << shape << " " << rings << "-ring tilt " << tilt;
        EXPECT_GE(d.restLowest, -(kCoupling.margin + 1e-3)) << label << ", " << shape << " " << rings << "-ring tilt " << tilt;
      }
}

TEST(RangeEnds, StiffnessZeroIsPhysical) {
  BodySettings s;
  s.stiffness = setting_range::stiffness.lo;
  ASSERT_TRUE(validateSettings(s));
  expectPhysical("stiffness 0", s, 1.0 / 60, 9.81);
}

TEST(RangeEnds, LargestAcceptedStepIsPhysical) {
  const double dt = maxCouplingStep(Vec3(0, -9.81, 0), kCoupling);
  ASSERT_TRUE(validateCouplingStep(dt, Vec3(0, -9.81, 0), kCoupling));
  expectPhysical("largest step at 9.81 m/s²", BodySettings{}, dt, 9.81);
}

TEST(RangeEnds, LargestAcceptedGravityIsPhysical) {
  const double g = setting_range::gravityComponent.hi;
  const double dt = maxCouplingStep(Vec3(0, -g, 0), kCoupling);
  ASSERT_TRUE(validateCouplingStep(dt, Vec3(0, -g, 0), kCoupling));
  expectPhysical("gravity 1e4 m/s² at its largest step", BodySettings{}, dt, g);
}

TEST(RangeEnds, PastTheEndsIsRefusedByName) {
  BodySettings s;
  s.stiffness = -1e-9;
  Result<void> r = validateSettings(s);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("stiffness"), std::string::npos) << r.error();
  s = BodySettings{};
  s.gravity.y() = -1.01e4;
  r = validateSettings(s);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("gravity"), std::string::npos) << r.error();
  const Vec3 g(0, -9.81, 0);
  r = validateCouplingStep(1.01 * maxCouplingStep(g, kCoupling), g, kCoupling);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("timeStep"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("gravity"), std::string::npos) << r.error();
  EXPECT_TRUE(validateCouplingStep(1.0, Vec3::Zero(), kCoupling));  // no gravity: no limit
}

// Why the step is limited: past it a resting box sinks into the ground. The limit keeps a margin: with
// float Bullet the box sinks at twice the largest step; double Bullet still holds it at eight times (7 mm
// in, since makeBox mirrors its split) and sinks at ten (the limit is set for float, the precision cleave
// is built for by default).
TEST(RangeEnds, PastTheLargestStepABoxSinks) {
  BulletCouplingSettings proxies;  // the limit is the proxies' (their margin); the particle contacts hold it
  proxies.particleContacts = false;
  const double factor = sizeof(btScalar) == 8 ? 10 : 2;
  const double dt = factor * maxCouplingStep(Vec3(0, -9.81, 0), proxies);
  EXPECT_LT(drop("box", 1, BodySettings{}, dt, 9.81, 0, 0.2, 2, proxies).restLowest, -0.05);
}

// A Bullet substep longer than the core's longest step (kMaxTimeStep: a variable-step world given a
// 2.5 s hitch with maxSubSteps 0) is split into core steps, not dropped: a body in free fall gains
// g·t, and its proxy stays on its particles, alone or in a group, with either coupling.
TEST(RangeEnds, ABulletSubstepOverTheCoresLongestIsSplitNotDropped) {
  const double seconds = 2.5, g = 9.81;
  for (bool particles : {false, true})
    for (bool grouped : {false, true}) {
      TestWorld w(false, btVector3(0, btScalar(-g), 0));
      BulletCouplingSettings coupling;
      coupling.particleContacts = particles;
      BodySettings settings;
      settings.gravity = Vec3(0, -g, 0);
      auto body = std::move(FractureBody::create(shapeAsset("box", 1), settings, coupling, btTransform::getIdentity())).value();
      body->addToWorld(w.world.get());
      FractureBodyGroup group;
      if (grouped) {
        group.add(*body);
        group.addToWorld(w.world.get());
      }
      w.world->stepSimulation(btScalar(seconds), 0);
      const Body& core = body->body();
      const double vy = core.linearMomentum().y() / core.totalMass();
      const char* label = particles ? "particle contacts" : "proxies";
      const double worldG = double(btScalar(g));  // the body takes the world's (float) gravity
      EXPECT_NEAR(vy, -worldG * seconds, 1e-9 * g * seconds) << label << (grouped ? ", grouped" : "");
      const btVector3 proxy = body->proxy(0)->getCenterOfMassPosition();
      EXPECT_LT((toVec3(proxy) - core.centreOfMass()).norm(), 1e-4) << label << (grouped ? ", grouped" : "");
      if (grouped) group.removeFromWorld();
    }
}

}  // namespace
}  // namespace cleave::bullet::test
