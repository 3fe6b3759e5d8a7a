#include "hull_plane_contacts.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <BulletCollision/CollisionDispatch/btActivatingCollisionAlgorithm.h>
#include <BulletCollision/CollisionDispatch/btCollisionConfiguration.h>
#include <BulletCollision/CollisionDispatch/btCollisionCreateFunc.h>
#include <BulletCollision/CollisionDispatch/btCollisionObjectWrapper.h>
#include <BulletCollision/CollisionDispatch/btManifoldResult.h>
#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>
#include <BulletCollision/NarrowPhaseCollision/btPersistentManifold.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <LinearMath/btPoolAllocator.h>

namespace cleave::bullet {

namespace {

constexpr int kTilts = 8;  // 45° apart: a set mirror-symmetric about both horizontal axes
constexpr btScalar kTouch = btScalar(0.01);  // vertices within this fraction of the margin of the lowest touch
constexpr int kMaxCorners = 24;  // a touching polygon with more corners is searched at this many of them

// Counter-clockwise convex hull (Andrew's monotone chain) of the points (xs, ys), as indices into them.
std::vector<int> convexRing(const std::vector<btScalar>& xs, const std::vector<btScalar>& ys) {
  std::vector<int> order(xs.size());
  for (int k = 0; k < int(order.size()); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return xs[a] < xs[b] || (xs[a] == xs[b] && ys[a] < ys[b]); });
  const auto turn = [&](int o, int a, int b) {
    return (xs[a] - xs[o]) * (ys[b] - ys[o]) - (ys[a] - ys[o]) * (xs[b] - xs[o]);
  };
  std::vector<int> ring(2 * order.size() + 1);
  int k = 0;
  for (int i : order) {  // lower chain
    while (k >= 2 && turn(ring[k - 2], ring[k - 1], i) <= 0) --k;
    ring[k++] = i;
  }
  for (int t = int(order.size()) - 2, lower = k + 1; t >= 0; --t) {  // upper chain
    while (k >= lower && turn(ring[k - 2], ring[k - 1], order[t]) <= 0) --k;
    ring[k++] = order[t];
  }
  ring.resize(std::max(0, k - 1));
  if (int(ring.size()) > kMaxCorners) {  // evenly spaced corners: the triangle search is cubic in them
    std::vector<int> some(kMaxCorners);
    for (int c = 0; c < kMaxCorners; ++c) some[c] = ring[c * ring.size() / kMaxCorners];
    ring = some;
  }
  return ring;
}

// The largest triangle of ring corners (xs, ys: coordinates about the centre of mass's foot) that holds the
// origin at least `inset` inside each of its edges; false if none does.
bool holdingTriangle(const std::vector<int>& ring, const std::vector<btScalar>& xs, const std::vector<btScalar>& ys,
                     btScalar inset, int corners[3]) {
  const int m = int(ring.size());
  btScalar best = 0;
  bool found = false;
  for (int a = 0; a < m; ++a)
    for (int b = a + 1; b < m; ++b)
      for (int c = b + 1; c < m; ++c) {
        const int t[3] = {ring[a], ring[b], ring[c]};  // counter-clockwise, as the ring
        btScalar area = 0, slack = BT_LARGE_FLOAT;
        for (int e = 0; e < 3; ++e) {
          const int i = t[e], j = t[(e + 1) % 3];
          const btScalar cross = xs[i] * ys[j] - xs[j] * ys[i];  // twice the origin's side area of edge i→j
          const btScalar length = btSqrt((xs[j] - xs[i]) * (xs[j] - xs[i]) + (ys[j] - ys[i]) * (ys[j] - ys[i]));
          area += cross;
          slack = std::min(slack, length > 0 ? cross / length : btScalar(0));
        }
        if (slack > inset && area > best) {
          best = area;
          std::copy(t, t + 3, corners);
          found = true;
        }
      }
  return found;
}

class HullPlaneAlgorithm : public btActivatingCollisionAlgorithm {
 public:
  HullPlaneAlgorithm(const btCollisionAlgorithmConstructionInfo& ci, const btCollisionObjectWrapper* a,
                     const btCollisionObjectWrapper* b, bool swapped)
      : btActivatingCollisionAlgorithm(ci, a, b), swapped_(swapped) {
    const btCollisionObjectWrapper* hull = swapped ? b : a;
    const btCollisionObjectWrapper* plane = swapped ? a : b;
    if (m_dispatcher->needsCollision(hull->getCollisionObject(), plane->getCollisionObject()))
      manifold_ = m_dispatcher->getNewManifold(hull->getCollisionObject(), plane->getCollisionObject());
  }
  ~HullPlaneAlgorithm() override {
    if (fallback_) {
      fallback_->~btCollisionAlgorithm();
      m_dispatcher->freeCollisionAlgorithm(fallback_);
    }
    if (manifold_) m_dispatcher->releaseManifold(manifold_);
  }

