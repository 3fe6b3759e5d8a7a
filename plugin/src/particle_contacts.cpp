#include "particle_contacts.h"

#include <algorithm>

#include <BulletCollision/BroadphaseCollision/btBroadphaseInterface.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>

#include "cleave/bullet/precision.h"
#include "surface_distance.h"

namespace cleave::bullet {

namespace {

// The static and kinematic objects with contact response whose broadphase AABB overlaps a box.
struct Overlaps : btBroadphaseAabbCallback {
  const ContactQuery* query = nullptr;
  std::vector<const btCollisionObject*> found;
  bool process(const btBroadphaseProxy* proxy) override {
    const auto* o = static_cast<const btCollisionObject*>(proxy->m_clientObject);
    if (!o || !o->isStaticOrKinematicObject() || !o->hasContactResponse()) return true;
    if (!hasSurfaceQuery(*o->getCollisionShape())) return true;  // left to Bullet and the proxies
    if (!((proxy->m_collisionFilterGroup & query->collisionMask) && (query->collisionGroup & proxy->m_collisionFilterMask)))
      return true;
    found.push_back(o);
    return true;
  }
};

}  // namespace

void findParticleContacts(btCollisionWorld& world, const Body& body, const std::vector<int>& group, int groupCount,
                          const std::vector<std::uint8_t>& skip, const ContactQuery& query,
                          std::vector<ParticleContact>& out, std::vector<const btCollisionObject*>* objects) {
  const auto x = body.positions();
  const auto v = body.velocities();
  const int n = body.particleCount();
  const double fall = body.settings().gravity.norm() * query.dt;
  std::vector<double> reach(n);
  std::vector<Vec3> lo(groupCount, Vec3::Constant(1e300)), hi(groupCount, Vec3::Constant(-1e300));
  for (int i = 0; i < n; ++i) {
    if (skip[i]) continue;
    reach[i] = (v[i].norm() + fall) * query.dt + query.margin;
    const int g = group[i];
    lo[g] = lo[g].cwiseMin(x[i] - Vec3::Constant(reach[i]));
    hi[g] = hi[g].cwiseMax(x[i] + Vec3::Constant(reach[i]));
  }
  // Per fragment, the objects in its bounds, then each object's particles of that fragment.
  Overlaps overlaps;
  overlaps.query = &query;
  std::vector<std::vector<const btCollisionObject*>> near(groupCount);
  for (int g = 0; g < groupCount; ++g) {
    if (!(lo[g].x() <= hi[g].x())) continue;
    overlaps.found.clear();
    const Vec3 grow = Vec3::Constant(query.watch);
    world.getBroadphase()->aabbTest(toBt(lo[g] - grow), toBt(hi[g] + grow), overlaps);
    std::sort(overlaps.found.begin(), overlaps.found.end(),
              [](const btCollisionObject* a, const btCollisionObject* b) { return a->getWorldArrayIndex() < b->getWorldArrayIndex(); });
    near[g] = overlaps.found;
    if (objects)
      for (const btCollisionObject* o : overlaps.found)
        if (std::find(objects->begin(), objects->end(), o) == objects->end()) objects->push_back(o);
  }
  for (int i = 0; i < n; ++i) {
    if (skip[i]) continue;
    for (const btCollisionObject* o : near[group[i]]) {
      const btTransform& t = o->getWorldTransform();
      const Mat3 r = toMat3(t.getBasis());
      const Vec3 origin = toVec3(t.getOrigin());
      SurfacePoint s;
      if (!nearestSurfacePoint(*o->getCollisionShape(), r.transpose() * (x[i] - origin), reach[i], s)) continue;
      ParticleContact c;
      c.particle = i;
      c.point = r * s.point + origin;
      c.normal = (r * s.normal).normalized();
      c.friction = query.friction * double(o->getFriction());
      c.rolling = query.rolling;
      if (const btRigidBody* b = btRigidBody::upcast(o))
        c.velocity = toVec3(b->getVelocityInLocalPoint(toBt(c.point - toVec3(b->getCenterOfMassPosition()))));
      out.push_back(c);
    }
  }
}

}  // namespace cleave::bullet
