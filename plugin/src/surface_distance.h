// The closest point of a Bullet collision shape's surface to a point, in the shape's own frame: the
// narrow phase of the particle contacts (particle_contacts.h).
#pragma once

#include <BulletCollision/CollisionShapes/btCollisionShape.h>

#include "cleave/types.h"

namespace cleave::bullet {

struct SurfacePoint {
  double distance = 0;         // m: signed, negative inside the shape
  Vec3 point = Vec3::Zero();   // m: on the surface (margins included, as Bullet collides)
  Vec3 normal = Vec3::UnitY(); // unit, out of the shape at `point`
};

// The shape's surface point nearest to `x` (shape frame) when it lies within `reach` (m) outside or
// anywhere inside; false when farther, or for a shape without a query here. Closed forms for planes,
// boxes, spheres and capsules; for other convex shapes, GJK's distance to the shape less its margin
// through Bullet's support function when the point is outside that core, else libccd's GJK+EPA (the
// point inflated to a sphere of twice `reach`, so one penetration query gives the distance on both sides); the nearest child of a compound; for triangle meshes and heightfields the
// nearest triangle among those Bullet's tree gives for the reach box, unsigned (distance ≥ 0, the normal
// toward x: the particle stays on the side it is on, whatever the winding; the surface lies 0.1 mm out).
// coreDistance false: libccd's GJK+EPA on both sides of a convex shape's core, as fragments of one body meet
// each other (with the exact distance their contacts changed, and the soak's breaking body took 4.2× the
// CPU per proxy in its last quarter: not understood yet, so kept as it was).
bool nearestSurfacePoint(const btCollisionShape& shape, const Vec3& x, double reach, SurfacePoint& out,
                         bool coreDistance = true);

// A plane n·x = c (unit n, shape frame): its point nearest to x when x lies within `reach` above it or
// anywhere below (the closed form nearestSurfacePoint takes for a btStaticPlaneShape).
inline bool planeSurfacePoint(const Vec3& n, double c, const Vec3& x, double reach, SurfacePoint& out) {
  const double d = n.dot(x) - c;
  if (d > reach) return false;
  out = {d, x - d * n, n};
  return true;
}

// Whether nearestSurfacePoint answers for this shape (a compound: for every child).
bool hasSurfaceQuery(const btCollisionShape& shape);

}  // namespace cleave::bullet