  void processCollision(const btCollisionObjectWrapper* a, const btCollisionObjectWrapper* b, const btDispatcherInfo& info,
                        btManifoldResult* out) override {
    if (!manifold_) return;
    const btCollisionObjectWrapper* hullWrap = swapped_ ? b : a;
    const btCollisionObjectWrapper* otherWrap = swapped_ ? a : b;
    const auto* hull = static_cast<const btConvexHullShape*>(hullWrap->getCollisionShape());
    if (otherWrap->getCollisionShape()->getShapeType() == STATIC_PLANE_PROXYTYPE) {
      const auto* plane = static_cast<const btStaticPlaneShape*>(otherWrap->getCollisionShape());
      onPlane(hullWrap, hull, otherWrap->getWorldTransform(), plane->getPlaneNormal(), plane->getPlaneConstant(), out);
      return;
    }
    // A box: the hull on one of its faces is the hull on that face's plane; anything else (an edge, a
    // corner, a hull reaching over the face's rim) is Bullet's own convex–convex algorithm's.
    const auto* box = static_cast<const btBoxShape*>(otherWrap->getCollisionShape());
    const btTransform& boxT = otherWrap->getWorldTransform();
    btVector3 n;
    btScalar constant;
    if (onBoxFace(hullWrap, hull, boxT, box->getHalfExtentsWithMargin(), n, constant)) {
      clearFallback();
      onPlane(hullWrap, hull, boxT, n, constant, out);
      return;
    }
    manifold_->clearManifold();
    if (!fallback_) {
      auto* dispatcher = static_cast<btCollisionDispatcher*>(m_dispatcher);
      btCollisionAlgorithmConstructionInfo ci(m_dispatcher, 0);
      fallback_ = dispatcher->getCollisionConfiguration()
                      ->getCollisionAlgorithmCreateFunc(a->getCollisionShape()->getShapeType(),
                                                        b->getCollisionShape()->getShapeType())
                      ->CreateCollisionAlgorithm(ci, a, b);
    }
    fallback_->processCollision(a, b, info, out);
  }

  // The hull's contacts with the plane n·x = constant of the frame `planeT` (x in that frame).
  void onPlane(const btCollisionObjectWrapper* hullWrap, const btConvexHullShape* hull, const btTransform& planeT,
               const btVector3& n, btScalar constant, btManifoldResult* out) {
    const btTransform hullInPlane = planeT.inverse() * hullWrap->getWorldTransform();
    const btScalar margin = hull->getMargin();
    const btScalar reach = manifold_->getContactBreakingThreshold();
    out->setPersistentManifold(manifold_);
    const int count = hull->getNumPoints();
    const btVector3* points = hull->getUnscaledPoints();
    const btVector3& scale = hull->getLocalScaling();
    // The directions whose furthest vertex touches: straight down, then Bullet's tilt for its perturbed
    // queries (the contact breaking threshold over the angular motion disc, at most π/8;
    // btConvexPlaneCollisionAlgorithm) at kTilts azimuths.
    btVector3 downs[1 + kTilts];
    downs[0] = -n;
    const btScalar angle = std::min(btScalar(0.125) * SIMD_PI, gContactBreakingThreshold / hull->getAngularMotionDisc());
    btVector3 u, v;
    btPlaneSpace1(n, u, v);
    for (int t = 0; t < kTilts; ++t) {
      const btScalar azimuth = btScalar(t) * SIMD_2_PI / btScalar(kTilts);
      const btVector3 side = u * btCos(azimuth) + v * btSin(azimuth);
      downs[1 + t] = -n * btCos(angle) + side * btSin(angle);
    }
    // One pass over the vertices: each direction's furthest, the first of equals.
    int lowest[1 + kTilts];
    btScalar lowestDot[1 + kTilts];
    std::fill(lowest, lowest + 1 + kTilts, -1);
    for (int k = 0; k < count; ++k) {
      const btVector3 p = hullInPlane(points[k] * scale);
      for (int d = 0; d < 1 + kTilts; ++d) {
        const btScalar dot = downs[d].dot(p);
        if (lowest[d] < 0 || dot > lowestDot[d]) lowest[d] = k, lowestDot[d] = dot;
      }
    }
    const Plane ground{n, constant, margin, planeT};
    if (!restOnFace(hullWrap, points, count, scale, hullInPlane, ground, out)) {
      for (int d = 0; d < 1 + kTilts; ++d)
        if (lowest[d] >= 0) addVertex(hullInPlane(points[lowest[d]] * scale), ground, reach, out);
    }
    if (manifold_->getNumContacts()) out->refreshContactPoints();
  }

