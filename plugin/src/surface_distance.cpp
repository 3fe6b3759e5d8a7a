#include "surface_distance.h"

#include <algorithm>
#include <cfenv>
#include <cmath>

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCapsuleShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btConcaveShape.h>
#include <BulletCollision/CollisionShapes/btTriangleCallback.h>
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletCollision/CollisionShapes/btConvexShape.h>
#include <BulletCollision/CollisionShapes/btMultiSphereShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>
#include <ccd/ccd.h>

#include "cleave/bullet/precision.h"
#include "point_convex_distance.h"
#include "triangle_closest_point.h"

namespace cleave::bullet {

namespace {

bool plane(const btStaticPlaneShape& s, const Vec3& x, double reach, SurfacePoint& out) {
  return planeSurfacePoint(toVec3(s.getPlaneNormal()).normalized(), double(s.getPlaneConstant()), x, reach, out);
}

// Box [−e, e]: outside, the clamped point; inside, the nearest face.
bool box(const btBoxShape& s, const Vec3& x, double reach, SurfacePoint& out) {
  const Vec3 e = toVec3(s.getHalfExtentsWithMargin());
  const Vec3 clamped = x.cwiseMax(-e).cwiseMin(e);
  if (clamped != x) {
    const Vec3 d = x - clamped;
    const double dist = d.norm();
    if (dist > reach) return false;
    out = {dist, clamped, d / dist};
    return true;
  }
  int axis = 0;
  double best = 1e300;
  for (int a = 0; a < 3; ++a) {
    const double gap = e[a] - std::abs(x[a]);
    if (gap < best) best = gap, axis = a;
  }
  Vec3 n = Vec3::Zero();
  n[axis] = x[axis] < 0 ? -1 : 1;
  Vec3 p = x;
  p[axis] = n[axis] * e[axis];
  out = {-best, p, n};
  return true;
}

// Points within radius r of the segment from −a to a (a sphere where a = 0).
bool roundSegment(const Vec3& a, double r, const Vec3& x, double reach, SurfacePoint& out) {
  const double len2 = a.squaredNorm();
  const double t = len2 > 0 ? std::clamp(x.dot(a) / len2, -1.0, 1.0) : 0.0;
  const Vec3 axisPoint = t * a;
  const Vec3 d = x - axisPoint;
  const double dist = d.norm();
  if (dist - r > reach) return false;
  Vec3 n;
  if (dist > 0) {
    n = d / dist;
  } else {  // on the axis: any normal across it
    n = (len2 > 0 ? a.unitOrthogonal() : Vec3::UnitY());
  }
  out = {dist - r, axisPoint + r * n, n};
  return true;
}

struct Inflated {
  Vec3 centre;
  double radius;
};

void supportConvex(const void* obj, const ccd_vec3_t* dir, ccd_vec3_t* vec) {
  const auto& s = *static_cast<const btConvexShape*>(obj);
  const btVector3 v = s.localGetSupportingVertex(btVector3(btScalar(dir->v[0]), btScalar(dir->v[1]), btScalar(dir->v[2])));
  ccdVec3Set(vec, double(v.x()), double(v.y()), double(v.z()));
}

void supportSphere(const void* obj, const ccd_vec3_t* dir, ccd_vec3_t* vec) {
  const auto& s = *static_cast<const Inflated*>(obj);
  Vec3 d(dir->v[0], dir->v[1], dir->v[2]);
  const double len = d.norm();
  const Vec3 v = s.centre + (len > 0 ? Vec3(d * (s.radius / len)) : Vec3::Zero());
  ccdVec3Set(vec, v.x(), v.y(), v.z());
}

void centreConvex(const void*, ccd_vec3_t* c) { ccdVec3Set(c, 0, 0, 0); }
void centreSphere(const void* obj, ccd_vec3_t* c) {
  const auto& s = *static_cast<const Inflated*>(obj);
  ccdVec3Set(c, s.centre.x(), s.centre.y(), s.centre.z());
}

// The core seen from x along the shape's origin: farther than `farther` when its support plane across that
// direction u is (x·u − max p·u bounds the distance from below); else GJK's answer.
template <class Support>
PointConvexDistance coreDistance(const Vec3& x, Support support, double farther) {
  const double length = x.norm();
  if (length > farther) {
    const Vec3 u = x / length;
    const double bound = length - support(u).dot(u);
    if (bound > farther) return {true, bound, Vec3::Zero(), true};
  }
  return pointConvexDistance(x, support, 1e-12, 64, farther);
}

// GJK's distance from x to the shape less its margin (a hull's points read in double: Bullet's own support
// takes its dot products in btScalar); `far` once it is proven farther than `farther`.
PointConvexDistance distanceToCore(const btConvexShape& s, const Vec3& x, double farther) {
  if (s.getShapeType() != CONVEX_HULL_SHAPE_PROXYTYPE)
    return coreDistance(
        x, [&s](const Vec3& d) { return toVec3(s.localGetSupportingVertexWithoutMargin(toBt(d))); }, farther);
  const auto& hull = static_cast<const btConvexHullShape&>(s);
  const btVector3* points = hull.getUnscaledPoints();
  const int count = hull.getNumPoints();
  if (count == 0) return {};
  const Vec3 scaling = toVec3(hull.getLocalScaling());
  return coreDistance(x, [&](const Vec3& d) {
    Vec3 best = toVec3(points[0]).cwiseProduct(scaling);
    double most = best.dot(d);
    for (int k = 1; k < count; ++k) {
      const Vec3 p = toVec3(points[k]).cwiseProduct(scaling);
      const double along = p.dot(d);
      if (along > most) most = along, best = p;
    }
    return best;
  }, farther);
}

// m: nearer to the core than this, the direction to it is left to EPA (it is not a reliable normal).
constexpr double kCoreNormalFloor = 1e-7;
// m: GJK stops early only when the core is proven this much farther than asked, far beyond its rounding.
constexpr double kFarSlack = 1e-9;

// Any convex shape: outside its core, GJK's distance to the core less the margin; else the point as a
// sphere of radius r = 2·reach (EPA is inexact for grazing overlaps, so
// the sphere reaches twice as far as asked); translating it by depth·dir separates the two (libccd: obj2
// out of obj1), so dir is the outward normal and r − depth the signed distance.
bool convex(const btConvexShape& s, const Vec3& x, double reach, bool coreDistance, SurfacePoint& out) {
  // Proven farther than reach + margin (less rounding's worth), GJK stops early: the answer (none) is the same.
  const double margin = double(s.getMargin());
  const PointConvexDistance core =
      coreDistance ? distanceToCore(s, x, reach + margin + kFarSlack) : PointConvexDistance{};
  if (core.far) return false;
  if (core.outside && core.distance > kCoreNormalFloor) {
    const double dist = core.distance - margin;
    if (dist > reach) return false;
    const Vec3 n = (x - core.nearest) / core.distance;
    out = {dist, core.nearest + margin * n, n};
    return true;
  }
  ccd_t ccd;
  CCD_INIT(&ccd);
  ccd.support1 = supportConvex;
  ccd.support2 = supportSphere;
  ccd.center1 = centreConvex;
  ccd.center2 = centreSphere;
  ccd.max_iterations = 500;
  ccd.epa_tolerance = 1e-6;
  const double r = 2 * std::max(reach, 1e-6);
  const Inflated sphere{x, r};
  ccd_real_t depth = 0;
  ccd_vec3_t dir, pos;
  // libccd divides by zero on a degenerate simplex (a particle on a hull's face plane, seen between a bunny
  // and a box hull); held, so a host's or the tests' FP traps do not fire, and the non-finite answer is refused.
  std::fenv_t env;
  feholdexcept(&env);
  const int failed = ccdGJKPenetration(&s, &sphere, &ccd, &depth, &dir, &pos);
  std::fesetenv(&env);
  if (failed != 0 || !std::isfinite(double(depth))) return false;
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(double(dir.v[k]))) return false;  // a NaN would trap in the comparisons below
  const Vec3 n(dir.v[0], dir.v[1], dir.v[2]);
  if (!(std::abs(n.norm() - 1) < 1e-6)) return false;
  const double dist = r - depth;
  if (dist > reach) return false;
  out = {dist, x - dist * n, n};
  return true;
}

// Closest point of triangle abc to p.
Vec3 closestOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 w = closestTriangleWeights(p, a, b, c);
  return w.x() * a + w.y() * b + w.z() * c;
}

