// FractureBody on its own: regions, proxies' Bullet setup, settings, precision guard, debug draw,
// sleeping and waking, fracture rebuilding the proxies.
#include <cstdio>
#include <numeric>

#include <gtest/gtest.h>

#include "plugin_test_world.h"

namespace cleave::bullet::test {
namespace {

constexpr btScalar kDt = btScalar(1.0 / 60.0);

TEST(Precision, HeadersMatchTheLinkedBullet) {
  EXPECT_EQ(sizeof(btScalar), std::size_t(CLEAVE_BULLET_SCALAR_BYTES));
#ifdef BT_USE_DOUBLE_PRECISION
  EXPECT_EQ(sizeof(btScalar), sizeof(double));
#endif
}

TEST(Regions, PartitionTheParticlesDeterministically) {
  auto asset = boxAsset();
  std::vector<int> groups(asset->mesh.vertexCount(), 0);
  const ProxyRegions a = buildProxyRegions(*asset, groups, 1, 0.5, 8);
  const ProxyRegions b = buildProxyRegions(*asset, groups, 1, 0.5, 8);
  EXPECT_EQ(a.count(), 8);  // 1 m cube, 0.5 m cells
  EXPECT_EQ(a.regionOf, b.regionOf);
  EXPECT_EQ(a.hullPoints, b.hullPoints);
  std::vector<int> seen(asset->mesh.vertexCount(), 0);
  for (int p : a.particles) ++seen[p];
  EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int s) { return s == 1; }));
  EXPECT_NEAR(std::accumulate(a.mass.begin(), a.mass.end(), 0.0), asset->totalMass, 1e-9 * asset->totalMass);
  EXPECT_NEAR(a.groupMass[0], asset->totalMass, 1e-9 * asset->totalMass);
  for (int r = 0; r < a.count(); ++r) {
    EXPECT_GE(a.hullOffsets[r + 1] - a.hullOffsets[r], 4);
    EXPECT_NEAR(a.restFrame[r].determinant(), 1.0, 1e-12);
  }
  EXPECT_EQ(buildProxyRegions(*asset, groups, 1, 0, 8).count(), 1);
  // Two groups: regions never mix them, and are ordered by group.
  for (int i = 0; i < asset->mesh.vertexCount(); ++i) groups[i] = asset->mesh.rest[i].x() > 0.01 ? 1 : 0;
  const ProxyRegions c = buildProxyRegions(*asset, groups, 2, 0.5, 8);
  for (int i = 0; i < asset->mesh.vertexCount(); ++i) EXPECT_EQ(c.group[c.regionOf[i]], groups[i]);
  EXPECT_TRUE(std::is_sorted(c.group.begin(), c.group.end()));
  EXPECT_EQ(c.groupRegionOffsets.back(), c.count());
}

TEST(Proxies, HaveTheBodysMassNoGravityNoDamping) {
  TestWorld w;
  auto body = makeBody(boxAsset(), btVector3(1, 2, 3));
  body->addToWorld(w.world.get());
  ASSERT_EQ(body->proxyCount(), 1);
  ASSERT_EQ(body->particleGroupCount(), 1);
  const btRigidBody* p = body->proxy(0);
  EXPECT_NEAR(1 / double(p->getInvMass()), body->body().totalMass(), 1e-3);
  EXPECT_TRUE(p->getFlags() & BT_DISABLE_WORLD_GRAVITY);
  EXPECT_EQ(p->getGravity(), btVector3(0, 0, 0));
  EXPECT_EQ(p->getLinearDamping(), 0);
  EXPECT_EQ(p->getAngularDamping(), 0);
  EXPECT_EQ(p->getUserPointer(), body.get());
  EXPECT_EQ(body->proxyShape(0)->getNumChildShapes(), 8);
  EXPECT_GT(p->getCcdMotionThreshold(), 0);
  EXPECT_NEAR(double(p->getWorldTransform().getOrigin().y()), 2.0, 1e-5);
  const btTransform t = body->groupTransform(0);
  EXPECT_NEAR(double(t.getOrigin().x()), 1.0, 1e-5);
  EXPECT_NEAR(double(t.getBasis().getRow(0).x()), 1.0, 1e-5);
  btVector3 lo, hi;
  body->aabb(lo, hi);
  EXPECT_NEAR(double(hi.z() - lo.z()), 1.0, 1e-6);
  EXPECT_NEAR(double(body->totalMass()), 1000, 1e-3);
}

TEST(Settings, BadValuesAreRejectedWithTheirName) {
  BulletCouplingSettings s;
  s.margin = -1;
  auto made = FractureBody::create(boxAsset(), {}, s, btTransform::getIdentity());
  ASSERT_FALSE(made.ok());
  EXPECT_NE(made.error().find("margin"), std::string::npos);
  EXPECT_FALSE(FractureBody::create(nullptr, {}, {}, btTransform::getIdentity()).ok());
  BodySettings bad;
  bad.iterations = -3;
  EXPECT_FALSE(FractureBody::create(boxAsset(), bad, {}, btTransform::getIdentity()).ok());
}