  struct Plane {
    btVector3 n;        // normal, plane coordinates
    btScalar constant;  // n·x of its points
    btScalar margin;    // the hull's
    btTransform toWorld;
  };

  // Adds the contact of the margin-rounded point p (plane coordinates) straight below it, at `distance`
  // (default: its own height less the margin), unless that is `reach` or more.
  static void addPoint(const btVector3& p, btScalar distance, const Plane& g, btScalar reach, btManifoldResult* out) {
    if (distance >= reach) return;
    const btScalar height = g.n.dot(p) - g.constant;
    out->addContactPoint(g.toWorld.getBasis() * g.n, g.toWorld * (p - height * g.n), distance);
  }
  static void addVertex(const btVector3& p, const Plane& g, btScalar reach, btManifoldResult* out) {
    addPoint(p, g.n.dot(p) - g.constant - g.margin, g, reach, out);  // the rounded vertex touches below it
  }

  // A hull resting on a face (its lowest vertices, within kTouch·margin of the lowest one and within reach
  // of the plane, hold the centre of mass's foot inside them) and not spinning about the normal faster than
  // its angular sleeping threshold: the manifold becomes the foot of the centre of mass first, then the
  // corners of the largest touching triangle holding it. Bullet's solver works through the points in
  // order, so the foot carries the weight with no torque and the corners only stop a tilt; with the
  // corners alone its few iterations leave the weight unevenly shared between them, a torque that rocks
  // a sphere or rolls a lying capsule off a narrow face (and Bullet's four-point cache can drop the very
  // corner the rest depends on). False (nothing done) otherwise.
  bool restOnFace(const btCollisionObjectWrapper* hullWrap, const btVector3* points, int count, const btVector3& scale,
                  const btTransform& hullInPlane, const Plane& g, btManifoldResult* out) {
    const btVector3 centre = hullInPlane.getOrigin();  // a rigid body's origin is its centre of mass
    if (const btRigidBody* body = btRigidBody::upcast(hullWrap->getCollisionObject())) {
      const btVector3 normalInWorld = g.toWorld.getBasis() * g.n;
      if (btFabs(body->getAngularVelocity().dot(normalInWorld)) > body->getAngularSleepingThreshold()) return false;
    }
    btScalar low = BT_LARGE_FLOAT;
    for (int k = 0; k < count; ++k) low = std::min(low, g.n.dot(hullInPlane(points[k] * scale)) - g.constant);
    const btScalar tolerance = kTouch * g.margin;
    if (low - g.margin >= manifold_->getContactBreakingThreshold()) return false;  // out of reach
    btVector3 u, v;
    btPlaneSpace1(g.n, u, v);
    std::vector<int> touching;
    std::vector<btScalar> xs, ys;
    for (int k = 0; k < count; ++k) {
      const btVector3 p = hullInPlane(points[k] * scale);
      if (g.n.dot(p) - g.constant > low + tolerance) continue;
      touching.push_back(k);
      xs.push_back(u.dot(p - centre));
      ys.push_back(v.dot(p - centre));
    }
    if (touching.size() < 3) return false;
    int corners[3];
    if (!holdingTriangle(convexRing(xs, ys), xs, ys, tolerance, corners)) return false;
    btVector3 q[3];
    for (int a = 0; a < 3; ++a) q[a] = hullInPlane(points[touching[corners[a]]] * scale);
    // The foot's depth: the triangle's plane there (barycentric weights of the foot in its projection).
    const btVector3 foot = centre - g.n * (g.n.dot(centre) - g.constant);
    const btVector3 e1 = q[1] - q[0], e2 = q[2] - q[0], d = foot - q[0];
    const btVector3 f1 = e1 - g.n * g.n.dot(e1), f2 = e2 - g.n * g.n.dot(e2), fd = d - g.n * g.n.dot(d);
    const btScalar a11 = f1.dot(f1), a12 = f1.dot(f2), a22 = f2.dot(f2), det = a11 * a22 - a12 * a12;
    if (!(det > 0)) return false;
    const btScalar w1 = (a22 * f1.dot(fd) - a12 * f2.dot(fd)) / det, w2 = (a11 * f2.dot(fd) - a12 * f1.dot(fd)) / det;
    const btScalar footDistance = g.n.dot(q[0] + e1 * w1 + e2 * w2) - g.constant - g.margin;

    // Exactly these four points, each keeping the warm-start impulses of the cached point nearest it
    // (within the breaking threshold) as Bullet's cache would. The corners copy the foot's point (its
    // combined friction, restitution, part ids) rather than go through btManifoldResult, which would merge
    // a corner near the foot into it.
    btManifoldPoint cached[4];
    const int nCached = manifold_->getNumContacts();
    for (int k = 0; k < nCached; ++k) cached[k] = manifold_->getContactPoint(k);
    const btScalar threshold = manifold_->getContactBreakingThreshold();
    manifold_->clearManifold();
    addPoint(foot + g.n * g.margin, footDistance, g, BT_LARGE_FLOAT, out);
    if (manifold_->getNumContacts() != 1) return true;  // the foot lies beyond the breaking threshold
    const btManifoldPoint proto = manifold_->getContactPoint(0);
    const btTransform& toA = manifold_->getBody0()->getWorldTransform();
    const btTransform& toB = manifold_->getBody1()->getWorldTransform();
    for (const btVector3& p : q) {
      const btScalar distance = g.n.dot(p) - g.constant - g.margin;
      btManifoldPoint pt = proto;
      pt.m_positionWorldOnB = g.toWorld * (p - (distance + g.margin) * g.n);
      pt.m_positionWorldOnA = pt.m_positionWorldOnB + proto.m_normalWorldOnB * distance;
      pt.m_localPointA = toA.invXform(pt.m_positionWorldOnA);
      pt.m_localPointB = toB.invXform(pt.m_positionWorldOnB);
      pt.m_distance1 = distance;
      manifold_->addManifoldPoint(pt);
    }
    bool used[4] = {false, false, false, false};
    for (int a = 0; a < manifold_->getNumContacts(); ++a) {
      btManifoldPoint& pt = manifold_->getContactPoint(a);
      int nearest = -1;
      btScalar nearestD = threshold * threshold;
      for (int k = 0; k < nCached; ++k) {
        const btScalar dd = (cached[k].m_localPointA - pt.m_localPointA).length2();
        if (!used[k] && dd < nearestD) nearest = k, nearestD = dd;
      }
      if (nearest < 0) continue;
      used[nearest] = true;
      pt.m_appliedImpulse = cached[nearest].m_appliedImpulse;
      pt.m_prevRHS = cached[nearest].m_prevRHS;
      pt.m_appliedImpulseLateral1 = cached[nearest].m_appliedImpulseLateral1;
      pt.m_appliedImpulseLateral2 = cached[nearest].m_appliedImpulseLateral2;
      pt.m_lifeTime = cached[nearest].m_lifeTime;
    }
    return true;
  }