// The nearest of the triangles Bullet's own tree gives for the box around x.
struct NearestTriangle : btTriangleCallback {
  Vec3 x = Vec3::Zero();
  double best = 0;  // squared distance limit, then of the nearest
  bool found = false;
  Vec3 point = Vec3::Zero(), faceNormal = Vec3::UnitY();
  void processTriangle(btVector3* t, int, int) override {
    const Vec3 a = toVec3(t[0]), b = toVec3(t[1]), c = toVec3(t[2]);
    const Vec3 q = closestOnTriangle(x, a, b, c);
    const double d2 = (x - q).squaredNorm();
    if (d2 > best) return;
    const Vec3 n = (b - a).cross(c - a);
    if (!(n.squaredNorm() > 0)) return;  // degenerate
    best = d2, found = true, point = q, faceNormal = n.normalized();
  }
};

// Triangle meshes and heightfields, unsigned: the nearest triangle point, the normal from it toward x, so the
// particle is kept on the side it is on (whatever the mesh's winding). The surface given is kTriangleSkin out
// from the triangles, so a particle the passes leave on it is off the triangle by more than rounding and
// keeps its side at the next step.
constexpr double kTriangleSkin = 1e-4;  // m
bool concave(const btConcaveShape& s, const Vec3& x, double reach, SurfacePoint& out) {
  NearestTriangle nearest;
  nearest.x = x;
  nearest.best = reach * reach;
  const btScalar e = btScalar(reach);
  const btVector3 r(e, e, e);
  s.processAllTriangles(&nearest, toBt(x) - r, toBt(x) + r);
  if (!nearest.found) return false;
  const Vec3 d = x - nearest.point;
  const double dist = d.norm();
  const Vec3 n = dist > 0 ? Vec3(d / dist) : nearest.faceNormal;
  out = {dist - kTriangleSkin, nearest.point + kTriangleSkin * n, n};
  return true;
}

}  // namespace

