// FractureBodyGroup: a world's FractureBodies stepped together (their core steps in one parallel pass)
// give the same world, bit for bit, as each body's own action, for 1, 2 and 4 threads, while one body
// is pulled apart and the others land on the floor and on each other. With particle contacts the bodies
// meet each other at the particles, and a push reaches a member of a group after its core step, where it
// reaches a body in its own action before (docs/coupling.md): then the group's world is the same for 1, 2
// and 4 threads, while fractures replace the proxies the other members push.
#include <algorithm>
#include <cstdint>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "cleave/bullet/fracture_body_group.h"
#include "cleave/thread_pool.h"
#include "plugin_test_world.h"
#include "pulled_dumbbell.h"

namespace cleave::bullet::test {
namespace {

struct GroupRun {
  std::uint64_t hash = 1469598103934665603ull;
  int proxies = 0, debris = 0, rebuilds = 0;
  double lowestFaller = 1e9;  // m: the lowest particle of the bodies beside the dumbbell
};

// The plugin tests' pulled dumbbell (it breaks) on a floor, and beside it seven bodies (boxes of 1 and 2
// rings, a sphere) stacked so they land on the floor and on each other; 60 substeps at 60 Hz (the
// dumbbell splits from step 28 on, five proxy rebuilds by step 60).
GroupRun run(TaskSystem* groupTasks, bool particleContacts = false) {
  TestWorld w;
  PulledDumbbell scene(0.025);
  scene.coupling.particleContacts = particleContacts;
  BulletCouplingSettings coupling;
  coupling.particleContacts = particleContacts;
  std::vector<std::unique_ptr<FractureBody>> bodies;
  bodies.push_back(scene.addTo(w));  // adds the floor too
  BodySettings s;
  s.fracture.enabled = true;
  const auto box1 = boxAsset(0.3, 3, 1), box2 = boxAsset(0.3, 3, 2), sphere = sphereAsset(1, 0.15, 0.06);
  for (int b = 0; b < 7; ++b) {
    const auto& asset = b % 3 == 0 ? box2 : b % 3 == 2 ? sphere : box1;
    bodies.push_back(makeBody(asset, btVector3(0.6f + 0.1f * float(b % 2), 0.3f + 0.4f * float(b), 0.05f * float(b % 3)), s, coupling));
    bodies.back()->addToWorld(w.world.get());
  }
  std::unique_ptr<FractureBodyGroup> group;
  if (groupTasks) {
    group = std::make_unique<FractureBodyGroup>(*groupTasks);
    for (auto& b : bodies) group->add(*b);
    group->addToWorld(w.world.get());
  }
  for (int k = 0; k < 60; ++k) w.world->stepSimulation(1.0f / 60, 1, 1.0f / 60);
  GroupRun r;
  for (const auto& b : bodies) {
    std::vector<const btRigidBody*> rigids;
    for (int i = 0; i < b->proxyCount(); ++i) rigids.push_back(b->proxy(i));
    for (int i = 0; i < b->debrisCount(); ++i) rigids.push_back(b->debris(i));
    const std::uint64_t h = sceneHash(*b, rigids);
    fnv(r.hash, &h, sizeof h);
    r.proxies += b->proxyCount();
    r.debris += b->debrisCount();
    r.rebuilds += static_cast<int>(b->proxyRebuildCount());
    if (b != bodies.front())
      for (const Vec3& x : b->positions()) r.lowestFaller = std::min(r.lowestFaller, x.y());
  }
  if (group) group->removeFromWorld();
  return r;
}

TEST(FractureBodyGroup, EqualsEachBodysOwnActionForOneTwoAndFourThreads) {
  const GroupRun alone = run(nullptr);
  EXPECT_GT(alone.rebuilds, 0);          // the dumbbell broke: the proxies' rebuilds must match too
  EXPECT_LT(alone.lowestFaller, 0.05);   // the others landed on the floor
  for (int threads : {1, 2, 4}) {
    ThreadPoolTaskSystem pool(threads);
    const GroupRun grouped = run(&pool);
    EXPECT_EQ(grouped.hash, alone.hash) << threads << " threads";
    EXPECT_EQ(grouped.proxies, alone.proxies);
    EXPECT_EQ(grouped.debris, alone.debris);
  }
}

TEST(FractureBodyGroup, WithParticleContactsIsTheSameForOneTwoAndFourThreads) {
  ThreadPoolTaskSystem one(1);
  const GroupRun reference = run(&one, true);
  EXPECT_GT(reference.rebuilds, 0);
  EXPECT_LT(reference.lowestFaller, 0.05);
  for (int threads : {2, 4})
    for (int repeat = 0; repeat < 2; ++repeat) {
      ThreadPoolTaskSystem pool(threads);
      const GroupRun grouped = run(&pool, true);
      EXPECT_EQ(grouped.hash, reference.hash) << threads << " threads";
      EXPECT_EQ(grouped.proxies, reference.proxies);
      EXPECT_EQ(grouped.debris, reference.debris);
    }
}

TEST(FractureBodyGroup, MembersLeaveAndJoinCleanly) {
  TestWorld w;
  auto a = makeBody(boxAsset(0.4, 3), btVector3(0, 1, 0));
  auto b = makeBody(boxAsset(0.4, 3), btVector3(0, 2, 0));
  a->addToWorld(w.world.get());
  b->addToWorld(w.world.get());
  {
    FractureBodyGroup g1, g2;
    g1.add(*a);
    g1.add(*b);
    g1.add(*a);  // twice: once
    EXPECT_EQ(g1.size(), 2);
    g2.add(*b);  // moves to g2
    EXPECT_EQ(g1.size(), 1);
    EXPECT_EQ(b->group(), &g2);
    g1.addToWorld(w.world.get());
    g2.addToWorld(w.world.get());
    for (int k = 0; k < 5; ++k) w.world->stepSimulation(1.0f / 60, 1, 1.0f / 60);
    EXPECT_LT(a->positions()[0].y(), 1.0);  // stepped by its group: falling
    {
      auto c = makeBody(boxAsset(0.4, 3), btVector3(0, 3, 0));
      c->addToWorld(w.world.get());
      g1.add(*c);
      EXPECT_EQ(g1.size(), 2);
    }  // destroyed while in the group: it leaves the group
    EXPECT_EQ(g1.size(), 1);
    w.world->stepSimulation(1.0f / 60, 1, 1.0f / 60);
  }  // the groups go: their members step themselves again
  EXPECT_EQ(a->group(), nullptr);
  EXPECT_EQ(b->group(), nullptr);
  const double y = a->positions()[0].y();
  w.world->stepSimulation(1.0f / 60, 1, 1.0f / 60);
  EXPECT_LT(a->positions()[0].y(), y);
}

}  // namespace
}  // namespace cleave::bullet::test