  // The face of the box (half extents h, frame boxT) the hull rests on or comes down onto: the face the
  // hull's vertices reach least deeply below, with the hull's centre outside it and every vertex within
  // the contact breaking threshold of its plane over the face itself. Its outward normal and n·x there.
  bool onBoxFace(const btCollisionObjectWrapper* hullWrap, const btConvexHullShape* hull, const btTransform& boxT,
                 const btVector3& h, btVector3& n, btScalar& constant) const {
    const btTransform hullInBox = boxT.inverse() * hullWrap->getWorldTransform();
    const int count = hull->getNumPoints();
    const btVector3* points = hull->getUnscaledPoints();
    const btVector3& scale = hull->getLocalScaling();
    int axis = -1;
    btScalar sign = 1, best = -BT_LARGE_FLOAT;
    for (int f = 0; f < 6; ++f) {
      const int a = f / 2;
      const btScalar s = f % 2 ? btScalar(-1) : btScalar(1);
      btScalar low = BT_LARGE_FLOAT;
      for (int k = 0; k < count; ++k) low = std::min(low, s * hullInBox(points[k] * scale)[a] - h[a]);
      if (low > best) best = low, axis = a, sign = s;
    }
    if (axis < 0 || sign * hullInBox.getOrigin()[axis] <= h[axis]) return false;
    const btScalar reach = manifold_->getContactBreakingThreshold() + hull->getMargin();
    for (int k = 0; k < count; ++k) {
      const btVector3 p = hullInBox(points[k] * scale);
      if (sign * p[axis] - h[axis] >= reach) continue;
      for (int b = 0; b < 3; ++b)
        if (b != axis && btFabs(p[b]) > h[b]) return false;  // over the rim
    }
    n = btVector3(0, 0, 0);
    n[axis] = sign;
    constant = h[axis];
    return true;
  }

