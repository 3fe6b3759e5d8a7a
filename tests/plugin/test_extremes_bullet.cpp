// Extremes matrix, Bullet cells: a ball hits a cleave body in a real Bullet world, over ball/body mass
// ratios 1e-3…1e3 and impact speeds 0…100 m/s, with and without fracture; and quarantine: a body whose
// state went non-finite is frozen while the world around it keeps stepping.
//
// Per cell, at every step: no NaN/inf in the body (positions, velocities), the ball and every proxy
// (transforms and velocities); kinetic energy of body + ball ≤ input energy + tolerance, with input =
// initial kinetic energy + work of gravity on both (m g · Δcentre, exact for uniform gravity; the
// ground is static and does no work). Tolerance: kEnergyTolerance × input scale + floor. At the end:
// mass exact (Σ particle masses = asset total; proxies' masses add up to it), particle groups dense and
// equal to the plugin's fragment count, proxies cover every fragment, every fragment surface closed.
//
// Every cell runs with the proxy coupling (particleContacts off) and, prefixed "particles_", with the
// default coupling, the contacts at the particles (BulletCouplingSettings::particleContacts).
//
// Scenes: "space" — no gravity, the body floats, the ball comes from the side at the given speed;
// "ground" — gravity 9.81, the body rests on a static box, the ball falls on it from just above with
// the given downward speed. The body is the 1 m box of 4×4×4 particles (1000 kg); the ball's radius is
// 0.2 m whatever its mass (so mass ratios 1e3 are a 1e6 kg, 0.2 m ball).
//
// Documented limits (docs/limits.md; listed cells are skipped with GTEST_SKIP and the reason):
//   ground_ratio_1000_speed_10 (L6): a 1e6 kg ball at 10 m/s on a 1e3 kg body resting on static ground
//     gains 2.5 % kinetic energy in its second step; bound 2 %. With the world's default 10 solver
//     iterations Bullet's sequential impulses do not carry the ball's momentum through the 1e3 kg proxy
//     to the ground: the ball speeds up (10.11 -> 10.24 m/s) while penetration recovery lifts it back (it
//     moves 0.027 m). The other ratio-1e3 cells (speeds 0, 1, 100 m/s, in space and on the ground) hold,
//     and so does this one with 50 solver iterations (ground_ratio_1000_speed_10_solver_50; 20 are too
//     few).
#include <gtest/gtest.h>

#include "param_name.h"

#include <cfenv>
#include <cmath>
#include <limits>
#include <cstdio>
#include <cstdlib>
#include <ostream>
#include <string>
#include <vector>

#include "body/body_internals.h"  // quarantine test: writes into the core state
#include "cleave/surface_mesh.h"
#include "cleave/tet_mesh.h"
#include "plugin_test_world.h"

