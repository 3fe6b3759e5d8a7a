// The particle contacts' narrow phase (plugin/src/surface_distance.h): the closed forms for boxes, spheres and
// capsules agree with libccd's GJK+EPA on the same solids given as generic convex shapes, inside and outside,
// and the nearest point lies at the signed distance along the normal.
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include <btBulletCollisionCommon.h>

#include "../../plugin/src/point_convex_distance.h"
#include "../../plugin/src/surface_distance.h"

namespace cleave::bullet {
namespace {

// Over 400 random points: where the closed form finds the surface within 0.9·reach outside or 2 cm inside
// (where contacts are made: deeper, EPA through the inflated point is not reliable), libccd answers too (all
// but 2 %), its distance agrees within 1 cm and, 2 cm or more outside, its normal within 18°.
void expectAgree(const char* name, const btCollisionShape& closed, const btCollisionShape& generic, double scale) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-scale, scale);
  int compared = 0, missed = 0, asked = 0;
  double worst = 0;
  for (int k = 0; k < 400; ++k) {
    const Vec3 x(u(rng), u(rng), u(rng));
    SurfacePoint a, b;
    const double reach = 0.3;
    const bool hasA = nearestSurfacePoint(closed, x, reach, a);
    const bool hasB = nearestSurfacePoint(generic, x, reach, b);
    if (hasA) EXPECT_LT((a.point + a.distance * a.normal - x).norm(), 1e-9);
    if (!hasA || !(a.distance < 0.9 * reach && a.distance > -0.02)) continue;
    ++asked;
    if (!hasB) {
      ++missed;
      continue;
    }
    ++compared;
    worst = std::max(worst, std::abs(a.distance - b.distance));
    EXPECT_NEAR(a.distance, b.distance, 0.01) << x.transpose();
    if (a.distance > 0.02) EXPECT_GT(a.normal.dot(b.normal), 0.95) << x.transpose();
  }
  std::printf("[%s] %d points within reach, libccd missed %d, largest distance difference %.2e m\n", name, asked,
              missed, worst);
  EXPECT_GT(compared, 100);
  EXPECT_LE(missed, asked / 50);
}

// A point set's support function: a point of it farthest along d.
auto supportOf(const std::vector<Vec3>& points) {
  return [&points](const Vec3& d) {
    Vec3 best = points[0];
    for (const Vec3& p : points)
      if (p.dot(d) > best.dot(d)) best = p;
    return best;
  };
}

TEST(SurfaceDistance, BoxClosedFormAgreesWithLibccd) {
  const btBoxShape box(btVector3(0.4f, 0.2f, 0.3f));
  btConvexHullShape hull;
  for (int c = 0; c < 8; ++c)
    hull.addPoint(btVector3(c & 1 ? 0.4f : -0.4f, c & 2 ? 0.2f : -0.2f, c & 4 ? 0.3f : -0.3f));
  hull.setMargin(0);
  expectAgree("box", box, hull, 0.6);
}

// A proxy-like hull (a cleave body's lattice points, the margin Bullet's default) asked at its own points and
// at points on its edges and faces, with floating-point traps on (the tests' main): libccd's simplex can
// degenerate there and divide by zero; the query must still answer, at the surface, with a unit normal.
TEST(SurfaceDistance, PointsOnAHullsVerticesEdgesAndFaces) {
  btConvexHullShape hull;
  std::vector<Vec3> points;
  for (int i = 0; i <= 4; ++i)
    for (int j = 0; j <= 4; ++j)
      for (int k = 0; k <= 4; ++k) {
        const Vec3 x = Vec3(i, j, k) * 0.1 - Vec3::Constant(0.2);
        hull.addPoint(btVector3(btScalar(x.x()), btScalar(x.y()), btScalar(x.z())));
        if (i % 4 == 0 || j % 4 == 0 || k % 4 == 0) points.push_back(x);  // on the surface
      }
  hull.setMargin(0.01f);
  int answered = 0;
  for (const Vec3& x : points) {
    SurfacePoint s;
    if (!nearestSurfacePoint(hull, x, 0.05, s)) continue;
    ++answered;
    EXPECT_NEAR(s.distance, -0.01, 2e-3) << x.transpose();  // the margin's depth
    EXPECT_NEAR(s.normal.norm(), 1.0, 1e-9) << x.transpose();
  }
  std::printf("[hull points] %d of %zu surface points answered\n", answered, points.size());
  EXPECT_GE(answered, int(points.size()) * 9 / 10);
}

