// The body in Bullet worlds: replays, btSoftRigidDynamicsWorld, every static shape type, add/remove.
#include <algorithm>
#include <cstdio>
#include <string>
#include <tuple>

#include <gtest/gtest.h>

#include "plugin_test_world.h"

namespace cleave::bullet::test {
namespace {

constexpr btScalar kDt = btScalar(1.0 / 60.0);

// A box body dropped on a plane and hit by a ball from the side; hash after 300 steps.
std::uint64_t replayHash(bool softRigid) {
  TestWorld w(softRigid);
  w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
  auto body = makeBody(boxAsset(), btVector3(0, 1.0f, 0));
  body->addToWorld(w.world.get());
  btRigidBody* ball = w.addBall(0.2f, 300, btVector3(-2, 0.6f, 0.1f));
  ball->setLinearVelocity(btVector3(6, 0, 0));
  for (int step = 0; step < 300; ++step) w.world->stepSimulation(kDt, 0);
  return sceneHash(*body, {ball, body->proxy(0)});
}

TEST(Replay, FreshWorldsGiveBitIdenticalResults) {
  const std::uint64_t a = replayHash(false), b = replayHash(false);
  std::printf("[replay] hash %016llx / %016llx\n", (unsigned long long)a, (unsigned long long)b);
  EXPECT_EQ(a, b);
  EXPECT_EQ(replayHash(true), replayHash(true));
}

// Bullet's fixed-substep mode (several updateActions per stepSimulation) works too.
TEST(Replay, SubstepsAreDeterministicAndRest) {
  auto run = [] {
    TestWorld w;
    w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
    auto body = makeBody(boxAsset(0.6, 4), btVector3(0, 0.8f, 0));
    body->addToWorld(w.world.get());
    for (int frame = 0; frame < 90; ++frame) w.world->stepSimulation(btScalar(1.0 / 30.0), 4, btScalar(1.0 / 120.0));
    btVector3 lo, hi;
    body->aabb(lo, hi);
    EXPECT_GT(double(lo.y()), -0.005);
    EXPECT_LT(double(lo.y()), 0.05);
    return sceneHash(*body, {});
  };
  EXPECT_EQ(run(), run());
}

TEST(SoftRigidWorld, BodyFallsAndRestsUnchanged) {
  TestWorld w(true);
  ASSERT_NE(dynamic_cast<btSoftRigidDynamicsWorld*>(w.world.get()), nullptr);
  w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
  auto body = makeBody(boxAsset(), btVector3(0, 1.0f, 0));
  body->addToWorld(w.world.get());
  for (int step = 0; step < 180; ++step) w.world->stepSimulation(kDt, 0);
  btVector3 lo, hi;
  body->aabb(lo, hi);
  std::printf("[soft-rigid world] lowest particle y %.4f, max speed %.2e\n", double(lo.y()), maxParticleSpeed(*body));
  EXPECT_GT(double(lo.y()), -0.005);
  EXPECT_LT(double(lo.y()), 0.05);
  EXPECT_LT(maxParticleSpeed(*body), 0.05);
}

struct ShapeCase {
  const char* name;
  double top;  // y of the static shape's top under the body (m)
};

// Static shape types under a falling 0.6 m box body; each returns the shape's top height.
double addStaticShape(TestWorld& w, const std::string& name) {
  if (name == "plane") {
    w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
  } else if (name == "box") {
    w.addRigid(w.own(std::make_unique<btBoxShape>(btVector3(1, 0.25f, 1))), 0, btVector3(0, -0.25f, 0));
  } else if (name == "sphere") {
    w.addRigid(w.own(std::make_unique<btSphereShape>(3.0f)), 0, btVector3(0, -3.0f, 0));
  } else if (name == "capsule") {
    w.addRigid(w.own(std::make_unique<btCapsuleShape>(2.0f, 1.0f)), 0, btVector3(0, -2.5f, 0));  // upright, dome on top
  } else if (name == "hull") {
    auto hull = std::make_unique<btConvexHullShape>();
    for (int i = 0; i < 8; ++i)
      hull->addPoint(btVector3(i & 1 ? 1.0f : -1.0f, i & 2 ? 0.0f : -0.5f, i & 4 ? 1.0f : -1.0f));
    w.addRigid(w.own(std::move(hull)), 0, btVector3(0, 0, 0));
  } else if (name == "trimesh") {
    auto mesh = std::make_unique<btTriangleMesh>();
    const int n = 8;  // 8×8 grid of 0.5 m squares at y = 0
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const btScalar x0 = btScalar(-2 + 0.5 * i), z0 = btScalar(-2 + 0.5 * j), x1 = x0 + 0.5f, z1 = z0 + 0.5f;
        mesh->addTriangle(btVector3(x0, 0, z0), btVector3(x1, 0, z1), btVector3(x1, 0, z0));
        mesh->addTriangle(btVector3(x0, 0, z0), btVector3(x0, 0, z1), btVector3(x1, 0, z1));
      }
    auto* shape = w.own(std::make_unique<btBvhTriangleMeshShape>(mesh.get(), true));
    w.meshes.push_back(std::move(mesh));
    w.addRigid(shape, 0, btVector3(0, 0, 0));
  }
  return 0;
}

// Signed distance (m) from x to the static shape addStaticShape made (negative inside), without Bullet's
// collision margins: the geometric surface.
double staticShapeDistance(const std::string& name, const Vec3& x) {
  const auto boxDistance = [](const Vec3& p, const Vec3& half) {
    const Vec3 q = p.cwiseAbs() - half;
    return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
  };
  if (name == "box" || name == "hull") return boxDistance(x - Vec3(0, -0.25, 0), Vec3(1, 0.25, 1));
  if (name == "sphere") return (x - Vec3(0, -3, 0)).norm() - 3;
  if (name == "capsule") {
    const Vec3 p = x - Vec3(0, -2.5, 0);
    return (p - Vec3(0, std::clamp(p.y(), -0.5, 0.5), 0)).norm() - 2;
  }
  return x.y();  // plane, and the triangle mesh under the body's footprint
}

// A 0.6 m box body falls from 0.5 m onto each static shape and rests on it: no particle is ever inside the
// shape by more than 1 cm, nor by more than 5 mm at rest, the body ends near the shape's top (within the
// margins) and at rest. With the proxies (one rigid hull, which lands level on the dome of a sphere or
// capsule) and with the particle contacts (the box lands on one particle there, and tips a little on the
// dome before it rests: its lowest corner then lies below the top, outside the shape).
class StaticShapes : public ::testing::TestWithParam<std::tuple<std::string, bool>> {};

TEST_P(StaticShapes, BodyFallsOntoItAndStopsAbove) {
  const auto& [name, particles] = GetParam();
  TestWorld w;
  const double top = addStaticShape(w, name);
  BulletCouplingSettings coupling;
  coupling.particleContacts = particles;
  auto body = makeBody(boxAsset(0.6, 4), btVector3(0, 0.8f, 0), BodySettings{}, coupling);
  body->addToWorld(w.world.get());
  auto deepest = [&] {
    double d = 0;
    for (const Vec3& x : body->positions()) d = std::max(d, -staticShapeDistance(name, x));
    return d;
  };
  double deepestFalling = 0;
  for (int step = 0; step < 150; ++step) {
    w.world->stepSimulation(kDt, 4, kDt / 4);  // 240 Hz substeps: the 3 m/s landing moves 1.3 cm per substep
    deepestFalling = std::max(deepestFalling, deepest());
  }
  btVector3 lo, hi;
  body->aabb(lo, hi);
  std::printf("[shape %s, %s] deepest particle in the shape during the fall %.4f m, at 2.5 s %.4f m; lowest y %.4f, "
              "max speed %.2e\n", name.c_str(), particles ? "particle contacts" : "proxies", deepestFalling, deepest(),
              double(lo.y()), maxParticleSpeed(*body));
  EXPECT_LT(deepestFalling, 0.01);
  EXPECT_LT(deepest(), 0.005);
  EXPECT_LT(double(lo.y()), top + 0.06);  // hull margin 0.04 (Bullet's default) + proxy margin 0.01
  EXPECT_LT(maxParticleSpeed(*body), 0.05);
}

INSTANTIATE_TEST_SUITE_P(Types, StaticShapes,
                         ::testing::Combine(::testing::Values("plane", "box", "sphere", "capsule", "hull", "trimesh"),
                                            ::testing::Bool()),
                         [](const auto& info) {
                           return std::get<0>(info.param) + (std::get<1>(info.param) ? "_particles" : "_proxies");
                         });

TEST(Lifecycle, AddRemoveAndDeleteWorldCleanly) {
  auto body = makeBody(boxAsset(0.6, 4), btVector3(0, 0.8f, 0));
  {
    TestWorld w;
    w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
    const int before = w.world->getNumCollisionObjects();
    body->addToWorld(w.world.get());
    EXPECT_EQ(w.world->getNumCollisionObjects(), before + body->proxyCount());
    EXPECT_EQ(body->world(), w.world.get());
    for (int step = 0; step < 30; ++step) w.world->stepSimulation(kDt, 0);
    body->removeFromWorld();
    EXPECT_EQ(w.world->getNumCollisionObjects(), before);
    EXPECT_EQ(body->world(), nullptr);
    const std::uint64_t h = sceneHash(*body, {});
    for (int step = 0; step < 10; ++step) w.world->stepSimulation(kDt, 0);  // the action is gone
    EXPECT_EQ(sceneHash(*body, {}), h);
  }  // world deleted after removal
  // Into a second world, and destroyed while still in it (the destructor removes it).
  TestWorld w2;
  w2.addRigid(w2.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
  body->addToWorld(w2.world.get());
  for (int step = 0; step < 60; ++step) w2.world->stepSimulation(kDt, 0);
  btVector3 lo, hi;
  body->aabb(lo, hi);
  EXPECT_GT(double(lo.y()), -0.01);
  body.reset();
  EXPECT_EQ(w2.world->getNumCollisionObjects(), 1);
  w2.world->stepSimulation(kDt, 0);
}

}  // namespace
}  // namespace cleave::bullet::test