namespace cleave::bullet::test {
namespace {

constexpr btScalar kDt = btScalar(1.0 / 60.0);
// Bullet works in float; its restitution-0 contacts dissipate, penetration recovery can add a little.
constexpr double kEnergyTolerance = 0.02;

struct BulletCell {
  std::string name;
  bool ground = false;
  double massRatio = 1;  // ball mass / body mass
  double speed = 0;      // m/s
  bool fracture = false;
  bool particles = false;  // BulletCouplingSettings::particleContacts: the ball and the ground meet the particles
  int steps = 90;
  int solverIterations = 10;    // the world's (Bullet's default: 10)
  const char* limit = nullptr;  // non-null: a documented limit (docs/limits.md), skipped with this reason
};

bool finiteBt(const btVector3& v) { return finiteBits(double(v.x())) && finiteBits(double(v.y())) && finiteBits(double(v.z())); }

bool finiteRigid(const btRigidBody& b) {
  const btTransform& t = b.getWorldTransform();
  return finiteBt(t.getOrigin()) && finiteBt(t.getBasis()[0]) && finiteBt(t.getBasis()[1]) &&
         finiteBt(t.getBasis()[2]) && finiteBt(b.getLinearVelocity()) && finiteBt(b.getAngularVelocity());
}

void checkSurfaceClosed(const Body& b) {
  const BodySurface& s = b.surface();
  std::vector<std::vector<Tri>> perFragment(s.fragmentCount);
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    const int f = s.triangleFragment[t];
    ASSERT_TRUE(f >= 0 && f < s.fragmentCount);
    perFragment[f].push_back(s.triangles[t]);
  }
  for (const Vec3& x : s.positions) ASSERT_TRUE(isFinite(x));
  for (int f = 0; f < s.fragmentCount; ++f) EXPECT_TRUE(isClosedManifold(perFragment[f])) << "fragment " << f;
}

void runBulletCell(const BulletCell& cell) {
  const btVector3 gravity = cell.ground ? btVector3(0, -9.81f, 0) : btVector3(0, 0, 0);
  TestWorld w(false, gravity);
  w.world->getSolverInfo().m_numIterations = cell.solverIterations;
  if (cell.ground) w.addRigid(w.own(std::make_unique<btBoxShape>(btVector3(5, 0.5f, 5))), 0, btVector3(0, -0.5f, 0));

  BodySettings settings;
  if (cell.fracture) {
    settings.fracture.enabled = true;
    settings.fracture.surfaces = false;  // crack geometry is exercised by the core cells; this is coupling
    settings.fracture.toughness = 0.01;
    settings.fracture.deformationLimit = 0.05;
  }
  BulletCouplingSettings coupling;
  coupling.particleContacts = cell.particles;
  coupling.regionSize = 0.5;
  coupling.minRegionParticles = 4;
  const btVector3 bodyAt = cell.ground ? btVector3(0, 0.5f + float(coupling.margin), 0) : btVector3(0, 0, 0);
  auto body = makeBody(boxAsset(1.0, 3), bodyAt, settings, coupling);
  body->addToWorld(w.world.get());

  const double bodyMass = body->body().totalMass();
  const double ballMass = cell.massRatio * bodyMass;
  const btScalar radius = 0.2f;
  const btVector3 ballAt = cell.ground ? btVector3(0.1f, 1.0f + radius + 0.05f + float(coupling.margin), 0.05f)
                                       : btVector3(-0.5f - radius - 0.05f, 0.1f, 0.05f);
  const btVector3 ballDir = cell.ground ? btVector3(0, -1, 0) : btVector3(1, 0, 0);
  btRigidBody* ball = w.addBall(radius, btScalar(ballMass), ballAt);
  ball->setLinearVelocity(ballDir * btScalar(cell.speed));
  ball->setActivationState(DISABLE_DEACTIVATION);

  const Vec3 g = toVec3(gravity);
  const Vec3 bodyCom0 = body->body().centreOfMass();
  const Vec3 ball0 = toVec3(ball->getWorldTransform().getOrigin());
  const double ke0 = body->body().kineticEnergy() + rigidKineticEnergy(*ball);
  // Floor: Bullet's float rounding of a resting 1e3..1e6 kg contact (≈ 1e-3 m/s jitter).
  const double floor = 0.5 * (bodyMass + ballMass) * 1e-6 + 1e-3;
  double ratioMax = 0;  // max over steps of KE / input energy
  for (int k = 0; k < cell.steps; ++k) {
    w.world->stepSimulation(kDt, 0);
    const std::string at = cell.name + " step " + std::to_string(k);
    for (int i = 0; i < body->particleCount(); ++i) {
      ASSERT_TRUE(isFinite(body->body().positions()[i])) << at << ": position " << i;
      ASSERT_TRUE(isFinite(body->body().velocities()[i])) << at << ": velocity " << i;
    }
    ASSERT_TRUE(finiteRigid(*ball)) << at << ": ball";
    for (int p = 0; p < body->proxyCount(); ++p) ASSERT_TRUE(finiteRigid(*body->proxy(p))) << at << ": proxy " << p;
    ASSERT_FALSE(body->body().isFrozen()) << at;
    const double work = bodyMass * g.dot(body->body().centreOfMass() - bodyCom0) +
                        ballMass * g.dot(toVec3(ball->getWorldTransform().getOrigin()) - ball0);
    const double ke = body->body().kineticEnergy() + rigidKineticEnergy(*ball);
    if (ke0 + work > floor) ratioMax = std::max(ratioMax, ke / (ke0 + work));
    ASSERT_LE(ke, ke0 + work + kEnergyTolerance * (ke0 + std::abs(work)) + floor)
        << at << ": KE " << ke << " J, initial " << ke0 << " J, gravity work " << work << " J";
    body->clearFractureEvents();
  }

  double sum = 0;
  for (double m : body->body().masses()) sum += m;
  EXPECT_NEAR(sum, bodyMass, 1e-12 * bodyMass);
  int groups = 0;
  const std::vector<int> id = body->body().particleGroupIds(&groups);
  EXPECT_EQ(groups, body->particleGroupCount());
  std::vector<int> seen(groups, 0);
  for (int gId : id) {
    ASSERT_TRUE(gId >= 0 && gId < groups);
    ++seen[gId];
  }
  for (int f = 0; f < groups; ++f) EXPECT_GT(seen[f], 0) << "empty fragment " << f;
  std::vector<int> proxiesOf(groups, 0);
  double proxyMass = 0;
  for (int p = 0; p < body->proxyCount(); ++p) {
    const int f = body->proxyFragment(p);
    ASSERT_TRUE(f >= 0 && f < groups);
    ++proxiesOf[f];
    proxyMass += 1.0 / double(body->proxy(p)->getInvMass());
  }
  for (int f = 0; f < groups; ++f) EXPECT_GT(proxiesOf[f], 0) << "fragment " << f << " has no proxy";
  EXPECT_NEAR(proxyMass, bodyMass, 1e-5 * bodyMass) << "proxy masses (float) vs body mass";
  checkSurfaceClosed(body->body());
  std::printf("[bullet cell] %-38s fragments %3d proxies %3d max KE/input %.4f\n", cell.name.c_str(), groups,
              body->proxyCount(), ratioMax);
}

void PrintTo(const BulletCell& c, std::ostream* os) { *os << c.name; }

class BulletExtremes : public ::testing::TestWithParam<BulletCell> {};

TEST_P(BulletExtremes, Holds) {
  const BulletCell& cell = GetParam();
  if (cell.limit && !std::getenv("CLEAVE_RUN_LIMITS")) GTEST_SKIP() << "documented limit (docs/limits.md): " << cell.limit;
  runBulletCell(cell);
}

std::vector<BulletCell> impactCells() {
  std::vector<BulletCell> cells;
  for (bool ground : {false, true})
    for (double ratio : {1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3})
      for (double speed : {0.0, 1.0, 10.0, 100.0}) {
        BulletCell c{.name = std::string(ground ? "ground" : "space") + "_ratio_" + cleave::test::paramLabel(ratio) + "_speed_" + cleave::test::paramLabel(speed),
                     .ground = ground, .massRatio = ratio, .speed = speed};
        if (ground && ratio == 1e3 && speed == 10.0)
          c.limit = "L6: with 10 solver iterations, 2.5 % energy gained at mass ratio 1e3 on the ground";
        cells.push_back(c);
      }
  // L6's cell with enough solver iterations for that mass ratio.
  cells.push_back(BulletCell{.name = "ground_ratio_1000_speed_10_solver_50", .ground = true, .massRatio = 1e3, .speed = 10.0,
                             .solverIterations = 50});
  // Fracture on (with the proxy coupling an impact moves the body rigidly; at the particles it can break it).
  for (double ratio : {1e-1, 1.0, 1e2})
    for (double speed : {10.0, 100.0}) {
      BulletCell c{.name = std::string("fracture_fragment_ratio_") + cleave::test::paramLabel(ratio) + "_speed_" +
                           cleave::test::paramLabel(speed),
                   .massRatio = ratio, .speed = speed, .fracture = true};
      cells.push_back(c);
    }
  return cells;
}

// The same cells with the contacts at the particles, the default coupling (issue 23, acceptance 8). L6 holds
// there: the ball's momentum reaches the ground through the particles' contacts, not through Bullet's solve
// of a 1e3 kg proxy.
std::vector<BulletCell> particleCells() {
  std::vector<BulletCell> cells;
  for (BulletCell c : impactCells()) {
    c.name = "particles_" + c.name;
    c.particles = true;
    c.limit = nullptr;
    cells.push_back(c);
  }
  return cells;
}

std::string cellName(const ::testing::TestParamInfo<BulletCell>& info) { return info.param.name; }

INSTANTIATE_TEST_SUITE_P(Impact, BulletExtremes, ::testing::ValuesIn(impactCells()), cellName);
INSTANTIATE_TEST_SUITE_P(Particles, BulletExtremes, ::testing::ValuesIn(particleCells()), cellName);

// docs/testing.md: "205 cells tried, 204 hold, 1 is a documented limit" — 69 + 63 of them here (the other
// 73 in tests/core/body/test_extremes.cpp), of which exactly one, L6 with proxies, is a documented limit.
TEST(BulletExtremesMatrix, CellCountsAreTheDocumentedOnes) {
  std::size_t limits = 0;
  auto cells = impactCells();
  const auto particles = particleCells();
  cells.insert(cells.end(), particles.begin(), particles.end());
  for (const BulletCell& c : cells) limits += c.limit != nullptr;
  EXPECT_EQ(cells.size(), 126u);  // 63 with the proxy coupling, 63 at the particles
  EXPECT_EQ(limits, 1u);
}

// Quarantine in a world: the core body's state is poisoned (an infinite force written straight into it,
// as a bug or memory corruption would), the body freezes, and Bullet keeps stepping: the plugin raises
// the freeze event in exactly one frame, stops stepping the body, and turns its proxies into static
// objects with zero velocity at finite transforms; the other rigid bodies stay finite and keep falling,
// and a ball dropped onto the frozen body lands on it and stays finite (no NaN reaches it by contact).
TEST(BulletQuarantine, FrozenBodyLeavesTheWorldStepping) {
  TestWorld w(false, btVector3(0, -9.81f, 0));
  auto body = makeBody(boxAsset(1.0, 3), btVector3(0, 5, 0));
  body->addToWorld(w.world.get());
  btRigidBody* other = w.addBall(0.2f, 1.0f, btVector3(5, 10, 0));
  for (int k = 0; k < 5; ++k) {
    w.world->stepSimulation(kDt, 0);
    EXPECT_FALSE(body->frozeThisFrame());
    body->clearFractureEvents();
  }
  EXPECT_FALSE(body->isFrozen());
  const int objects = w.world->getNumCollisionObjects();

  struct TrapsOff {  // quarantine is for hosts without traps, where NaN spreads silently
    int saved = fegetexcept();
    TrapsOff() { fedisableexcept(FE_ALL_EXCEPT); }
    ~TrapsOff() {
      feclearexcept(FE_ALL_EXCEPT);
      feenableexcept(saved);
    }
  } off;
  // FractureBody exposes its body read-only; the test reaches past that on purpose.
  Body& core = const_cast<Body&>(body->body());
  BodyInternals::state(core).force[0] = Vec3(0, std::numeric_limits<double>::infinity(), 0);
  const btScalar y0 = other->getWorldTransform().getOrigin().y();
  int eventFrames = 0, eventFrame = -1;
  std::int64_t stepsAtFreeze = -1;
  btRigidBody* dropped = nullptr;
  for (int k = 0; k < 90; ++k) {
    w.world->stepSimulation(kDt, 0);
    if (body->frozeThisFrame()) {
      ++eventFrames;
      eventFrame = k;
      stepsAtFreeze = body->body().stepCount();
      EXPECT_TRUE(body->isFrozen());
      btVector3 lo, hi;
      body->aabb(lo, hi);  // a ball dropped onto the frozen body must land on its static proxy
      dropped = w.addBall(0.1f, 5.0f, btVector3(0.1f, hi.y() + 0.5f, 0.05f));
    }
    body->clearFractureEvents();
  }
  std::printf("[quarantine] freeze event in frame %d (frames with the event: %d), core steps %lld then %lld\n",
              eventFrame, eventFrames, (long long)stepsAtFreeze, (long long)body->body().stepCount());
  EXPECT_EQ(eventFrame, 0) << "the poisoned state is caught by the first step after it was written";
  EXPECT_EQ(eventFrames, 1);
  EXPECT_TRUE(body->isFrozen());
  EXPECT_TRUE(body->body().isFrozen());
  EXPECT_EQ(body->body().stepCount(), stepsAtFreeze) << "a frozen body is not stepped";
  ASSERT_TRUE(finiteRigid(*other));
  EXPECT_LT(other->getWorldTransform().getOrigin().y(), y0 - 0.5f) << "the world stopped stepping";
  for (const Vec3& x : body->body().positions()) EXPECT_TRUE(isFinite(x));
  for (const Vec3& v : body->body().velocities()) EXPECT_EQ(v, Vec3::Zero());
  // The proxies: still in the world, static, at rest, finite.
  EXPECT_EQ(w.world->getNumCollisionObjects(), objects + 1);  // + the dropped ball
  for (int p = 0; p < body->proxyCount(); ++p) {
    const btRigidBody& proxy = *body->proxy(p);
    EXPECT_TRUE(finiteRigid(proxy)) << "proxy " << p;
    EXPECT_TRUE(proxy.isStaticObject()) << "proxy " << p;
    EXPECT_EQ(proxy.getInvMass(), 0) << "proxy " << p;
    EXPECT_EQ(proxy.getLinearVelocity(), btVector3(0, 0, 0)) << "proxy " << p;
    EXPECT_EQ(proxy.getAngularVelocity(), btVector3(0, 0, 0)) << "proxy " << p;
    EXPECT_TRUE(proxy.isInWorld()) << "proxy " << p;
  }
  ASSERT_NE(dropped, nullptr);
  ASSERT_TRUE(finiteRigid(*dropped));
  btVector3 lo, hi;
  body->aabb(lo, hi);
  const double droppedY = double(dropped->getWorldTransform().getOrigin().y());
  std::printf("[quarantine] ball dropped on the frozen body rests at y %.4f (body top %.4f + radius 0.1)\n", droppedY,
              double(hi.y()));
  EXPECT_NEAR(droppedY, double(hi.y()) + 0.1, 0.05) << "the ball did not land on the frozen body";
}

}  // namespace
}  // namespace cleave::bullet::test
