// Bodies thrown onto the Bullet ground with particle contacts (BulletCouplingSettings::particleContacts) and
// linear goals (BodySettings::linearGoals): the squash where they land bulges sideways, so a brittle body
// breaks in tension on a hard impact and not on a soft one (issue 23, acceptance 1: the paper's Fig. 8).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <array>
#include <utility>

#include <Eigen/SVD>
#include <gtest/gtest.h>

#include "cleave/presets.h"
#include "cleave/tetrahedralize.h"
#include "bunny_asset.h"
#include "plugin_test_world.h"

namespace cleave::bullet::test {
namespace {

constexpr btScalar kDt = btScalar(1.0 / 60.0);

struct Case {
  const char* name;
  std::shared_ptr<const BodyAsset> (*asset)();
};

double lowestY(const FractureBody& body) {
  double y = 1e300;
  for (const Vec3& x : body.positions()) y = std::min(y, x.y());
  return y;
}

// Largest σ₁ − 1 and 1 − σ₃ over the clusters, σ the singular values of F = Apq·Aqq⁻¹ (Jones et al. 2016).
void clusterStrains(const FractureBody& fb, double& tension, double& squash) {
  const Body& body = fb.body();
  const Clusters& cl = body.clusters();
  const auto& rest = body.asset().mesh.rest;
  const auto& mass = body.asset().mass;
  const auto& x = body.positions();
  for (int c = 0; c < cl.count(); ++c) {
    const int k0 = cl.memberOffsets[c], k1 = cl.memberOffsets[c + 1];
    if (k1 - k0 < 4) continue;
    double m = 0;
    Vec3 cx = Vec3::Zero(), c0 = Vec3::Zero();
    for (int k = k0; k < k1; ++k) {
      const int i = cl.members[k];
      const double wm = cl.weights[k] * mass[i];
      m += wm, cx += wm * x[i], c0 += wm * rest[i];
    }
    cx /= m, c0 /= m;
    Mat3 apq = Mat3::Zero(), aqq = Mat3::Zero();
    for (int k = k0; k < k1; ++k) {
      const int i = cl.members[k];
      const double wm = cl.weights[k] * mass[i];
      apq += wm * (x[i] - cx) * (rest[i] - c0).transpose();
      aqq += wm * (rest[i] - c0) * (rest[i] - c0).transpose();
    }
    if (!(std::abs(aqq.determinant()) > 1e-9 * std::pow(aqq.norm(), 3))) continue;  // flat (split) clusters
    const Vec3 s = Eigen::JacobiSVD<Mat3>(apq * aqq.inverse()).singularValues();
    tension = std::max(tension, s[0] - 1);
    squash = std::max(squash, 1 - s[2]);
  }
}

struct Throw {
  double speed = 8;       // m/s, straight down
  int frames = 3;         // 60 Hz frames of two substeps
  double linearGoals = 0;  // BodySettings::linearGoals
  bool fracture = true;
  double toughness = 0.05;
  double deformationLimit = 0.3;
  int crackSpread = 0;  // FractureSettings::crackSpread
};

struct Landing {
  int firstContactSubstep = -1;
  int firstEventSubstep = -1;
  int events = 0;
  int clustersSplit = 0;  // over the run's events
  int clusters0 = 0;      // clusters at the start
  int fragments = 1;               // particle groups at the end
  int fragmentsAfter3Frames = 1;   // particle groups 6 substeps after the first contact
  double tension = 0, squash = 0;  // largest σ₁ − 1 and 1 − σ₃ of any cluster over the run
  double deepest = 0;              // m: the lowest particle over the run
  double seconds = 0;              // wall time of the run's steps
  double energyRise = -1;          // largest (KE + PE) after a substep from the first contact on / before it, − 1
};

// Kinetic plus gravitational energy of the particles (J; ground at y = 0).
double energy(const FractureBody& fb) {
  const Body& body = fb.body();
  double pe = 0;
  for (int i = 0; i < body.particleCount(); ++i) pe += body.asset().mass[i] * 9.81 * fb.positions()[i].y();
  return body.kineticEnergy() + pe;
}

BodySettings bodySettings(const Throw& t) {
  BodySettings settings = presetSettings(Preset::Balanced).body;
  settings.iterations = 10;
  settings.substeps = 1;
  settings.linearGoals = t.linearGoals;
  settings.fracture.enabled = t.fracture;
  settings.fracture.toughness = t.toughness;
  settings.fracture.deformationLimit = t.deformationLimit;
  settings.fracture.crackSpread = t.crackSpread;
  return settings;
}

BulletCouplingSettings contactCoupling() {
  BulletCouplingSettings coupling;
  coupling.particleContacts = true;
  coupling.friction = 0.6;
  coupling.sleeping = false;
  return coupling;
}

// The scene of ParticleContacts' paper-sphere drop (docs/coupling.md): thrown at the ground from 2 cm above it,
// balanced preset at 10 passes, toughness 0.05, deformation limit 0.3, friction 0.6 × 0.8.
Landing land(std::shared_ptr<const BodyAsset> asset, const Throw& t) {
  TestWorld w;
  btRigidBody* ground = w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
  ground->setFriction(0.8f);
  const BodySettings settings = bodySettings(t);
  const BulletCouplingSettings coupling = contactCoupling();
  auto probe = makeBody(asset, btVector3(0, 0, 0));
  auto body = makeBody(asset, btVector3(0, btScalar(0.02 - lowestY(*probe)), 0), settings, coupling);
  body->addToWorld(w.world.get());
  EXPECT_TRUE(body->setVelocity(btVector3(0, btScalar(-t.speed), 0)));
  Landing r;
  r.clusters0 = body->body().clusters().count();
  const auto start = std::chrono::steady_clock::now();
  double e0 = 0;
  for (int substep = 0; substep < 2 * t.frames; ++substep) {
    const double before = energy(*body);
    w.world->stepSimulation(kDt / 2, 0);
    if (r.firstContactSubstep < 0) {
      for (const Vec3& j : body->body().contactImpulses())
        if (!j.isZero()) r.firstContactSubstep = substep;
      if (r.firstContactSubstep >= 0) e0 = before;
    }
    if (r.firstContactSubstep >= 0) r.energyRise = std::max(r.energyRise, energy(*body) / e0 - 1);
    clusterStrains(*body, r.tension, r.squash);
    r.deepest = std::min(r.deepest, lowestY(*body));
    if (r.firstEventSubstep < 0 && !body->fractureEvents().empty()) r.firstEventSubstep = substep;
    if (r.firstContactSubstep >= 0 && substep == r.firstContactSubstep + 5) r.fragmentsAfter3Frames = body->particleGroupCount();
    r.events += int(body->fractureEvents().size());
    for (const auto& ev : body->fractureEvents()) r.clustersSplit += ev.clustersSplit;
    body->clearFractureEvents();
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.fragments = body->particleGroupCount();
  return r;
}

const Case kBodies[] = {
    {"paper sphere, 5 rings", [] { return sphereAsset(); }},
    {"sphere, 4 rings", [] { return sphereAsset(4); }},
    {"box 0.6 m, 2 rings", [] { return boxAsset(0.6, 6, 2); }},
    {"bunny, 2 rings", bunnyAsset},
};

// The impact's settings (docs/coupling.md): goals three quarters linear, cracks one overlap further.
Throw brittle(double speed) {
  Throw t;
  t.speed = speed;
  t.linearGoals = 0.75;
  t.crackSpread = 1;
  return t;
}

// The paper's Fig. 8: a sphere of 1,398 particles in 5-ring clusters thrown at the ground at 8 m/s breaks
// into at least 3 fragments within 3 frames of its first contact; at 2 m/s it does not crack. Each part is
// needed: with rigid goals (linearGoals 0) the squash holds no tension and nothing cracks, and with the crack
// stopping at the broken cluster's overlaps (crackSpread 0) it cracks but stays in fewer pieces. No landing
// gains energy (kinetic + gravitational, after any substep from the first contact on, over 3 and 30 frames).
TEST(ImpactBreak, PaperSphereShattersAtEightMetresASecondNotAtTwo) {
  const auto sphere = sphereAsset();
  ASSERT_NEAR(sphere->mesh.vertexCount(), 1400, 100);
  const Landing hard = land(sphere, brittle(8));
  const Landing soft = land(sphere, brittle(2));
  Throw rigid = brittle(8), local = brittle(8);
  rigid.linearGoals = 0;
  local.crackSpread = 0;
  const Landing rigidGoals = land(sphere, rigid);
  const Landing stopped = land(sphere, local);
  Throw longer = brittle(8);
  longer.frames = 30;
  const Landing pieces = land(sphere, longer);
  std::printf("[paper sphere 8 m/s, 30 frames] events %d, fragments %d, energy rise %.2e\n", pieces.events,
              pieces.fragments, pieces.energyRise);
  for (const auto& [name, r] : {std::pair{"8 m/s", hard}, std::pair{"2 m/s", soft},
                                std::pair{"8 m/s, rigid goals", rigidGoals}, std::pair{"8 m/s, crackSpread 0", stopped}})
    std::printf("[paper sphere %s] first contact substep %d, first crack %d, events %d, fragments after 3 frames %d, "
                "deepest %.2e m, energy rise %.2e\n",
                name, r.firstContactSubstep, r.firstEventSubstep, r.events, r.fragmentsAfter3Frames, r.deepest,
                r.energyRise);
  ASSERT_GE(hard.firstContactSubstep, 0);
  EXPECT_GE(hard.firstEventSubstep, hard.firstContactSubstep);
  EXPECT_LE(hard.firstEventSubstep, hard.firstContactSubstep + 5);  // 3 frames of two substeps
  EXPECT_GE(hard.fragmentsAfter3Frames, 3);
  EXPECT_EQ(soft.events, 0);
  EXPECT_EQ(rigidGoals.events, 0);
  EXPECT_LT(stopped.fragmentsAfter3Frames, 3);
  for (const Landing& r : {hard, soft, rigidGoals, stopped, pieces}) {
    EXPECT_GE(r.deepest, -0.011);
    EXPECT_LE(r.energyRise, 0.005);  // the landing and the break gain no energy (KE + PE)
  }
}

// The same law on other bodies: the sphere in 4-ring clusters and the 0.6 m box (toughness 0.05) break into
// pieces within 3 frames at 8 m/s, the bunny (2-ring clusters, 0.48 m; its feet are squashed flat even at
// 2 m/s, so toughness 0.25 and deformation limit 0.6) cracks; none of them cracks at 2 m/s.
TEST(ImpactBreak, OtherBodiesBreakHardNotSoft) {
  for (const Case& c : {kBodies[1], kBodies[2], kBodies[3]}) {
    SCOPED_TRACE(c.name);
    const bool bunny = c.asset == kBodies[3].asset;
    Throw hard = brittle(8), soft = brittle(2);
    if (bunny) hard.toughness = soft.toughness = 0.25, hard.deformationLimit = soft.deformationLimit = 0.6;
    const Landing h = land(c.asset(), hard), s = land(c.asset(), soft);
    std::printf("[%s] 8 m/s: first contact substep %d, first crack %d, events %d, fragments after 3 frames %d, energy "
                "rise %.2e; 2 m/s: events %d, energy rise %.2e\n",
                c.name, h.firstContactSubstep, h.firstEventSubstep, h.events, h.fragmentsAfter3Frames, h.energyRise,
                s.events, s.energyRise);
    ASSERT_GE(h.firstContactSubstep, 0);
    EXPECT_GE(h.firstEventSubstep, h.firstContactSubstep);
    EXPECT_LE(h.firstEventSubstep, h.firstContactSubstep + 5);
    if (!bunny) EXPECT_GE(h.fragmentsAfter3Frames, 2);
    EXPECT_EQ(s.events, 0);
    EXPECT_GE(h.deepest, -0.011);
    EXPECT_GE(s.deepest, -0.011);
    EXPECT_LE(h.energyRise, 0.005);
    EXPECT_LE(s.energyRise, 0.005);
  }
}

// What the linear goals do to the landing (fracture off, 3 frames): the largest tension σ₁ − 1 of any cluster
// grows with the impact speed, and the linear goals raise it (rigid goals: shape matching has no Poisson
// effect, so the squash is compression; the bunny's thin feet tear with them too, so it is left out of that
// check). Printed: the figures of docs/coupling.md.
TEST(ImpactBreak, LinearGoalsTurnTheSquashIntoTension) {
  for (const Case& c : kBodies) {
    SCOPED_TRACE(c.name);
    double tension[2][3];
    for (int b = 0; b < 2; ++b)
      for (int k = 0; k < 3; ++k) {
        Throw t = brittle(std::array{8.0, 4.0, 2.0}[k]);
        t.fracture = false;
        t.linearGoals = b == 0 ? 0 : 0.75;
        const Landing r = land(c.asset(), t);
        tension[b][k] = r.tension;
        std::printf("[strain %s, linearGoals %.2f, %.0f m/s] sigma1 - 1 %.4f, 1 - sigma3 %.4f, steps %.3f s\n", c.name,
                    t.linearGoals, t.speed, r.tension, r.squash, r.seconds);
      }
    for (int b = 0; b < 2; ++b) {
      EXPECT_GT(tension[b][0], tension[b][1]);
      EXPECT_GT(tension[b][1], tension[b][2]);
    }
    if (c.asset == kBodies[3].asset) continue;  // the bunny's thin feet tear with rigid goals too
    for (int k = 0; k < 3; ++k) EXPECT_GT(tension[1][k], 2 * tension[0][k]);
  }
}

// Resting bodies do not crack with the impact's settings: the 0.6 m box, a 3-ring sphere of radius 0.3 m, the
// paper's sphere and the bunny (toughness 0.25) set down from 5 cm (1 m/s) rest after 2.5 s, uncracked, on the
// plane (60 Hz frames of two substeps, as the throws). The paper sphere's mirror-symmetric mesh lands on the one
// particle at its pole, and its bounce takes about 2.5 s to die out (22 mm/s at 2 s).
TEST(ImpactBreak, RestingBodiesDoNotCrack) {
  const Case bodies[] = {kBodies[2], {"sphere r 0.3 m, 3 rings", [] { return sphereAsset(3, 0.3, 0.1); }}, kBodies[0],
                         kBodies[3]};
  for (const Case& c : bodies) {
    SCOPED_TRACE(c.name);
    TestWorld w;
    w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
    Throw t = brittle(0);
    if (c.asset == kBodies[3].asset) t.toughness = 0.25, t.deformationLimit = 0.6;
    const BodySettings settings = bodySettings(t);
    const BulletCouplingSettings coupling = contactCoupling();
    auto probe = makeBody(c.asset(), btVector3(0, 0, 0));
    auto body = makeBody(c.asset(), btVector3(0, btScalar(0.05 - lowestY(*probe)), 0), settings, coupling);
    body->addToWorld(w.world.get());
    int events = 0;
    double deepest = 0;
    for (int frame = 0; frame < 150; ++frame) {
      w.world->stepSimulation(kDt, 2, kDt / 2);
      events += int(body->fractureEvents().size());
      body->clearFractureEvents();
      deepest = std::min(deepest, lowestY(*body));
    }
    std::printf("[rest %s] events %d, deepest %.2e m, max speed %.2e m/s\n", c.name, events, deepest,
                maxParticleSpeed(*body));
    EXPECT_EQ(events, 0);
    EXPECT_GE(deepest, -(coupling.margin + 1e-3));
    EXPECT_LT(maxParticleSpeed(*body), 5e-3);
  }
}

}  // namespace
}  // namespace cleave::bullet::test
