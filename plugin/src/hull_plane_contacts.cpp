#include "hull_plane_contacts.h"

#include <algorithm>
#include <cmath>

#include <BulletCollision/CollisionDispatch/btActivatingCollisionAlgorithm.h>
#include <BulletCollision/CollisionDispatch/btCollisionConfiguration.h>
#include <BulletCollision/CollisionDispatch/btCollisionCreateFunc.h>
#include <BulletCollision/CollisionDispatch/btCollisionObjectWrapper.h>
#include <BulletCollision/CollisionDispatch/btManifoldResult.h>
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>
#include <BulletCollision/NarrowPhaseCollision/btPersistentManifold.h>
#include <LinearMath/btPoolAllocator.h>

namespace cleave::bullet {

namespace {

constexpr int kTilts = 8;  // 45° apart: a set mirror-symmetric about both horizontal axes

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
    if (manifold_) m_dispatcher->releaseManifold(manifold_);
  }

  void processCollision(const btCollisionObjectWrapper* a, const btCollisionObjectWrapper* b, const btDispatcherInfo&,
                        btManifoldResult* out) override {
    if (!manifold_) return;
    const btCollisionObjectWrapper* hullWrap = swapped_ ? b : a;
    const btCollisionObjectWrapper* planeWrap = swapped_ ? a : b;
    const auto* hull = static_cast<const btConvexHullShape*>(hullWrap->getCollisionShape());
    const auto* plane = static_cast<const btStaticPlaneShape*>(planeWrap->getCollisionShape());
    const btVector3& n = plane->getPlaneNormal();
    const btTransform& planeT = planeWrap->getWorldTransform();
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
    for (int d = 0; d < 1 + kTilts; ++d) {
      if (lowest[d] < 0) continue;
      const btVector3 p = hullInPlane(points[lowest[d]] * scale);
      const btScalar height = n.dot(p) - plane->getPlaneConstant();
      const btScalar distance = height - margin;  // the margin-rounded vertex touches straight below it
      if (distance >= reach) continue;
      out->addContactPoint(planeT.getBasis() * n, planeT * (p - height * n), distance);
    }
    if (manifold_->getNumContacts()) out->refreshContactPoints();
  }

  btScalar calculateTimeOfImpact(btCollisionObject*, btCollisionObject*, const btDispatcherInfo&,
                                 btManifoldResult*) override {
    return 1;  // no time of impact against a plane, as Bullet's convex–plane algorithm
  }

  void getAllContactManifolds(btManifoldArray& manifolds) override {
    if (manifold_) manifolds.push_back(manifold_);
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
  return true;
}

}  // namespace cleave::bullet