// GJK's point-to-hull distance (point_convex_distance.h) on random hulls: outside, the nearest point y is the
// projection of x onto the hull, so (x − y)·(p − y) ≤ 0 for every hull point p (the variational inequality
// of a projection onto a convex set), y is a convex combination of hull points (each support plane holds it),
// and the distance is |x − y|; inside, it declines (the caller asks EPA).
TEST(SurfaceDistance, GjkPointDistanceIsTheProjectionOntoTheHull) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  int outside = 0, declined = 0;
  for (int h = 0; h < 40; ++h) {
    std::vector<Vec3> points;
    const int count = 4 + h % 30;
    for (int k = 0; k < count; ++k) points.push_back(Vec3(u(rng), 0.5 * u(rng), 0.3 * u(rng)));
    const auto support = supportOf(points);
    for (int q = 0; q < 50; ++q) {
      const Vec3 x(1.6 * u(rng), 1.6 * u(rng), 1.6 * u(rng));
      const PointConvexDistance d = pointConvexDistance(x, support);
      if (!d.outside) {
        ++declined;
        continue;
      }
      ++outside;
      EXPECT_NEAR(d.distance, (x - d.nearest).norm(), 1e-12);
      for (const Vec3& p : points) EXPECT_LE((x - d.nearest).dot(p - d.nearest), 1e-12) << x.transpose();
      for (int k = 0; k < 20; ++k) {  // inside every support plane
        const Vec3 dir = Vec3(u(rng), u(rng), u(rng)).normalized();
        EXPECT_LE(dir.dot(d.nearest), dir.dot(support(dir)) + 1e-12);
      }
    }
  }
  std::printf("[gjk] %d outside, %d declined (inside or degenerate)\n", outside, declined);
  EXPECT_GT(outside, 1500);
}

// GJK's early stop (point_convex_distance.h's `farther`, which the narrow phase asks at reach + margin, and
// surface_distance.cpp's support plane across the hull's origin before it): on random hulls it stops only
// for a set farther than asked, its bound never exceeds the distance, and otherwise the answer is GJK's
// own bit for bit; the narrow phase answers a hull point outside its core exactly when GJK's distance less
// the margin is within reach, at that distance.
TEST(SurfaceDistance, GjkStopsEarlyOnlyBeyondTheAskedDistance) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1, 1), unit(0, 1);
  int stopped = 0, answered = 0, beyond = 0;
  for (int h = 0; h < 40; ++h) {
    std::vector<Vec3> points;
    btConvexHullShape hull;
    const int count = 4 + h % 30;
    for (int k = 0; k < count; ++k) {
      const btVector3 p(btScalar(u(rng)), btScalar(0.5 * u(rng)), btScalar(0.3 * u(rng)));
      hull.addPoint(p, false);
      points.push_back(Vec3(double(p.x()), double(p.y()), double(p.z())));
    }
    hull.recalcLocalAabb();
    hull.setMargin(0.01f);
    const auto support = supportOf(points);
    for (int q = 0; q < 50; ++q) {
      // Every other point just off the hull (out along a direction from its support point there).
      const Vec3 dir = Vec3(u(rng), u(rng), u(rng)).normalized();
      const Vec3 x = q % 2 ? Vec3(support(dir) + 0.25 * unit(rng) * dir) : Vec3(1.6 * u(rng), 1.6 * u(rng), 1.6 * u(rng));
      const PointConvexDistance full = pointConvexDistance(x, support);
      if (!full.outside) continue;
      for (const double f : {0.3, 0.9, 0.999, 1.001, 1.5}) {
        const PointConvexDistance early = pointConvexDistance(x, support, 1e-12, 64, f * full.distance);
        if (early.far) {
          ++stopped;
          EXPECT_LT(f, 1.0) << x.transpose();
          EXPECT_LE(early.distance, full.distance * (1 + 1e-12)) << x.transpose();
        } else {
          EXPECT_EQ(early.distance, full.distance) << x.transpose();
          EXPECT_EQ(early.nearest, full.nearest) << x.transpose();
        }
      }
      const double reach = 0.005 + 0.2 * unit(rng), margin = double(hull.getMargin());
      if (!(full.distance > 1e-6)) continue;
      SurfacePoint s;
      const bool found = nearestSurfacePoint(hull, x, reach, s);
      if (full.distance - margin > reach) {
        ++beyond;
        EXPECT_FALSE(found) << x.transpose();
      } else {
        ++answered;
        ASSERT_TRUE(found) << x.transpose();
        EXPECT_EQ(s.distance, full.distance - margin) << x.transpose();
      }
    }
  }
  std::printf("[gjk early stop] %d early stops; narrow phase: %d within reach, %d beyond\n", stopped, answered, beyond);
  EXPECT_GT(stopped, 1000);
  EXPECT_GT(answered, 50);
  EXPECT_GT(beyond, 500);
}