struct CountingDrawer : btIDebugDraw {
  int lines = 0;
  void drawLine(const btVector3&, const btVector3&, const btVector3&) override { ++lines; }
  void drawContactPoint(const btVector3&, const btVector3&, btScalar, int, const btVector3&) override {}
  void reportErrorWarning(const char*) override {}
  void draw3dText(const btVector3&, const char*) override {}
  void setDebugMode(int) override {}
  int getDebugMode() const override { return DBG_DrawWireframe; }
};

TEST(DebugDraw, DrawsSurfaceEdgesAndClusterCentres) {
  TestWorld w;  // declared first: the body must leave (or be destroyed) before its world is deleted
  auto body = makeBody(boxAsset(), btVector3(0, 0, 0));
  CountingDrawer drawer;
  body->debugDraw(&drawer);
  const int faces = int(body->body().asset().mesh.boundaryFaces.size());
  EXPECT_EQ(drawer.lines, faces * 3 / 2 + 3 * body->body().clusters().count());
  w.world->setDebugDrawer(&drawer);
  body->addToWorld(w.world.get());
  drawer.lines = 0;
  w.world->debugDrawWorld();  // the world calls the action's debugDraw and draws the proxies itself
  EXPECT_GT(drawer.lines, faces * 3 / 2);
  w.world->setDebugDrawer(nullptr);
}

TEST(Sleeping, RestingBodySleepsAndAFallingBallWakesIt) {
  TestWorld w;
  w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
  auto body = makeBody(boxAsset(0.6, 4), btVector3(0, 0.32f, 0));
  body->addToWorld(w.world.get());
  int step = 0;
  for (; step < 600 && !body->isGroupSleeping(0); ++step) w.world->stepSimulation(kDt, 0);
  std::printf("[sleep] asleep after %.2f s\n", step * double(kDt));
  ASSERT_TRUE(body->isGroupSleeping(0));
  const std::int64_t steps = body->body().stepCount();
  for (int k = 0; k < 30; ++k) w.world->stepSimulation(kDt, 0);
  EXPECT_EQ(body->body().stepCount(), steps) << "a sleeping body is not stepped";
  EXPECT_EQ(maxParticleSpeed(*body), 0);
  btRigidBody* ball = w.addBall(0.1f, 50, btVector3(0.1f, 1.5f, 0));
  bool woke = false;
  for (int k = 0; k < 120; ++k) {
    w.world->stepSimulation(kDt, 0);
    woke = woke || !body->isGroupSleeping(0);
  }
  EXPECT_TRUE(woke);
  EXPECT_GT(double(ball->getWorldTransform().getOrigin().y()), 0.6);  // the ball rests on the body
  btVector3 lo, hi;
  body->aabb(lo, hi);
  EXPECT_GT(double(lo.y()), -0.005);
}

// With fracture on, a heavy fast ball breaks the body at the particles (the default coupling): fragments
// get their own proxies and fracture events arrive.
TEST(Fracture, SplitsRebuildProxiesPerFragment) {
  TestWorld w(false, btVector3(0, 0, 0));
  BodySettings settings;
  settings.fracture.enabled = true;
  settings.fracture.toughness = 0.05;
  settings.fracture.deformationLimit = 0.2;
  settings.iterations = 4;
  settings.fracture.surfaces = false;  // crack surfaces cost most of the step and are not under test here
  auto body = makeBody(boxAsset(1.0, 6), btVector3(0, 0, 0), settings);
  body->addToWorld(w.world.get());
  btRigidBody* ball = w.addBall(0.15f, 20000, btVector3(-1.5f, 0.05f, 0.02f));
  ball->setLinearVelocity(btVector3(30, 0, 0));
  const int before = w.world->getNumCollisionObjects();
  const int proxiesBefore = body->proxyCount();
  for (int step = 0, after = 0; step < 60 && after < 10; ++step) {
    w.world->stepSimulation(kDt, 0);
    if (body->proxyRebuildCount() > 0) ++after;  // a few substeps with the rebuilt proxies, then stop
  }
  std::printf("[fracture] fragments %d, proxies %d (before %d), rebuilds %lld, events %zu\n", body->particleGroupCount(),
              body->proxyCount(), proxiesBefore, (long long)body->proxyRebuildCount(), body->fractureEvents().size());
  // The scene is set up to break (heavy fast ball, low toughness): a body that did
  // not split is a failure of the coupling or the fracture, not a reason to skip.
  ASSERT_GE(body->particleGroupCount(), 2) << "the ball did not break the body";
  EXPECT_GE(body->proxyCount(), body->particleGroupCount());
  EXPECT_EQ(body->proxyFragment(body->proxyCount() - 1), body->particleGroupCount() - 1);
  EXPECT_EQ(w.world->getNumCollisionObjects(), before - proxiesBefore + body->proxyCount());
  EXPECT_GT(body->proxyRebuildCount(), 0);
  EXPECT_FALSE(body->fractureEvents().empty());
  for (int i = 0; i < body->particleCount(); ++i) ASSERT_TRUE(isFinite(body->positions()[i]));
  body->clearFractureEvents();
  EXPECT_TRUE(body->fractureEvents().empty());
}

}  // namespace
}  // namespace cleave::bullet::test
