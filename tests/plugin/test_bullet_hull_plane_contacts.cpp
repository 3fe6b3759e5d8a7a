// The hull–plane manifolds of enableMultipointContacts (plugin/src/hull_plane_contacts.cpp): every point
// lies straight below a hull vertex, so a hull resting on one vertex is supported under that vertex and
// one lying on a face at that face's corners, also inside a compound (the proxies' shape), both argument
// orders of the pair, and a shallow tilt or turn about the vertical. A hull lying on a face whose corners
// hold its centre of mass's foot off their centre gets that foot as its first point, then the corners;
// not when it spins about the vertical, nor when the foot lies outside the face. On a static box's top
// face the same points; a hull over the box's rim gets Bullet's own hull–box manifold.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "plugin_test_world.h"

namespace cleave::bullet::test {
namespace {

struct Probe {
  std::vector<btVector3> points;  // world, on the plane
  std::vector<btVector3> below;   // the hull's vertices within 2 cm of the plane, projected onto it
};

// A hull of `vertices` (m, margin 1 cm) posed by `pose` over the plane y = 0, in a compound or alone,
// added before or after the plane (Bullet's pair order follows): one collision pass.
Probe touch(const std::vector<btVector3>& vertices, const btTransform& pose, bool compound, bool planeFirst,
            const btVector3& spin = btVector3(0, 0, 0), bool box = false) {
  TestWorld w;
  EXPECT_TRUE(enableMultipointContacts(*w.world));
  auto* hull = w.own(std::make_unique<btConvexHullShape>());
  for (const btVector3& v : vertices) hull->addPoint(v, false);
  hull->recalcLocalAabb();
  hull->setMargin(0.01f);
  btCollisionShape* shape = hull;
  if (compound) {
    auto* c = w.own(std::make_unique<btCompoundShape>());
    c->addChildShape(btTransform::getIdentity(), hull);
    shape = c;
  }
  auto addPlane = [&] {
    if (box) {  // a static box whose top face is the plane y = 0 for |x|, |z| ≤ 0.5 m
      w.addRigid(w.own(std::make_unique<btBoxShape>(btVector3(0.5f, 0.5f, 0.5f))), 0, btVector3(0, -0.5f, 0));
    } else {
      w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
    }
  };
  if (planeFirst) addPlane();
  btRigidBody* body = w.addRigid(shape, 1, btVector3(0, 0, 0));
  body->setWorldTransform(pose);
  body->setAngularVelocity(spin);
  if (!planeFirst) addPlane();
  w.world->performDiscreteCollisionDetection();
  Probe p;
  btDispatcher* d = w.world->getDispatcher();
  for (int m = 0; m < d->getNumManifolds(); ++m) {
    const btPersistentManifold* pm = d->getManifoldByIndexInternal(m);
    const bool bodyIsA = pm->getBody0() == body;
    for (int k = 0; k < pm->getNumContacts(); ++k) {
      const btManifoldPoint& pt = pm->getContactPoint(k);
      p.points.push_back(bodyIsA ? pt.getPositionWorldOnB() : pt.getPositionWorldOnA());
    }
  }
  for (const btVector3& v : vertices) {
    const btVector3 x = pose * v;
    if (x.y() < 0.02f + 0.01f) p.below.emplace_back(x.x(), 0, x.z());
  }
  return p;
}

double nearest(const btVector3& x, const std::vector<btVector3>& set) {
  double d = 1e300;
  for (const btVector3& y : set) d = std::min(d, double((x - y).length()));
  return d;
}

const std::vector<btVector3> kOctahedron = {{0.3f, 0, 0}, {-0.3f, 0, 0}, {0, 0.3f, 0}, {0, -0.3f, 0}, {0, 0, 0.3f}, {0, 0, -0.3f}};
const std::vector<btVector3> kCube = {{-0.2f, -0.2f, -0.2f}, {0.2f, -0.2f, -0.2f}, {-0.2f, 0.2f, -0.2f}, {0.2f, 0.2f, -0.2f},
                                      {-0.2f, -0.2f, 0.2f},  {0.2f, -0.2f, 0.2f},  {-0.2f, 0.2f, 0.2f},  {0.2f, 0.2f, 0.2f}};

TEST(HullPlaneContacts, EveryPointLiesStraightBelowAHullVertex) {
  for (bool compound : {false, true})
    for (bool planeFirst : {false, true})
      for (double tilt : {0.0, 0.02})
        for (double yaw : {0.0, 0.3}) {
          const std::string where = std::string(compound ? "compound" : "hull") + (planeFirst ? ", plane first" : "") +
                                    ", tilt " + std::to_string(tilt) + ", yaw " + std::to_string(yaw);
          const btQuaternion turn = btQuaternion(btVector3(0, 1, 0), btScalar(yaw)) * btQuaternion(btVector3(1, 0, 1).normalized(), btScalar(tilt));
          // The octahedron on its lowest vertex, 1 mm into the margin: one point, under that vertex.
          const Probe pole = touch(kOctahedron, btTransform(turn, btVector3(0.05f, 0.3f + 0.009f, -0.02f)), compound, planeFirst);
          ASSERT_EQ(pole.points.size(), 1u) << where;
          EXPECT_LE(nearest(pole.points[0], pole.below), 1e-6) << where;
          EXPECT_LE(std::abs(double(pole.points[0].y())), 1e-6) << where;
          // The cube lying on a face: four points, one under each corner of the face.
          const Probe face = touch(kCube, btTransform(turn, btVector3(0.05f, 0.2f + 0.009f, -0.02f)), compound, planeFirst);
          ASSERT_EQ(face.points.size(), 4u) << where;
          ASSERT_EQ(face.below.size(), 4u) << where;
          for (const btVector3& x : face.points) EXPECT_LE(nearest(x, face.below), 1e-6) << where;
          for (const btVector3& c : face.below) EXPECT_LE(nearest(c, face.points), 1e-6) << where;
        }
}

// A wedge whose bottom triangle (y = −0.1 m) holds the body's origin 4–9 cm from its corners, off its
// centroid; `shift` moves the vertices sideways against the origin (the centre of mass).
std::vector<btVector3> wedge(btScalar shift) {
  return {{-0.2f + shift, -0.1f, -0.1f}, {0.25f + shift, -0.1f, -0.15f}, {0.0f + shift, -0.1f, 0.3f}, {0.0f + shift, 0.2f, 0.0f}};
}

TEST(HullPlaneContacts, AFaceHoldingTheCentreOfMassIsHeldAtItsFoot) {
  for (bool compound : {false, true})
    for (bool planeFirst : {false, true})
      for (double yaw : {0.0, 0.3}) {
        const std::string where = std::string(compound ? "compound" : "hull") + (planeFirst ? ", plane first" : "") +
                                  ", yaw " + std::to_string(yaw);
        const btQuaternion turn(btVector3(0, 1, 0), btScalar(yaw));
        const btVector3 origin(0.05f, 0.1f + 0.009f, -0.02f);  // the bottom face 1 mm into the margin
        const Probe rest = touch(wedge(0), btTransform(turn, origin), compound, planeFirst);
        ASSERT_EQ(rest.points.size(), 4u) << where;
        EXPECT_LE((rest.points[0] - btVector3(origin.x(), 0, origin.z())).length(), 1e-6) << where;  // the foot first
        for (int k = 1; k < 4; ++k) EXPECT_LE(nearest(rest.points[k], rest.below), 1e-6) << where;
        for (const btVector3& c : rest.below) EXPECT_LE(nearest(c, rest.points), 1e-6) << where;
        // Spinning about the vertical (faster than the angular sleeping threshold): the corners only.
        const Probe spinning = touch(wedge(0), btTransform(turn, origin), compound, planeFirst, btVector3(0, 2, 0));
        ASSERT_EQ(spinning.points.size(), 3u) << where;
        for (const btVector3& x : spinning.points) EXPECT_LE(nearest(x, spinning.below), 1e-6) << where;
        // The foot outside the face (the wedge shifted 0.3 m under its centre of mass): the corners only.
        const Probe off = touch(wedge(0.3f), btTransform(turn, origin), compound, planeFirst);
        ASSERT_EQ(off.points.size(), 3u) << where;
        for (const btVector3& x : off.points) EXPECT_LE(nearest(x, off.below), 1e-6) << where;
      }
}

TEST(HullPlaneContacts, OnABoxsFaceTheFacesPlaneOverItsRimBulletsOwn) {
  for (bool compound : {false, true})
    for (bool boxFirst : {false, true}) {
      const std::string where = std::string(compound ? "compound" : "hull") + (boxFirst ? ", box first" : "");
      const btVector3 origin(0.05f, 0.1f + 0.009f, -0.02f);
      const Probe rest = touch(wedge(0), btTransform(btQuaternion::getIdentity(), origin), compound, boxFirst,
                               btVector3(0, 0, 0), true);
      ASSERT_EQ(rest.points.size(), 4u) << where;
      EXPECT_LE((rest.points[0] - btVector3(origin.x(), 0, origin.z())).length(), 1e-6) << where;
      for (int k = 1; k < 4; ++k) EXPECT_LE(nearest(rest.points[k], rest.below), 1e-6) << where;
      const Probe face = touch(kCube, btTransform(btQuaternion::getIdentity(), btVector3(0.05f, 0.2f + 0.009f, -0.02f)),
                               compound, boxFirst, btVector3(0, 0, 0), true);
      ASSERT_EQ(face.points.size(), 4u) << where;
      for (const btVector3& c : face.below) EXPECT_LE(nearest(c, face.points), 1e-6) << where;
      // The cube reaching 0.1 m over the box's rim at x = 0.5 m: Bullet's manifold, every point on the
      // box's top face (none under the overhanging corners), at least one of them.
      const Probe over = touch(kCube, btTransform(btQuaternion::getIdentity(), btVector3(0.4f, 0.2f + 0.009f, 0)), compound,
                               boxFirst, btVector3(0, 0, 0), true);
      ASSERT_GE(over.points.size(), 1u) << where;
      for (const btVector3& x : over.points) {
        EXPECT_LE(x.x(), 0.5f + 1e-4f) << where;
        EXPECT_LE(std::abs(double(x.y())), 0.011) << where;  // on the face, within the hull's margin
      }
    }
}

}  // namespace
}  // namespace cleave::bullet::test
