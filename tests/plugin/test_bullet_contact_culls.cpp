// The particle contact query's culls (plugin/src/particle_contacts.cpp) leave out only what is beyond reach:
// particles placed at known distances from a static plane, from a static box (per fragment too) and from a
// moving, turning box hull get a contact
// exactly when that distance is within their reach, at that distance, and particles a fast thin box passed
// within the step (both ends of their path outside its bounds) get its front face (the swept entry).
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include <btBulletCollisionCommon.h>
#include <btBulletDynamicsCommon.h>

#include "../../plugin/src/particle_contacts.h"
#include "cleave/bullet/precision.h"
#include "plugin_test_world.h"

namespace cleave::bullet::test {
namespace {

constexpr double kDt = 1.0 / 120.0;

struct QueryWorld {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btCollisionWorld world{&dispatcher, &broadphase, &config};
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  ~QueryWorld() {
    for (auto& b : bodies) world.removeCollisionObject(b.get());
  }
  btRigidBody& add(std::unique_ptr<btCollisionShape> shape, double mass, const btTransform& t) {
    btVector3 inertia(0, 0, 0);
    if (mass > 0) shape->calculateLocalInertia(btScalar(mass), inertia);
    btRigidBody::btRigidBodyConstructionInfo info(btScalar(mass), nullptr, shape.get(), inertia);
    info.m_startWorldTransform = t;
    bodies.push_back(std::make_unique<btRigidBody>(info));
    shapes.push_back(std::move(shape));
    world.addCollisionObject(bodies.back().get());
    world.updateAabbs();
    return *bodies.back();
  }
};

// A body of `count` particles (a lattice box's), at rest; the test places them.
Body restingBody(int cells) {
  BodySettings s;
  return Body::create(boxAsset(0.3, cells, 1), s).value();
}

std::vector<ParticleContact> query(QueryWorld& w, const Body& body, const std::vector<int>& groups = {},
                                   int groupCount = 1) {
  const int n = body.particleCount();
  const std::vector<int> group = groups.empty() ? std::vector<int>(std::size_t(n), 0) : groups;
  const std::vector<std::uint8_t> skip(std::size_t(n), 0);
  ContactQuery q;
  q.dt = kDt;
  q.margin = 0.01;
  std::vector<ParticleContact> out;
  std::vector<btRigidBody*> movers;
  ContactScratch scratch;
  findParticleContacts(w.world, body, group, groupCount, skip, q, out, movers, scratch);
  return out;
}

// A particle's reach at speed v (ContactQuery's: what it can travel and fall in the step, plus the margin).
double reachAt(const Body& body, double v) { return (v + body.settings().gravity.norm() * kDt) * kDt + 0.01; }

// Particles at 0.2–1.8 × their reach above a static plane (tilted, off the origin): each gets the plane
// exactly when within reach, at its height. Fails if the plane's cull leaves out one within reach.
TEST(ContactCulls, APlaneIsMetExactlyWithinReach) {
  QueryWorld w;
  const Vec3 normal = Vec3(0.2, 1, -0.1).normalized();
  const double offset = 0.3;
  btTransform t = btTransform::getIdentity();
  t.setOrigin(btVector3(0.5f, -0.2f, 0.1f));
  w.add(std::make_unique<btStaticPlaneShape>(toBt(normal), btScalar(offset)), 0, t);
  const Vec3 onPlane = toVec3(t.getOrigin()) + offset * normal;
  Body body = restingBody(6);
  const double reach = reachAt(body, 0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.5, 0.5), f(0.2, 1.8);
  std::vector<double> height(std::size_t(body.particleCount()));
  const Vec3 side = normal.unitOrthogonal(), other = normal.cross(side);
  for (int i = 0; i < body.particleCount(); ++i) {
    height[std::size_t(i)] = f(rng) * reach;
    ASSERT_TRUE(body.setPosition(i, onPlane + u(rng) * side + u(rng) * other + height[std::size_t(i)] * normal));
  }
  std::vector<int> met(std::size_t(body.particleCount()), 0);
  for (const ParticleContact& c : query(w, body)) {
    ++met[std::size_t(c.particle)];
    const Vec3 x = body.positions()[std::size_t(c.particle)];
    EXPECT_NEAR(c.normal.dot(x - c.point), height[std::size_t(c.particle)], 1e-6);
  }
  int within = 0, beyond = 0;
  for (int i = 0; i < body.particleCount(); ++i) {
    if (std::abs(height[std::size_t(i)] - reach) < 1e-6) continue;  // rounding's worth of the threshold
    const bool inReach = height[std::size_t(i)] <= reach;
    (inReach ? within : beyond) += 1;
    EXPECT_EQ(met[std::size_t(i)], inReach ? 1 : 0) << "particle " << i << " at " << height[std::size_t(i)] / reach << " × reach";
  }
  std::printf("[plane cull] %d particles within reach, %d beyond\n", within, beyond);
  EXPECT_GT(within, 50);
  EXPECT_GT(beyond, 50);
}

// Fragments (particle groups) whose nearest particle lies at 0.3–3 × reach from a static plane facing −z
// (so its fragment boxes' lowest corners are their particles' own) and from a static box's face, the rest
// spread 1 m across it and up to 2.5 × as far: each particle gets the object exactly when within reach. Fails if the per-fragment cull of a plane (its box's lowest corner
// along the normal) or of a still body's bounds leaves out a fragment one of whose particles is in reach.
TEST(ContactCulls, EachFragmentMeetsAPlaneAndAStillBoxWithinReach) {
  const std::vector<double> nearest{0.3, 0.9, 0.98, 1.02, 1.2, 3.0};  // × reach, per fragment
  for (const bool plane : {true, false}) {
    QueryWorld w;
    Vec3 normal, onSurface;
    const Vec3 e(0.6, 0.6, 0.2);  // the box's half extents (its +z face is met)
    if (plane) {
      normal = -Vec3::UnitZ();
      btTransform t = btTransform::getIdentity();
      t.setOrigin(btVector3(0.5f, -0.2f, 0.1f));
      w.add(std::make_unique<btStaticPlaneShape>(toBt(normal), btScalar(0.3)), 0, t);
      onSurface = toVec3(t.getOrigin()) + 0.3 * normal;
    } else {
      normal = Vec3::UnitZ();
      auto box = std::make_unique<btBoxShape>(toBt(e));
      box->setMargin(0);
      btTransform t = btTransform::getIdentity();
      t.setOrigin(btVector3(0.2f, 0.4f, -0.3f));
      w.add(std::move(box), 0, t);
      onSurface = toVec3(t.getOrigin()) + e.z() * normal;
    }
    Body body = restingBody(6);
    const double reach = reachAt(body, 0);
    const int fragments = int(nearest.size());
    std::vector<int> group(std::size_t(body.particleCount()));
    std::vector<double> height(std::size_t(body.particleCount()));
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-0.5, 0.5), up(0, 1.5);
    const Vec3 side = Vec3::UnitX(), other = normal.cross(side);
    for (int i = 0; i < body.particleCount(); ++i) {
      const int g = i % fragments;
      group[std::size_t(i)] = g;
      // The fragment's first particle at its nearest, the others up to 2.5 × as far.
      height[std::size_t(i)] = nearest[std::size_t(g)] * reach * (i < fragments ? 1.0 : 1.0 + up(rng));
      ASSERT_TRUE(body.setPosition(i, onSurface + u(rng) * side + u(rng) * other + height[std::size_t(i)] * normal));
    }
    std::vector<int> met(std::size_t(body.particleCount()), 0);
    for (const ParticleContact& c : query(w, body, group, fragments)) {
      ++met[std::size_t(c.particle)];
      EXPECT_NEAR(c.normal.dot(body.positions()[std::size_t(c.particle)] - c.point), height[std::size_t(c.particle)], 1e-6);
    }
    std::vector<int> within(std::size_t(fragments), 0);
    for (int i = 0; i < body.particleCount(); ++i) {
      if (std::abs(height[std::size_t(i)] - reach) < 1e-6) continue;  // rounding's worth of the threshold
      const bool inReach = height[std::size_t(i)] <= reach;
      within[std::size_t(group[std::size_t(i)])] += inReach;
      EXPECT_EQ(met[std::size_t(i)], inReach ? 1 : 0) << (plane ? "plane" : "box") << ", particle " << i << " of fragment "
                                                     << group[std::size_t(i)] << " at " << height[std::size_t(i)] / reach << " × reach";
    }
    for (int g = 0; g < fragments; ++g) EXPECT_EQ(within[std::size_t(g)] > 0, nearest[std::size_t(g)] < 1) << "fragment " << g;
  }
}

// The distance from x to a box of half extents e (in its frame), outside it.
double boxDistance(const Vec3& x, const Vec3& e) { return (x - x.cwiseMax(-e).cwiseMin(e)).norm(); }

// Particles at rest around a moving box hull (8 corners, a 1 cm margin), turned and turning, on all its
// sides at 0.2–1.8 × their reach from its rounded surface; or, unturned, a grid off one face (as a
// neighbour's fragment lies, so the bounds plane facing the fragment is that face's), sliding along it at
// 4.5 m/s (a reach of 4.8 cm, more than the bounds' slack), at seven gaps from 0.2 to 1.8 × reach, 0.98
// among them, each gap also a fragment of its own: each gets it exactly when within reach. The same as a
// btBoxShape, whose bounds are its surface (a hull's lie more than 1 mm outside it in Bullet's bounds).
// Fails if a cull of moving bodies (that plane, per particle or per fragment, the path box) is too eager,
// even by a path's growth, or the box's bounds' slack by 0.3 mm (for a reach of 1.07 cm, 0.98 × reach is
// 0.21 mm inside it).
TEST(ContactCulls, AMovingHullIsMetExactlyWithinReach) {
  for (const bool asBox : {false, true})
  for (const bool oneSide : {false, true})
  for (const double spin : {0.0, 3.0}) {
    if (oneSide && spin > 0) continue;
    QueryWorld w;
    const Vec3 e(0.15, 0.1, 0.12);
    std::unique_ptr<btCollisionShape> shape;
    if (asBox) {
      auto box = std::make_unique<btBoxShape>(toBt(Vec3(e + Vec3::Constant(0.01))));  // with its margin
      box->setMargin(0.01f);
      shape = std::move(box);
    } else {
      auto hull = std::make_unique<btConvexHullShape>();
      for (int c = 0; c < 8; ++c)
        hull->addPoint(btVector3(btScalar(c & 1 ? e.x() : -e.x()), btScalar(c & 2 ? e.y() : -e.y()), btScalar(c & 4 ? e.z() : -e.z())));
      hull->setMargin(0.01f);
      hull->recalcLocalAabb();  // its bounds with this margin (as the proxies' are)
      shape = std::move(hull);
    }
    btTransform t(btQuaternion(btVector3(1, 2, 3).normalized(), oneSide ? 0.0f : 0.7f), btVector3(0.3f, 1.0f, -0.2f));
    btRigidBody& b = w.add(std::move(shape), 2.0, t);
    b.setLinearVelocity(btVector3(0.05f, -0.04f, 0.02f));
    b.setAngularVelocity(btVector3(0, btScalar(spin), 0));
    const Mat3 r = toMat3(t.getBasis());
    const Vec3 origin = toVec3(t.getOrigin());
    Body body = restingBody(6);
    const double slide = oneSide ? 4.5 : 0.0;  // m/s along the face (+z): its paths stay off the hull
    ASSERT_TRUE(body.setAllVelocities(Vec3(0, 0, slide)));
    const double reach = reachAt(body, slide);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1, 1), f(0.2, 1.8);
    std::vector<double> gap(std::size_t(body.particleCount()));
    const double gaps[7] = {0.2, 0.5, 0.8, 0.98, 1.05, 1.3, 1.8};
    for (int i = 0; i < body.particleCount(); ++i) {
      // Off a face's inner part (away from its edges) along the face's normal: the distance is the offset.
      const int axis = oneSide ? 0 : i % 3;
      Vec3 local(0.8 * e.x() * u(rng), 0.8 * e.y() * u(rng), 0.8 * e.z() * u(rng));
      if (oneSide)  // a 7 × 7 grid over the face, symmetric about its centre, each point at all seven gaps
        local = Vec3(0, 0.8 * e.y() * ((i / 7) % 7 / 3.0 - 1), 0.8 * e.z() * ((i / 49) % 7 / 3.0 - 1));
      const double sign = oneSide || (i / 3) % 2 ? 1.0 : -1.0;
      gap[std::size_t(i)] = (oneSide ? gaps[i % 7] : f(rng)) * reach;
      local[axis] = sign * (e[axis] + 0.01 + gap[std::size_t(i)]);
      ASSERT_TRUE(body.setPosition(i, r * local + origin));
      gap[std::size_t(i)] = boxDistance(local, e) - 0.01;
    }
    // One side: also each gap's particles as a fragment of their own (the per-fragment cull of the facing
    // plane then decides for each gap as a whole).
    std::vector<int> byGap(std::size_t(body.particleCount()));
    for (int i = 0; i < body.particleCount(); ++i) byGap[std::size_t(i)] = i % 7;
    for (const bool fragments : {false, true}) {
      if (fragments && !oneSide) continue;
      std::vector<int> met(std::size_t(body.particleCount()), 0);
      for (const ParticleContact& c : fragments ? query(w, body, byGap, 7) : query(w, body)) {
        ++met[std::size_t(c.particle)];
        const Vec3 x = body.positions()[std::size_t(c.particle)];
        EXPECT_NEAR((x - c.point).norm(), gap[std::size_t(c.particle)], 1e-5);
      }
      int within = 0, beyond = 0;
      for (int i = 0; i < body.particleCount(); ++i) {
        if (std::abs(gap[std::size_t(i)] - reach) < 1e-5) continue;  // float rounding of the hull's points
        const bool inReach = gap[std::size_t(i)] <= reach;
        (inReach ? within : beyond) += 1;
        EXPECT_EQ(met[std::size_t(i)], inReach ? 1 : 0)
            << (oneSide ? "one side" : "all sides") << (fragments ? " by fragment" : "") << ", spin " << spin
            << ", particle " << i << " at " << gap[std::size_t(i)] / reach << " × reach";
      }
      std::printf("[moving %s cull, %s%s, spin %.0f rad/s] %d particles within reach, %d beyond\n", asBox ? "box" : "hull",
                  oneSide ? "one side" : "all sides", fragments ? " by fragment" : "", spin, within, beyond);
      EXPECT_GT(within, 50);
      EXPECT_GT(beyond, 50);
    }
  }
}


