// BulletCouplingSettings::particleContacts against the real Bullet: bodies dropped onto static shapes rest on
// them (no particle below the surface by more than the margin + 1 mm, every particle slower than 5 mm/s after
// 2 s, sleeping off), the proxies leave those shapes to the particles, and with the squash counted
// (fracture.compressiveToughness) the paper's falling sphere (Fig. 8) cracks within 3 frames of hitting the
// ground at 8 m/s but not at 2 m/s.
#include <cstdio>

#include <gtest/gtest.h>

#include "cleave/presets.h"
#include "cleave/tetrahedralize.h"
#include "bunny_asset.h"
#include "plugin_test_world.h"

namespace cleave::bullet::test {
namespace {

constexpr btScalar kDt = btScalar(1.0 / 60.0);

BulletCouplingSettings particleCoupling() {
  BulletCouplingSettings c;
  c.particleContacts = true;
  c.sleeping = false;
  return c;
}

struct Case {
  const char* name;
  std::shared_ptr<const BodyAsset> (*asset)();
};
const Case kBodies[] = {
    {"box", [] { return boxAsset(0.6, 6, 2); }},
    {"sphere", [] { return sphereAsset(3, 0.3, 0.1); }},
    {"bunny", bunnyAsset},
};

double lowestY(const FractureBody& body) {
  double y = 1e300;
  for (const Vec3& x : body.positions()) y = std::min(y, x.y());
  return y;
}

// The grounds have their top at y = 0: a static plane, a static 3 × 1 × 3 m box turned about y, and a static
// 4 × 4 m triangle mesh (a 0.5 m grid, every other triangle wound the other way).
enum class Ground { Plane, Box, Mesh };

const char* groundName(Ground g) { return g == Ground::Plane ? "plane" : g == Ground::Box ? "box" : "mesh"; }

void addGround(TestWorld& w, Ground g) {
  if (g == Ground::Plane) {
    w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
  } else if (g == Ground::Mesh) {
    w.meshes.push_back(std::make_unique<btTriangleMesh>());
    btTriangleMesh& m = *w.meshes.back();
    for (int i = 0; i < 8; ++i)
      for (int k = 0; k < 8; ++k) {
        const btScalar x0 = btScalar(-2 + 0.5 * i), z0 = btScalar(-2 + 0.5 * k), e = 0.5f;
        const btVector3 a(x0, 0, z0), b(x0 + e, 0, z0), c(x0 + e, 0, z0 + e), d(x0, 0, z0 + e);
        m.addTriangle(a, c, b);
        m.addTriangle(a, c, d);  // the other winding
      }
    w.addRigid(w.own(std::make_unique<btBvhTriangleMeshShape>(&m, true)), 0, btVector3(0, 0, 0));
  } else {
    btRigidBody* b = w.addRigid(w.own(std::make_unique<btBoxShape>(btVector3(1.5f, 0.5f, 1.5f))), 0, btVector3(0, -0.5f, 0));
    btTransform t = b->getWorldTransform();
    t.setRotation(btQuaternion(btVector3(0, 1, 0), 0.3f));
    b->setWorldTransform(t);
  }
}

TEST(ParticleContacts, DroppedBodiesRestOnStaticShapes) {
  for (const Ground ground : {Ground::Plane, Ground::Box, Ground::Mesh})
    for (const Case& c : kBodies) {
      SCOPED_TRACE(std::string(c.name) + " on the " + groundName(ground));
      TestWorld w;
      addGround(w, ground);
      const BulletCouplingSettings coupling = particleCoupling();
      auto probe = makeBody(c.asset(), btVector3(0, 0, 0), BodySettings{}, coupling);
      auto body = makeBody(c.asset(), btVector3(0, btScalar(0.05 - lowestY(*probe)), 0), BodySettings{}, coupling);
      body->addToWorld(w.world.get());
      double deepest = 0;
      for (int frame = 0; frame < 120; ++frame) {
        w.world->stepSimulation(kDt, 1, kDt);
        deepest = std::min(deepest, lowestY(*body));
      }
      const double speed = maxParticleSpeed(*body);
      std::printf("[rest %s %s] deepest %.2e m, at rest %.2e m, max speed %.2e m/s, contacts %zu\n", c.name,
                  groundName(ground), deepest, lowestY(*body), speed,
                  body->particleContacts().size());
      EXPECT_GE(deepest, -(coupling.margin + 1e-3));
      EXPECT_LT(lowestY(*body), coupling.margin);  // resting on it, not floating
      EXPECT_LT(speed, 5e-3);
      for (int k = 0; k < body->proxyCount(); ++k)  // Bullet made no contact of the proxies with the ground
        for (int m = 0; m < w.dispatcher->getNumManifolds(); ++m) {
          const btPersistentManifold* pm = w.dispatcher->getManifoldByIndexInternal(m);
          if (pm->getBody0() == body->proxy(k) || pm->getBody1() == body->proxy(k)) EXPECT_EQ(pm->getNumContacts(), 0);
        }
    }
}

// With sleeping on, the same bodies come to rest on the plane and Bullet puts their proxies to sleep.
TEST(ParticleContacts, RestingBodiesSleepWithSleepingOn) {
  for (const Case& c : kBodies) {
    SCOPED_TRACE(c.name);
    TestWorld w;
    addGround(w, Ground::Plane);
    BulletCouplingSettings coupling = particleCoupling();
    coupling.sleeping = true;
    auto probe = makeBody(c.asset(), btVector3(0, 0, 0), BodySettings{}, coupling);
    auto body = makeBody(c.asset(), btVector3(0, btScalar(0.05 - lowestY(*probe)), 0), BodySettings{}, coupling);
    body->addToWorld(w.world.get());
    for (int frame = 0; frame < 240; ++frame) w.world->stepSimulation(kDt, 1, kDt);
    EXPECT_TRUE(body->isGroupSleeping(0));
    EXPECT_GE(lowestY(*body), -(coupling.margin + 1e-3));
  }
}

// A body thrown at 20, 50 and 100 m/s onto a 0.1 m static slab does not pass it: each particle's contact is
// found within what it can travel in the substep (up to 1.7 m here), so it is stopped on the top face.
TEST(ParticleContacts, FastBodiesDoNotPassAThinStaticSlab) {
  for (const double speed : {20.0, 50.0, 100.0}) {
    SCOPED_TRACE(speed);
    TestWorld w;
    w.addRigid(w.own(std::make_unique<btBoxShape>(btVector3(2, 0.05f, 2))), 0, btVector3(0, -0.05f, 0));
    const BulletCouplingSettings coupling = particleCoupling();
    auto body = makeBody(kBodies[0].asset(), btVector3(0, 1.5f, 0), BodySettings{}, coupling);
    body->addToWorld(w.world.get());
    ASSERT_TRUE(body->setVelocity(btVector3(0, btScalar(-speed), 0)));
    double deepest = 0;
    for (int frame = 0; frame < 60; ++frame) {
      w.world->stepSimulation(kDt, 1, kDt);
      deepest = std::min(deepest, lowestY(*body));
    }
    std::printf("[slab %.0f m/s] deepest %.2e m, frozen %d\n", speed, deepest, int(body->isFrozen()));
    EXPECT_FALSE(body->isFrozen());
    EXPECT_GE(deepest, -(coupling.margin + 1e-3));
  }
}

struct DropResult {
  int firstContactSubstep = -1;
  double bottomSpeed = 0;  // m/s: the fastest downward speed of a touching particle one substep later
  double topSpeed = 0;     // m/s: the downward speed of the highest particle then
  double deepest = 0;      // m: the lowest particle over the run
  int events = 0;          // fracture events over the run
  int fragments = 1;       // particle groups at the end
  int firstEventSubstep = -1;     // the first substep with a fracture event
  int fragmentsAfter3Frames = 1;  // particle groups 3 frames (6 substeps) after the first contact
};

// The paper's Fig. 8 and demos/scenes/sphere_drop.json: a sphere of radius 0.5 m (1.4k particles, 5-ring
// clusters, 10 passes a step: the balanced preset the figures of docs/coupling.md were measured with,
// toughness 0.05, deformation limit 0.3) thrown at the ground from 2 cm above it, 60 Hz frames of two substeps.
DropResult drop(std::shared_ptr<const BodyAsset> asset, double speed, int frames, double compressiveToughness = 0) {
  TestWorld w;
  btRigidBody* ground = w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
  ground->setFriction(0.8f);
  BodySettings settings = presetSettings(Preset::Balanced).body;
  settings.iterations = 10;  // the preset re-picked for issue 31 is 1 pass x 3 substeps
  settings.substeps = 1;
  settings.fracture.enabled = true;
  settings.fracture.toughness = 0.05;
  settings.fracture.deformationLimit = 0.3;
  settings.fracture.compressiveToughness = compressiveToughness;
  BulletCouplingSettings coupling;
  coupling.particleContacts = true;
  coupling.friction = 0.6;
  auto probe = makeBody(asset, btVector3(0, 0, 0));
  auto body = makeBody(asset, btVector3(0, btScalar(0.02 - lowestY(*probe)), 0), settings, coupling);
  body->addToWorld(w.world.get());
  EXPECT_TRUE(body->setVelocity(btVector3(0, btScalar(-speed), 0)));
  int top = 0;
  for (int i = 0; i < body->particleCount(); ++i)
    if (body->positions()[i].y() > body->positions()[top].y()) top = i;
  DropResult r;
  std::vector<std::uint8_t> touched(body->particleCount(), 0);
  for (int substep = 0; substep < 2 * frames; ++substep) {
    w.world->stepSimulation(kDt / 2, 0);  // one substep of 1/120 s
    const auto v = body->body().velocities();
    const auto j = body->body().contactImpulses();
    // One substep after the first contact, the particles that touched in it.
    if (r.firstContactSubstep >= 0 && substep == r.firstContactSubstep + 1) {
      for (int i = 0; i < body->particleCount(); ++i)
        if (touched[i]) r.bottomSpeed = std::max(r.bottomSpeed, -v[i].y());
      r.topSpeed = -v[top].y();
    }
    if (r.firstContactSubstep < 0)
      for (std::size_t k = 0; k < j.size(); ++k)
        if (!j[k].isZero()) {
          r.firstContactSubstep = substep;
          touched[body->particleContacts()[k].particle] = 1;
        }
    r.deepest = std::min(r.deepest, lowestY(*body));
    if (r.firstEventSubstep < 0 && !body->fractureEvents().empty()) r.firstEventSubstep = substep;
    if (r.firstContactSubstep >= 0 && substep == r.firstContactSubstep + 5) r.fragmentsAfter3Frames = body->particleGroupCount();
    r.events += int(body->fractureEvents().size());
    body->clearFractureEvents();
  }
  r.fragments = body->particleGroupCount();
  return r;
}

// Where the ball touches, its particles stop at once while the rest still falls (the body deforms); nothing
// passes the ground. It does not break: shape matching has no Poisson effect, so the squash is compression
// (σ₁ − 1 stays under 1 %, below the scene's toughness; docs/coupling.md has the figures). A 2-ring box and
// the bunny thrown down with the same settings deform too (the bunny breaks at 8 m/s, which is printed).
TEST(ParticleContacts, PaperSphereStopsWhereItTouches) {
  const Case bodies[] = {{"sphere", [] { return sphereAsset(); }}, kBodies[0], kBodies[2]};
  for (const Case& c : bodies)
    for (const double speed : {8.0, 2.0}) {
      SCOPED_TRACE(std::string(c.name) + " " + std::to_string(speed));
      const DropResult r = drop(c.asset(), speed, c.name == std::string("sphere") ? 30 : 10);
      std::printf("[drop %s %.0f m/s] first contact substep %d, touching particles' speed %.3f m/s, top %.3f m/s, "
                  "deepest %.2e m, events %d, fragments %d\n",
                  c.name, speed, r.firstContactSubstep, r.bottomSpeed, r.topSpeed, r.deepest, r.events, r.fragments);
      ASSERT_GE(r.firstContactSubstep, 0);
      EXPECT_LT(r.bottomSpeed, 0.5 * r.topSpeed);  // the body deforms: where it touches it is slower
      EXPECT_GE(r.deepest, -0.011);
      if (c.name == std::string("sphere")) {  // the round bottom stops, the top hardly feels it yet
        EXPECT_LT(r.bottomSpeed, 0.1 * speed);
        EXPECT_GT(r.topSpeed, 0.5 * speed);
      }
    }
}

// With fracture.compressiveToughness 0.15 (three times the scene's tensile toughness) the squash where a
// body lands counts: the paper's sphere (5 rings), the same sphere in 4-ring clusters and the 2-ring box crack
// within 3 frames of first contact at 8 m/s and not at all at 2 m/s; the bunny is printed (its 2-ring clusters
// at the contact are squashed past 0.15 even at 2 m/s). Nothing passes the ground, and the cracks do not
// cascade. Figures: docs/coupling.md.
TEST(ParticleContacts, SquashCountedCracksAtEightMetresASecondNotAtTwo) {
  const Case bodies[] = {{"sphere", [] { return sphereAsset(); }},
                         {"sphere 4 rings", [] { return sphereAsset(4); }},
                         kBodies[0],
                         kBodies[2]};
  for (const Case& c : bodies)
    for (const double speed : {8.0, 2.0}) {
      SCOPED_TRACE(std::string(c.name) + " " + std::to_string(speed));
      const DropResult r = drop(c.asset(), speed, 10, 0.15);
      std::printf("[squash %s %.0f m/s] first contact substep %d, first crack substep %d, events %d, fragments %d, "
                  "deepest %.2e m\n",
                  c.name, speed, r.firstContactSubstep, r.firstEventSubstep, r.events, r.fragments, r.deepest);
      ASSERT_GE(r.firstContactSubstep, 0);
      EXPECT_GE(r.deepest, -0.011);
      if (c.name == std::string("bunny")) continue;
      if (speed > 5) {
        EXPECT_GE(r.firstEventSubstep, r.firstContactSubstep);
        EXPECT_LE(r.firstEventSubstep, r.firstContactSubstep + 5);  // 3 frames of two substeps
        // The squash cracks; it does not cascade (flat children read as fully squashed made 125 fragments).
        EXPECT_LE(r.fragments, 3);
      } else {
        EXPECT_EQ(r.events, 0);
      }
    }
}

// Counting the squash does not break resting bodies: the box, the 3-ring sphere and the paper's sphere dropped
// from 5 cm onto the plane with fracture on (toughness 0.05, compressiveToughness 0.15) rest after 2 s with no
// fracture event and nothing below the plane. (The bunny is left out: at toughness 0.05 its ears crack in tension alone on such a drop.)
TEST(ParticleContacts, SquashCountedRestingBodiesDoNotCrack) {
  const Case bodies[] = {kBodies[0], kBodies[1], {"paper sphere", [] { return sphereAsset(); }}};
  for (const Case& c : bodies) {
    SCOPED_TRACE(c.name);
    TestWorld w;
    addGround(w, Ground::Plane);
    BodySettings settings;
    settings.fracture.enabled = true;
    settings.fracture.toughness = 0.05;
    settings.fracture.compressiveToughness = 0.15;
    settings.fracture.deformationLimit = 0.3;
    const BulletCouplingSettings coupling = particleCoupling();
    auto probe = makeBody(c.asset(), btVector3(0, 0, 0), settings, coupling);
    auto body = makeBody(c.asset(), btVector3(0, btScalar(0.05 - lowestY(*probe)), 0), settings, coupling);
    body->addToWorld(w.world.get());
    int events = 0;
    for (int frame = 0; frame < 120; ++frame) {
      w.world->stepSimulation(kDt, 1, kDt);
      events += int(body->fractureEvents().size());
      body->clearFractureEvents();
    }
    std::printf("[squash rest %s] events %d, max speed %.2e m/s\n", c.name, events, maxParticleSpeed(*body));
    EXPECT_EQ(events, 0);
    EXPECT_GE(lowestY(*body), -(coupling.margin + 1e-3));
    // The 5-ring sphere still wobbles at 6 mm/s after 2 s (nothing damps its elastic modes; see coupling.md).
    EXPECT_LT(maxParticleSpeed(*body), c.name == std::string("paper sphere") ? 2e-2 : 5e-3);
  }
}

}  // namespace
}  // namespace cleave::bullet::test