  // Empties Bullet's own algorithm's manifolds while the hull rests on a face.
  void clearFallback() {
    if (!fallback_) return;
    btManifoldArray manifolds;
    fallback_->getAllContactManifolds(manifolds);
    for (int k = 0; k < manifolds.size(); ++k) manifolds[k]->clearManifold();
  }

  btScalar calculateTimeOfImpact(btCollisionObject* a, btCollisionObject* b, const btDispatcherInfo& info,
                                 btManifoldResult* out) override {
    // No time of impact against a plane, as Bullet's convex–plane algorithm; against a box, Bullet's own.
    return fallback_ ? fallback_->calculateTimeOfImpact(a, b, info, out) : btScalar(1);
  }

  void getAllContactManifolds(btManifoldArray& manifolds) override {
    if (manifold_) manifolds.push_back(manifold_);
    if (fallback_) fallback_->getAllContactManifolds(manifolds);
  }

  struct CreateFunc : btCollisionAlgorithmCreateFunc {
    btCollisionAlgorithm* CreateCollisionAlgorithm(btCollisionAlgorithmConstructionInfo& ci,
                                                   const btCollisionObjectWrapper* a,
                                                   const btCollisionObjectWrapper* b) override {
      void* mem = ci.m_dispatcher1->allocateCollisionAlgorithm(sizeof(HullPlaneAlgorithm));
      return new (mem) HullPlaneAlgorithm(ci, a, b, m_swapped);
    }
  };

 private:
  btPersistentManifold* manifold_ = nullptr;
  btCollisionAlgorithm* fallback_ = nullptr;  // Bullet's own, for a hull on a box's edge or corner
  bool swapped_;
};

}  // namespace

bool registerHullPlaneContacts(btCollisionDispatcher& dispatcher) {
  // The dispatcher places algorithms in its configuration's pool without checking their size.
  btPoolAllocator* pool = dispatcher.getCollisionConfiguration()->getCollisionAlgorithmPool();
  if (!pool || pool->getElementSize() < int(sizeof(HullPlaneAlgorithm))) return false;
  static HullPlaneAlgorithm::CreateFunc direct, swapped;
  swapped.m_swapped = true;
  dispatcher.registerCollisionCreateFunc(CONVEX_HULL_SHAPE_PROXYTYPE, STATIC_PLANE_PROXYTYPE, &direct);
  dispatcher.registerCollisionCreateFunc(STATIC_PLANE_PROXYTYPE, CONVEX_HULL_SHAPE_PROXYTYPE, &swapped);
  dispatcher.registerCollisionCreateFunc(CONVEX_HULL_SHAPE_PROXYTYPE, BOX_SHAPE_PROXYTYPE, &direct);
  dispatcher.registerCollisionCreateFunc(BOX_SHAPE_PROXYTYPE, CONVEX_HULL_SHAPE_PROXYTYPE, &swapped);
  return true;
}

}  // namespace cleave::bullet