// A 0.1 m thin box hull moving at 30 m/s along −z passed 0.25 m in the step: particles at rest 5 cm behind
// its end pose were 15 cm in front of its start pose, both ends of their path (relative to it) outside its
// bounds; each gets its front face (normal −z) as the swept entry. Fails if the sweep is skipped for paths
// whose ends lie outside the bounds.
TEST(ContactCulls, AFastThinBoxPassingParticlesMeetsThemAtItsFrontFace) {
  QueryWorld w;
  btTransform t = btTransform::getIdentity();
  t.setOrigin(btVector3(0, 1, 0));
  btRigidBody& b = w.add(std::make_unique<btBoxShape>(btVector3(0.2f, 0.2f, 0.05f)), 5.0, t);
  b.setLinearVelocity(btVector3(0, 0, -30));
  Body body = restingBody(3);
  const int n = body.particleCount();
  for (int i = 0; i < n; ++i)
    ASSERT_TRUE(body.setPosition(i, Vec3(-0.15 + 0.3 * (i % 8) / 7.0, 1 - 0.15 + 0.3 * ((i / 8) % 8) / 7.0, 0.1)));
  std::vector<int> met(std::size_t(n), 0);
  for (const ParticleContact& c : query(w, body)) {
    ++met[std::size_t(c.particle)];
    EXPECT_GT(c.normal.dot(Vec3(0, 0, -1)), 0.99) << c.normal.transpose();
    EXPECT_NEAR(c.point.z(), -0.05, 1e-3);
  }
  for (int i = 0; i < n; ++i) EXPECT_EQ(met[std::size_t(i)], 1) << "particle " << i;
}

}  // namespace
}  // namespace cleave::bullet::test
