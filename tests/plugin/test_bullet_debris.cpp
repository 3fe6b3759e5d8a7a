// Debris: fragments with at most BulletCouplingSettings::debrisMaxParticles particles become plain
// Bullet rigid bodies.
//
// Scene (as tests/plugin/test_bullet_fragments.cpp, with 1-ring clusters): a dumbbell stands on a static plane; its lower ball
// is held and its upper ball pulled up (plugin pins) until the bar breaks into two pieces and a few
// chips off the crack; then the pins are released and everything settles for 6 s. With the threshold
// just below the pieces' size every chip is handed off.
//
// Measured at each hand-off, in the substep it happened (one substep per stepSimulation, so the state
// the test reads is the hand-off substep's): the rigid body's mass and linear and angular momentum,
// read back from Bullet, against the same quantities summed over the chip's particles (the core's
// velocities, which the plugin has not touched yet in that substep); over the whole run the total mass
// (core particles + debris bodies); afterwards where debris particles are reported (the rigid body's
// transform of their hand-off offsets) and that debris lands on the floor and rests there.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "plugin_test_world.h"
#include "pulled_dumbbell.h"

namespace cleave::bullet::test {
namespace {

constexpr btScalar kDt = btScalar(1.0 / 60.0);
constexpr int kPiece = 100;  // the two pieces the bar breaks into have ≈ 600 particles, chips ≤ 20

struct DebrisRun {
  int brokeAt = -1;
  int debris = 0;
  int handOffs = 0;               // debris events seen (each once)
  int fragments = 0;
  double worstMassError = 0;      // relative, per debris: Bullet's mass vs its particles' (kg)
  double worstMomentumError = 0;  // relative, per debris: |m·v (Bullet) − Σ m v (particles)| / |Σ m v|
  double worstAngularError = 0;   // relative: |I·ω (Bullet) − L (particles)| / (|L| + 1e-9 kg m²/s)
  double totalMassError = 0;      // relative, worst over all steps: core (non-debris) + debris bodies − asset
  double worstFollowError = 0;    // m: reported particle position vs the rigid body's transform of it
  double worstFragmentOriginError = 0;  // m: fragmentTransform origin vs the debris body's
  double lowestDebrisParticle = 1e300;  // m, over the 6 s after the release
  double fastestFall = 0;               // m/s: the fastest downward speed of any debris body over those 6 s
  double lowestDebrisParticleAtEnd = 1e300;  // m
  double highestHandOff = -1e300;       // m: debris centre height at its hand-off
  double highestAtEnd = -1e300;         // m: debris centre height at the end
  double fastestDebrisAtEnd = 0;        // m/s
  int debrisOnFloor = 0;                // at the end: debris with a particle within 2 cm of the plane
  double fastestOnFloor = 0;            // m/s, of those
  int restingOnFloor = 0;               // of those, slower than Bullet's linear sleeping threshold (0.05 m/s)
  int debrisWithWorldGravity = 0;
  std::uint64_t hash = 0;
  int objectsWithBody = 0, objectsAfterRemove = 0, objectsAfterReAdd = 0, objectsAfterDelete = 0;
  int debrisStillInWorld = 0;  // after removeFromWorld: debris bodies with a broadphase handle
};

double totalMassError(const FractureBody& body) {
  const std::span<const double> m = body.body().masses();
  double mass = 0, asset = 0;
  for (int i = 0; i < body.particleCount(); ++i) {
    asset += m[i];
    if (body.particleDebris(i) < 0) mass += m[i];
  }
  for (int d = 0; d < body.debrisCount(); ++d) mass += 1.0 / double(body.debris(d)->getInvMass());
  return std::abs(mass - asset) / asset;
}

DebrisRun breakDumbbell(int debrisMaxParticles, bool settle = true) {
  DebrisRun r;
  TestWorld w;
  // 1-ring clusters: the 2-ring bar parts cleanly in two (no chips) since past-limit clusters break
  // whatever their history; the 1-ring one sheds chips off its crack.
  PulledDumbbell scene(0.03, 1);
  scene.coupling.debrisMaxParticles = debrisMaxParticles;
  auto body = scene.addTo(w);
  const int objectsWithoutBody = 1;
  const std::span<const double> m = body->body().masses();
  std::vector<Vec3> offset(body->particleCount(), Vec3::Zero());  // debris particle in its body's frame at hand-off

  auto checkHandOffs = [&] {
    for (int d : body->debrisEvents()) {
      ++r.handOffs;
      const btRigidBody& b = *body->debris(d);
      const std::span<const Vec3> x = body->positions(), v = body->body().velocities();
      double mass = 0;
      Vec3 c = Vec3::Zero(), p = Vec3::Zero();
      for (int i = 0; i < body->particleCount(); ++i)
        if (body->particleDebris(i) == d) mass += m[i], c += m[i] * x[i], p += m[i] * v[i];
      c /= mass;
      Vec3 l = Vec3::Zero();
      const btTransform t = b.getWorldTransform();
      for (int i = 0; i < body->particleCount(); ++i)
        if (body->particleDebris(i) == d) {
          l += m[i] * (x[i] - c).cross(v[i]);
          offset[i] = toVec3(t.invXform(toBt(x[i])));
        }
      const double bodyMass = 1.0 / double(b.getInvMass());
      const Vec3 pBody = bodyMass * toVec3(b.getLinearVelocity());
      const Vec3 lBody = toVec3(b.getInvInertiaTensorWorld().inverse() * b.getAngularVelocity());
      r.worstMassError = std::max(r.worstMassError, std::abs(bodyMass - mass) / mass);
      r.worstMomentumError = std::max(r.worstMomentumError, (pBody - p).norm() / p.norm());
      r.worstAngularError = std::max(r.worstAngularError, (lBody - l).norm() / (l.norm() + 1e-12));
      if (std::getenv("DEBRIS_DEBUG")) {
        int n = 0;
        for (int i = 0; i < body->particleCount(); ++i) n += body->particleDebris(i) == d;
        std::printf("  hand-off %d: %d particles, mass %.4g, c (%.3f %.3f %.3f), |p| %.3g, |L| %.3g, |L body| %.3g, |dL| %.3g\n", d, n,
                    mass, c.x(), c.y(), c.z(), p.norm(), l.norm(), lBody.norm(), (lBody - l).norm());
      }
      r.highestHandOff = std::max(r.highestHandOff, c.y());
      r.debrisWithWorldGravity += b.getGravity() == w.world->getGravity();
    }
    body->clearFractureEvents();
  };
  auto checkFollow = [&] {
    for (int i = 0; i < body->particleCount(); ++i) {
      const int d = body->particleDebris(i);
      if (d < 0) continue;
      const Vec3 expected = toVec3(body->debris(d)->getWorldTransform() * toBt(offset[i]));
      r.worstFollowError = std::max(r.worstFollowError, (body->positions()[i] - expected).norm());
      const btVector3 o = body->groupTransform(body->particleGroupIds()[i]).getOrigin();
      r.worstFragmentOriginError = std::max(
          r.worstFragmentOriginError, double((o - body->debris(d)->getWorldTransform().getOrigin()).length()));
    }
  };

  int step = 0;
  for (; step < 240 && r.brokeAt < 0; ++step) {
    w.world->stepSimulation(kDt, 0);
    checkHandOffs();
    checkFollow();
    r.totalMassError = std::max(r.totalMassError, totalMassError(*body));
    std::vector<int> size(body->particleGroupCount(), 0);
    for (int g : body->particleGroupIds()) ++size[g];
    if (std::count_if(size.begin(), size.end(), [](int n) { return n >= kPiece; }) >= 2) r.brokeAt = step;
  }
  for (int i = 0; i < body->particleCount(); ++i) body->unpin(i);
  for (int k = 0; settle && k < 4 * 360; ++k, ++step) {  // 6 s at 240 Hz, one substep per call (see top)
    w.world->stepSimulation(kDt / 4, 0);
    checkHandOffs();
    checkFollow();
    r.totalMassError = std::max(r.totalMassError, totalMassError(*body));
    for (int i = 0; i < body->particleCount(); ++i)
      if (body->particleDebris(i) >= 0) {
        if (std::getenv("DEBRIS_DEBUG") && body->positions()[i].y() < -0.01)
          std::printf("  step %d: debris %d particle %d at y %.4f, v %.3f\n", step, body->particleDebris(i), i, body->positions()[i].y(),
                      double(body->debris(body->particleDebris(i))->getLinearVelocity().y()));
        r.lowestDebrisParticle = std::min(r.lowestDebrisParticle, body->positions()[i].y());
      }
    for (int d = 0; d < body->debrisCount(); ++d)
      r.fastestFall = std::max(r.fastestFall, -double(body->debris(d)->getLinearVelocity().y()));
  }
  r.debris = body->debrisCount();
  r.fragments = body->particleGroupCount();
  std::vector<const btRigidBody*> rigids;
  for (int d = 0; d < body->debrisCount(); ++d) {
    const btRigidBody& b = *body->debris(d);
    rigids.push_back(&b);
    r.highestAtEnd = std::max(r.highestAtEnd, double(b.getWorldTransform().getOrigin().y()));
    r.fastestDebrisAtEnd = std::max(r.fastestDebrisAtEnd, double(b.getLinearVelocity().length()));
    if (std::getenv("DEBRIS_DEBUG"))
      std::printf("  debris %d at the end: y %.4f, v %.3g, w %.3g, active %d\n", d, double(b.getWorldTransform().getOrigin().y()),
                  double(b.getLinearVelocity().length()), double(b.getAngularVelocity().length()), int(b.isActive()));
  }
  r.hash = sceneHash(*body, rigids);
  for (int d = 0; d < body->debrisCount(); ++d) {
    double low = 1e300;
    for (int i = 0; i < body->particleCount(); ++i)
      if (body->particleDebris(i) == d) low = std::min(low, body->positions()[i].y());
    if (low > 0.02) continue;  // lies on a piece, which may still roll
    ++r.debrisOnFloor;
    const double speed = body->debris(d)->getLinearVelocity().length();
    r.fastestOnFloor = std::max(r.fastestOnFloor, speed);
    r.restingOnFloor += speed < 0.05;
  }
  for (int i = 0; i < body->particleCount(); ++i)
    if (body->particleDebris(i) >= 0) r.lowestDebrisParticleAtEnd = std::min(r.lowestDebrisParticleAtEnd, body->positions()[i].y());

  r.objectsWithBody = w.world->getNumCollisionObjects() - objectsWithoutBody;
  body->removeFromWorld();
  r.objectsAfterRemove = w.world->getNumCollisionObjects() - objectsWithoutBody;
  for (int d = 0; d < body->debrisCount(); ++d) r.debrisStillInWorld += body->debris(d)->getBroadphaseHandle() != nullptr;
  body->addToWorld(w.world.get());
  r.objectsAfterReAdd = w.world->getNumCollisionObjects() - objectsWithoutBody;
  body.reset();  // deleted while in the world
  r.objectsAfterDelete = w.world->getNumCollisionObjects() - objectsWithoutBody;

  if (r.debris == 0) {
    std::printf("[debris %d] bar broke at step %d; no debris bodies, %d fragments; world objects of the body %d, after "
                "removeFromWorld %d\n", debrisMaxParticles, r.brokeAt, r.fragments, r.objectsWithBody, r.objectsAfterRemove);
    return r;
  }
  std::printf("[debris %d] bar broke at step %d; %d debris bodies (%d hand-off events), %d fragments; "
              "worst relative error at hand-off: mass %.2e, linear momentum %.2e, angular momentum %.2e; "
              "total mass %.2e; follow %.2e m, fragment origin %.2e m; debris centres at hand-off up to %.3f m, "
              "at the end up to %.3f m; lowest debris particle %.4f m, at the end %.4f m; fastest debris at 6 s %.2e m/s, %d on the floor, fastest of those %.2e m/s; "
              "world objects of the body %d, after removeFromWorld %d, re-added %d, deleted %d\n",
              debrisMaxParticles, r.brokeAt, r.debris, r.handOffs, r.fragments, r.worstMassError, r.worstMomentumError,
              r.worstAngularError, r.totalMassError, r.worstFollowError, r.worstFragmentOriginError, r.highestHandOff,
              r.highestAtEnd, r.lowestDebrisParticle, r.lowestDebrisParticleAtEnd, r.fastestDebrisAtEnd, r.debrisOnFloor, r.fastestOnFloor, r.objectsWithBody, r.objectsAfterRemove,
              r.objectsAfterReAdd, r.objectsAfterDelete);
  return r;
}

TEST(Debris, ChipsBecomeRigidBodiesThatConserveMassAndMomentumAndRestOnTheFloor) {
  const DebrisRun r = breakDumbbell(kPiece - 1);
  // The chips are the subject, not the bar's last strand (the run may release an unbroken bar).
  ASSERT_GT(r.debris, 0) << "no chip was handed off";
  EXPECT_EQ(r.handOffs, r.debris);  // each hand-off reported once
  EXPECT_EQ(r.debrisWithWorldGravity, r.debris);
  EXPECT_LT(r.worstMassError, 1e-6);
  EXPECT_LT(r.totalMassError, 1e-6);
  EXPECT_LT(r.worstMomentumError, 1e-5);
  // Float Bullet keeps a chip's inertia to 7 digits: 1.7e-5 measured for a slowly turning chip of the
  // mirror-symmetric mesh (a lost spin would be of order 1).
  EXPECT_LT(r.worstAngularError, 1e-4);
  // Reported where the rigid body is (float transforms: rounding of ~1e-7 of the coordinates).
  EXPECT_LT(r.worstFollowError, 1e-5);
  EXPECT_LT(r.worstFragmentOriginError, 1e-5);
  // Falls (the chips break off at the bar, ≥ 0.2 m up) and rests on the floor or a piece, not through
  // it. While landing a particle may be inside the plane by at most the distance the fastest debris
  // falls in one substep (Bullet's discrete collision sees the contact one substep late): 1.44 cm
  // measured with float Bullet for a 3-particle chip landing at 8.1 m/s with 240 Hz substeps (bound
  // 3.4 cm), 2.41 cm with double Bullet, whose chips break off differently. At 6 s no debris particle is below the plane by more than 1 mm, and most debris lies on
  // the floor, most of that at rest (slower than Bullet's default linear sleeping threshold, 0.05 m/s)
  // and none of it bouncing or jittering (0.5 m/s). Not all of it at rest: with no rolling friction
  // (the default) a rounded chip may keep rocking; after the goal-frame change of the shape-matching
  // step one chip on the floor still moved at 0.082 m/s with 4.4 rad/s at 6 s. Debris lying on a piece
  // is not asserted at rest: the pieces themselves still roll at 6 s (a 0.1 % change of one hand-off
  // velocity moved one such chip from 0.032 to 0.082 m/s).
  EXPECT_GT(r.highestHandOff, 0.2);
  EXPECT_LT(r.highestAtEnd, r.highestHandOff - 0.05);
  EXPECT_GT(r.fastestFall, 0.5);  // they did fall
  EXPECT_GT(r.lowestDebrisParticle, -r.fastestFall * double(kDt) / 4);
  EXPECT_GT(r.lowestDebrisParticleAtEnd, -1e-3);
  EXPECT_GE(2 * r.debrisOnFloor, r.debris);
  EXPECT_GT(2 * r.restingOnFloor, r.debrisOnFloor);
  EXPECT_LT(r.fastestOnFloor, 0.5);
  // Removed with the body, back with it, gone when it is deleted.
  EXPECT_GT(r.objectsWithBody, r.debris);  // proxies + debris
  EXPECT_EQ(r.objectsAfterRemove, 0);
  EXPECT_EQ(r.debrisStillInWorld, 0);
  EXPECT_EQ(r.objectsAfterReAdd, r.objectsWithBody);
  EXPECT_EQ(r.objectsAfterDelete, 0);
}

TEST(Debris, ThresholdZeroGivesNoDebris) {
  const DebrisRun r = breakDumbbell(0, false);
  EXPECT_GT(r.fragments, 2);  // chips exist, and stay fragments of the deformable body
  EXPECT_EQ(r.debris, 0);
  EXPECT_EQ(r.handOffs, 0);
}

TEST(Debris, ReplaysAreBitIdentical) {
  const DebrisRun a = breakDumbbell(kPiece - 1), b = breakDumbbell(kPiece - 1);
  ASSERT_GT(a.debris, 0);
  EXPECT_EQ(a.debris, b.debris);
  EXPECT_EQ(a.hash, b.hash);
}

// A threshold above the particle count hands the whole body off at creation: one rigid body, no proxies.
// Dropped from 0.5 m it falls freely under the world's gravity (v = g·t exactly as Bullet integrates)
// and rests on the plane on its hull margin.
TEST(Debris, WholeBodyAsDebrisFallsAndRestsOnThePlane) {
  TestWorld w;
  w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
  auto asset = boxAsset(0.3, 3);  // 64 particles, 27 kg
  BulletCouplingSettings coupling;
  coupling.debrisMaxParticles = int(asset->mesh.rest.size());
  auto body = makeBody(asset, btVector3(0, 0.5f, 0), BodySettings{}, coupling);
  ASSERT_EQ(body->debrisCount(), 1);
  EXPECT_EQ(body->proxyCount(), 0);
  EXPECT_EQ(body->debrisEvents().size(), 1u);
  body->addToWorld(w.world.get());
  EXPECT_EQ(w.world->getNumCollisionObjects(), 2);
  const btRigidBody& b = *body->debris(0);
  EXPECT_NEAR(1.0 / double(b.getInvMass()), 27.0, 27.0 * 1e-6);
  for (int k = 0; k < 12; ++k) w.world->stepSimulation(kDt, 0);  // 0.2 s: still in the air
  const double vy = double(b.getLinearVelocity().y()), expected = -9.81 * 12 * double(kDt);
  EXPECT_NEAR(vy, expected, 1e-5 * std::abs(expected));
  double speed = 0, lowest = 1e300, highest = -1e300;
  for (int k = 0; k < 180; ++k) w.world->stepSimulation(kDt, 0);  // 3 s more
  for (const Vec3& x : body->positions()) lowest = std::min(lowest, x.y()), highest = std::max(highest, x.y());
  for (const Vec3& v : body->body().velocities()) speed = std::max(speed, v.norm());
  std::printf("[debris whole body] vy at 0.2 s %.6f m/s (g·t %.6f); after 3.2 s particles from %.5f to %.5f m, fastest %.2e m/s, asleep %d\n",
              vy, expected, lowest, highest, speed, int(!b.isActive()));
  EXPECT_GT(lowest, coupling.margin - 1e-3);  // on the margin: not through the plane
  EXPECT_LT(lowest, coupling.margin + 1e-3);  // and resting on it
  EXPECT_NEAR(highest - lowest, 0.3, 1e-4);   // rigid: the box keeps its size
  EXPECT_TRUE(!b.isActive());  // Bullet's sleeping: its particles then report zero velocity
  EXPECT_LT(speed, 1e-3);
}

TEST(Debris, NegativeThresholdIsRejected) {
  BulletCouplingSettings coupling;
  coupling.debrisMaxParticles = -1;
  auto body = FractureBody::create(boxAsset(1.0, 2), BodySettings{}, coupling, btTransform::getIdentity());
  ASSERT_FALSE(body);
  EXPECT_NE(body.error().find("debrisMaxParticles"), std::string::npos) << body.error();
}

}  // namespace
}  // namespace cleave::bullet::test