// Outside a hull's core the narrow phase is exact: a hull of a box's corners (margin 0) answers as the box's
// closed form to float rounding (btBoxShape keeps its extents less its margin in btScalar: 1.5e-8 m off the
// corners here), and with a margin it answers 1 cm nearer along the same normal.
TEST(SurfaceDistance, HullOutsideItsCoreIsExact) {
  const btBoxShape box(btVector3(0.4f, 0.2f, 0.3f));
  btConvexHullShape sharp, rounded;
  for (int c = 0; c < 8; ++c) {
    const btVector3 corner(c & 1 ? 0.4f : -0.4f, c & 2 ? 0.2f : -0.2f, c & 4 ? 0.3f : -0.3f);
    sharp.addPoint(corner);
    rounded.addPoint(corner);
  }
  sharp.setMargin(0);
  rounded.setMargin(0.01f);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.7, 0.7);
  int compared = 0;
  for (int k = 0; k < 400; ++k) {
    const Vec3 x(u(rng), u(rng), u(rng));
    SurfacePoint a, b, c;
    if (!nearestSurfacePoint(box, x, 0.3, a) || !(a.distance > 1e-3)) continue;
    ASSERT_TRUE(nearestSurfacePoint(sharp, x, 0.3, b)) << x.transpose();
    ASSERT_TRUE(nearestSurfacePoint(rounded, x, 0.3, c)) << x.transpose();
    ++compared;
    EXPECT_NEAR(b.distance, a.distance, 1e-7) << x.transpose();
    EXPECT_LT((b.point - a.point).norm(), 1e-7) << x.transpose();
    EXPECT_NEAR(c.distance, a.distance - 0.01, 1e-7) << x.transpose();
    EXPECT_GT(c.normal.dot(a.normal), 1 - 1e-9) << x.transpose();
  }
  EXPECT_GT(compared, 100);
}