bool nearestSurfacePoint(const btCollisionShape& shape, const Vec3& x, double reach, SurfacePoint& out,
                         bool coreDistance) {
  switch (shape.getShapeType()) {
    case STATIC_PLANE_PROXYTYPE: return plane(static_cast<const btStaticPlaneShape&>(shape), x, reach, out);
    case BOX_SHAPE_PROXYTYPE: return box(static_cast<const btBoxShape&>(shape), x, reach, out);
    case SPHERE_SHAPE_PROXYTYPE:
      return roundSegment(Vec3::Zero(), double(static_cast<const btSphereShape&>(shape).getRadius()), x, reach, out);
    case CAPSULE_SHAPE_PROXYTYPE: {
      const auto& c = static_cast<const btCapsuleShape&>(shape);
      Vec3 a = Vec3::Zero();
      a[c.getUpAxis()] = double(c.getHalfHeight());
      return roundSegment(a, double(c.getRadius()), x, reach, out);
    }
    case MULTI_SPHERE_SHAPE_PROXYTYPE: {  // one unscaled sphere: the sphere's closed form (EPA on a round hull
      const auto& m = static_cast<const btMultiSphereShape&>(shape);  // misses points in double precision)
      if (m.getSphereCount() == 1 && m.getLocalScaling() == btVector3(1, 1, 1)) {
        const Vec3 c = toVec3(m.getSpherePosition(0));
        if (!roundSegment(Vec3::Zero(), double(m.getSphereRadius(0)), x - c, reach, out)) return false;
        out.point += c;
        return true;
      }
      return convex(m, x, reach, coreDistance, out);
    }
    case COMPOUND_SHAPE_PROXYTYPE: {
      const auto& c = static_cast<const btCompoundShape&>(shape);
      bool found = false;
      for (int k = 0; k < c.getNumChildShapes(); ++k) {
        const btTransform& t = c.getChildTransform(k);
        const Mat3 r = toMat3(t.getBasis());
        const Vec3 o = toVec3(t.getOrigin());
        SurfacePoint child;
        if (!nearestSurfacePoint(*c.getChildShape(k), r.transpose() * (x - o), reach, child, coreDistance)) continue;
        if (!found || child.distance < out.distance) {
          out = {child.distance, r * child.point + o, r * child.normal};
          found = true;
        }
      }
      return found;
    }
    default:
      if (shape.isConvex()) return convex(static_cast<const btConvexShape&>(shape), x, reach, coreDistance, out);
      if (shape.isConcave()) return concave(static_cast<const btConcaveShape&>(shape), x, reach, out);
      return false;
  }
}

bool hasSurfaceQuery(const btCollisionShape& shape) {
  if (shape.getShapeType() == STATIC_PLANE_PROXYTYPE || shape.isConvex() || shape.isConcave()) return true;
  if (shape.getShapeType() != COMPOUND_SHAPE_PROXYTYPE) return false;
  const auto& c = static_cast<const btCompoundShape&>(shape);
  for (int k = 0; k < c.getNumChildShapes(); ++k)
    if (!hasSurfaceQuery(*c.getChildShape(k))) return false;
  return true;
}

}  // namespace cleave::bullet