TEST(SurfaceDistance, SphereAndCapsuleClosedFormsAgreeWithLibccd) {
  const btSphereShape sphere(0.35f);
  const btVector3 centre(0, 0, 0);
  const btScalar radius = 0.35f;
  // A one-sphere btMultiSphereShape takes the sphere's closed form too: through libccd's EPA a perfectly
  // round hull missed 14 of 199 points in double-precision Bullet. Off centre, to check the offset.
  const btVector3 offCentre(0.1f, -0.05f, 0.02f);
  const btMultiSphereShape oneSphere(&offCentre, &radius, 1);
  const btSphereShape sphereThere(0.35f);
  btCompoundShape moved;
  moved.addChildShape(btTransform(btQuaternion::getIdentity(), offCentre), const_cast<btSphereShape*>(&sphereThere));
  expectAgree("one-sphere multi-sphere", moved, oneSphere, 0.6);
  const btCapsuleShape capsule(0.2f, 0.5f);  // radius, cylinder height along y
  const btVector3 ends[2] = {btVector3(0, -0.25f, 0), btVector3(0, 0.25f, 0)};
  const btScalar radii[2] = {0.2f, 0.2f};
  const btMultiSphereShape capsuleAsSpheres(ends, radii, 2);
  expectAgree("capsule", capsule, capsuleAsSpheres, 0.6);
}

TEST(SurfaceDistance, PlaneAndCompound) {
  const btStaticPlaneShape plane(btVector3(0, 1, 0), 0.5f);
  SurfacePoint s;
  ASSERT_TRUE(nearestSurfacePoint(plane, Vec3(1, 0.4, 2), 0.1, s));
  EXPECT_NEAR(s.distance, -0.1, 1e-6);
  EXPECT_FALSE(nearestSurfacePoint(plane, Vec3(1, 0.7, 2), 0.1, s));
  // Two boxes side by side: the point is nearest the second one's face.
  btBoxShape a(btVector3(0.5f, 0.5f, 0.5f)), b(btVector3(0.5f, 0.5f, 0.5f));
  btCompoundShape compound;
  compound.addChildShape(btTransform(btQuaternion::getIdentity(), btVector3(-0.5f, 0, 0)), &a);
  compound.addChildShape(btTransform(btQuaternion(btVector3(0, 0, 1), 0.3f), btVector3(1.5f, 0, 0)), &b);
  ASSERT_TRUE(nearestSurfacePoint(compound, Vec3(1.5, 0.7, 0), 0.5, s));
  EXPECT_GT(s.normal.y(), 0.9);
  EXPECT_TRUE(hasSurfaceQuery(compound));
}

// Triangle meshes: unsigned, the normal toward the point, whichever way the triangles wind.
TEST(SurfaceDistance, TriangleMeshKeepsThePointOnItsSide) {
  for (const bool flipped : {false, true}) {
    btTriangleMesh mesh;
    const btVector3 a(-1, 0, -1), b(1, 0, -1), c(1, 0, 1), d(-1, 0, 1);
    if (flipped) {
      mesh.addTriangle(a, b, c);
      mesh.addTriangle(a, c, d);
    } else {
      mesh.addTriangle(a, c, b);
      mesh.addTriangle(a, d, c);
    }
    const btBvhTriangleMeshShape triangles(&mesh, true);
    EXPECT_TRUE(hasSurfaceQuery(triangles));
    SurfacePoint s;
    ASSERT_TRUE(nearestSurfacePoint(triangles, Vec3(0.3, 0.05, 0.2), 0.1, s));
    EXPECT_NEAR(s.distance, 0.05 - 1e-4, 1e-6);  // the surface is 0.1 mm out from the triangles
    EXPECT_NEAR(s.normal.y(), 1, 1e-6);
    ASSERT_TRUE(nearestSurfacePoint(triangles, Vec3(0.3, -0.05, 0.2), 0.1, s));
    EXPECT_NEAR(s.normal.y(), -1, 1e-6);
    ASSERT_TRUE(nearestSurfacePoint(triangles, Vec3(1.05, 0.0, 0.0), 0.1, s));  // beyond the edge
    EXPECT_NEAR(s.distance, 0.05 - 1e-4, 1e-6);
    EXPECT_NEAR(s.normal.x(), 1, 1e-6);
    EXPECT_FALSE(nearestSurfacePoint(triangles, Vec3(0.3, 0.2, 0.2), 0.1, s));
  }
}

}  // namespace
}  // namespace cleave::bullet
