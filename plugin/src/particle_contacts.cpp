#include "particle_contacts.h"

#include <algorithm>
#include <cmath>
#include <typeinfo>

#include <BulletCollision/BroadphaseCollision/btBroadphaseInterface.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>

#include "cleave/bullet/precision.h"
#include "surface_distance.h"

namespace cleave::bullet {

namespace {

// The objects with contact response whose broadphase AABB overlaps a fragment's box: static and kinematic
// ones, and dynamic rigid bodies the fragment meets at its particles (meetsAtParticles).
struct Overlaps : btBroadphaseAabbCallback {
  const ContactQuery* query = nullptr;
  int fragment = -1;  // the querying fragment
  std::vector<const btCollisionObject*> found;
  bool process(const btBroadphaseProxy* proxy) override {
    const auto* o = static_cast<const btCollisionObject*>(proxy->m_clientObject);
    if (!o || !o->hasContactResponse() || !meetsAtParticles(*o, query->self, fragment, query->fragmentOrder)) return true;
    if (!o->isStaticOrKinematicObject() && !btRigidBody::upcast(o)) return true;  // soft bodies, ghosts
    if (!hasSurfaceQuery(*o->getCollisionShape())) return true;  // left to Bullet and the proxies
    if (!((proxy->m_collisionFilterGroup & query->collisionMask) && (query->collisionGroup & proxy->m_collisionFilterMask)))
      return true;
    found.push_back(o);
    return true;
  }
};

// A moving body's surface point where a particle's path relative to it, over the step, enters it (in the
// body's frame at the step's end, which Bullet has already moved it to): from q0 (the path's start relative
// to the body's start pose) to q1 (its end relative to the end pose), in samples at most `spacing` apart. So a particle a fast body
// passed within the step is pushed back in front of it; a path that starts inside keeps the surface point
// nearest its start. False if the path stays outside or is shorter than `spacing` (then the nearest point
// at the end serves). lo, hi: the shape's bounds in its frame (a sample inside the shape lies in them).
bool sweptEntry(const btCollisionShape& shape, const Vec3& q0, const Vec3& q1, double spacing, bool coreDistance,
                const Vec3& lo, const Vec3& hi, SurfacePoint& out) {
  const Vec3 d = q1 - q0;
  const double length = d.norm();
  if (!(length > spacing)) return false;
  btVector3 centre;
  btScalar radius;
  shape.getBoundingSphere(centre, radius);
  const Vec3 c = toVec3(centre);
  const double t = std::clamp((c - q0).dot(d) / (length * length), 0.0, 1.0);
  if ((q0 + t * d - c).norm() > double(radius) + spacing) return false;  // passes wide of it
  const int samples = int(std::min(4096.0, std::ceil(length / spacing)));
  // Only a sample inside the shape makes an entry, and outside its core the distance is exact: with no
  // sample in its bounds there is none to find (fragments of one body, EPA on both sides, ask every sample).
  if (coreDistance) {
    bool inBounds = false;
    for (int k = 0; k <= samples && !inBounds; ++k) {
      const Vec3 q = q0 + d * (double(k) / samples);
      inBounds = (q.array() >= lo.array()).all() && (q.array() <= hi.array()).all();
    }
    if (!inBounds) return false;
  }
  bool outside = false, haveLast = false;
  SurfacePoint last;
  for (int k = 0; k <= samples; ++k) {
    SurfacePoint sp;
    const bool near = nearestSurfacePoint(shape, q0 + d * (double(k) / samples), spacing, sp, coreDistance);
    if (near && sp.distance < 0) {
      // Inside from the start (it touched at the end of the last step): the side it was on then.
      out = outside && haveLast ? last : sp;
      out.distance = 0;
      return true;
    }
    if (near) last = sp, haveLast = true;
    outside = outside || near || k == 0;
  }
  return false;
}

// m: a shape's bounds are grown by this before a particle is left out by them (surface queries may
// place the surface a little outside, e.g. 0.1 mm for triangle meshes).
constexpr double kBoundsSlack = 0.01;
// m: the same for a convex shape (or a compound of them) queried with the exact distance outside its core,
// whose surface points lie in its bounds but for the float rounding of Bullet's bounds (EPA, which is not
// exact, only answers inside the core, so inside the bounds). A moving proxy's bounds grown by
// kBoundsSlack let every particle within 1 cm of them through to the sweep and GJK. Plus
// kExactBoundsRelativeSlack × the bounds' largest coordinate, as float rounding grows with the shape.
constexpr double kExactBoundsSlack = 1e-5;
constexpr double kExactBoundsRelativeSlack = 1e-6;

// Whether a shape's surface queries outside its core are exact (convex shapes; compounds of them).
bool exactOutside(const btCollisionShape& shape) {
  if (shape.isConvex()) return true;
  if (shape.getShapeType() != COMPOUND_SHAPE_PROXYTYPE) return false;
  const auto& c = static_cast<const btCompoundShape&>(shape);
  for (int k = 0; k < c.getNumChildShapes(); ++k)
    if (!exactOutside(*c.getChildShape(k))) return false;
  return true;
}

NearObject nearObject(btCollisionWorld& world, const btCollisionObject& o, double dt, std::uint64_t self,
                      const Vec3& toward) {
  NearObject no;
  no.object = &o;
  no.own = ownedBy(o, self);
  const btTransform& t = o.getWorldTransform();
  no.r = toMat3(t.getBasis());
  no.origin = toVec3(t.getOrigin());
  btVector3 lo, hi;
  o.getCollisionShape()->getAabb(t, lo, hi);
  no.lo = toVec3(lo) - Vec3::Constant(kBoundsSlack);
  no.hi = toVec3(hi) + Vec3::Constant(kBoundsSlack);
  no.rigid = btRigidBody::upcast(&o);
  if (o.getCollisionShape()->getShapeType() == STATIC_PLANE_PROXYTYPE) {
    const auto& plane = static_cast<const btStaticPlaneShape&>(*o.getCollisionShape());
    no.plane = true;
    no.planeNormal = no.r * toVec3(plane.getPlaneNormal()).normalized();
    no.planeOffset = no.planeNormal.dot(no.origin) + double(plane.getPlaneConstant());
    no.planeLocalNormal = toVec3(plane.getPlaneNormal()).normalized();
    no.planeConstant = double(plane.getPlaneConstant());
    no.planeContactNormal = (no.r * no.planeLocalNormal).normalized();
  }
  if (no.rigid && !no.rigid->isStaticObject() && dt > 0) {
    no.moving = no.rigid;
    btVector3 centre;
    btScalar radius = 0;
    o.getCollisionShape()->getBoundingSphere(centre, radius);
    no.radius = double(radius);
    const Vec3 turned = toVec3(no.rigid->getAngularVelocity()) * dt;  // the turn over the step, undone for its start
    no.startR = turned.norm() > 0 ? Mat3(Eigen::AngleAxisd(-turned.norm(), turned.normalized()) * no.r) : no.r;
    no.startOrigin = no.origin - dt * toVec3(no.rigid->getLinearVelocity());
    o.getCollisionShape()->getAabb(btTransform::getIdentity(), lo, hi);
    // Another fragment's proxy is asked by EPA on both sides (surface_distance.h): the wide slack.
    const double size = std::max(toVec3(lo).cwiseAbs().maxCoeff(), toVec3(hi).cwiseAbs().maxCoeff());
    const double slack = !no.own && exactOutside(*o.getCollisionShape())
                             ? kExactBoundsSlack + kExactBoundsRelativeSlack * size
                             : kBoundsSlack;
    no.localLo = toVec3(lo) - Vec3::Constant(slack);
    no.localHi = toVec3(hi) + Vec3::Constant(slack);
    const Vec3 m = no.r.transpose() * (toward - no.origin);  // toward the fragment's centre, in its frame
    if (m.norm() > 0) {
      const Vec3 u = m.normalized(), mid = 0.5 * (no.localLo + no.localHi), half = 0.5 * (no.localHi - no.localLo);
      no.facing = true;
      no.side = u.dot(mid) + u.cwiseAbs().dot(half);  // the bounds' support along u
      no.endNormal = no.r * u;
      no.endOffset = no.endNormal.dot(no.origin);
      no.startNormal = no.startR * u;
      no.startOffset = no.startNormal.dot(no.startOrigin);
    }
  }
  if (no.rigid && !no.rigid->isStaticOrKinematicObject() && no.rigid->getInvMass() > 0) {
    no.mover = btRigidBody::upcast(world.getCollisionObjectArray()[o.getWorldArrayIndex()]);
    no.inverseInertia = toMat3(no.rigid->getInvInertiaTensorWorld());
  }
  return no;
}

// The lowest value of n·x over the box [lo, hi] (at its corner lowest along n).
double lowestAlong(const Vec3& n, const Vec3& lo, const Vec3& hi) {
  Vec3 corner;
  for (int a = 0; a < 3; ++a) corner[a] = n[a] >= 0 ? lo[a] : hi[a];
  return n.dot(corner);
}

// False when no particle of a fragment can pass the particle loop's own tests below for this object: they
// would leave out each of them. Its particles, each grown by its reach (at most `farthest`), lie in
// [lo, hi], so for a unit n, n·x − reach ≥ lowestAlong(n) for each (1e-6 m more for rounding). A plane
// (unbounded bounds: the broadphase gives it to every fragment) beyond that box; a still body whose bounds
// it misses; a moving body whose facing plane, at the step's end and start, the box lies beyond by the
// loop's growth (its max(r, spacing) ≤ max(reach, 1 mm), and a prediction is within reach − margin of x).
bool meetsSomeParticle(const NearObject& no, const Vec3& lo, const Vec3& hi, double farthest) {
  if (no.plane) return !(lowestAlong(no.planeNormal, lo, hi) - no.planeOffset > kBoundsSlack + 1e-6);
  if (no.moving) {
    if (!no.facing) return true;
    const double growth = no.side + std::max(farthest, 1e-3) + 2e-6;
    return !(lowestAlong(no.endNormal, lo, hi) - no.endOffset > growth &&
             lowestAlong(no.startNormal, lo, hi) - no.startOffset > growth);
  }
  return !((hi.array() < no.lo.array()).any() || (lo.array() > no.hi.array()).any());
}

// The object as a cleave body's own rigid body, else null. OwnedRigidBody is final, so its exact type
// decides (a type_info comparison; dynamic_cast's hierarchy walk was 2 % of the pile's query).
const OwnedRigidBody* asOwned(const btCollisionObject& object) {
  return typeid(object) == typeid(OwnedRigidBody) ? static_cast<const OwnedRigidBody*>(&object) : nullptr;
}

}  // namespace

bool meetsAtParticles(const btCollisionObject& object, std::uint64_t self, int fragment, const std::vector<int>& order) {
  const OwnedRigidBody* owned = asOwned(object);
  if (!owned) return true;
  // Of one body: the earlier fragment's particles against the later one's proxy (one side per pair).
  if (owned->ownerSerial == self) {
    if (!owned->isProxy || fragment < 0 || owned->fragment == fragment) return false;
    const int other = owned->fragment;
    const bool ordered = std::size_t(std::max(fragment, other)) < order.size();
    return ordered ? order[std::size_t(fragment)] < order[std::size_t(other)] : fragment < other;
  }
  return !owned->isProxy || self < owned->ownerSerial;
}

bool ownedBy(const btCollisionObject& object, std::uint64_t self) {
  const OwnedRigidBody* owned = asOwned(object);
  return owned && owned->ownerSerial == self;
}

void findParticleContacts(btCollisionWorld& world, const Body& body, const std::vector<int>& group, int groupCount,
                          const std::vector<std::uint8_t>& skip, const ContactQuery& query,
                          std::vector<ParticleContact>& out, std::vector<btRigidBody*>& movers,
                          ContactScratch& scratch, std::vector<const btCollisionObject*>* objects) {
  const std::size_t first = out.size();
  movers.resize(first);
  std::vector<std::uint8_t>& touching = scratch.touching;
  std::vector<double>& reach = scratch.reach;
  std::vector<Vec3>&lo = scratch.lo, &hi = scratch.hi;
  std::vector<NearObject>& near = scratch.near;
  std::vector<int>& nearOffsets = scratch.nearOffsets;
  std::vector<std::pair<const btRigidBody*, int>>& counts = scratch.counts;
  touching.clear();
  const auto x = body.positions();
  const auto v = body.velocities();
  const int n = body.particleCount();
  const Vec3 gravity = body.settings().gravity;
  const double fall = gravity.norm() * query.dt;
  reach.assign(std::size_t(n), 0.0);
  lo.assign(std::size_t(groupCount), Vec3::Constant(1e300));
  hi.assign(std::size_t(groupCount), Vec3::Constant(-1e300));
  std::vector<double>& farthest = scratch.farthest;
  farthest.assign(std::size_t(groupCount), 0.0);
  // A run of one fragment's particles (they are mostly contiguous) grows its bounds in locals.
  for (int i = 0; i < n;) {
    const int g = group[i];
    Vec3 l = lo[g], h = hi[g];
    double f = farthest[g];
    for (; i < n && group[i] == g; ++i) {
      if (skip[i]) continue;
      const double ri = (v[i].norm() + fall) * query.dt + query.margin;
      reach[i] = ri;
      l = l.cwiseMin(x[i] - Vec3::Constant(ri));
      h = h.cwiseMax(x[i] + Vec3::Constant(ri));
      f = std::max(f, ri);
    }
    lo[g] = l, hi[g] = h, farthest[g] = f;
  }
  // Per fragment, the objects in its bounds, then each object's particles of that fragment.
  Overlaps overlaps;
  overlaps.query = &query;
  near.clear();
  nearOffsets.assign(1, 0);
  for (int g = 0; g < groupCount; ++g, nearOffsets.push_back(int(near.size()))) {
    if (!(lo[g].x() <= hi[g].x())) continue;
    overlaps.found.clear();
    overlaps.fragment = g;
    const Vec3 grow = Vec3::Constant(query.watch);
    world.getBroadphase()->aabbTest(toBt(lo[g] - grow), toBt(hi[g] + grow), overlaps);
    std::sort(overlaps.found.begin(), overlaps.found.end(),
              [](const btCollisionObject* a, const btCollisionObject* b) { return a->getWorldArrayIndex() < b->getWorldArrayIndex(); });
    for (const btCollisionObject* o : overlaps.found) {
      NearObject no = nearObject(world, *o, query.dt, query.self, 0.5 * (lo[g] + hi[g]));
      if (!meetsSomeParticle(no, lo[g], hi[g], farthest[g])) continue;
      near.push_back(no);
    }
    if (objects)
      for (const btCollisionObject* o : overlaps.found)
        if (std::find(objects->begin(), objects->end(), o) == objects->end()) objects->push_back(o);
  }
  for (int i = 0; i < n; ++i) {
    if (skip[i]) continue;
    const NearObject* const nearBegin = near.data() + nearOffsets[std::size_t(group[i])];
    const NearObject* const nearEnd = near.data() + nearOffsets[std::size_t(group[i]) + 1];
    if (nearBegin == nearEnd) continue;
    const Vec3 predicted = x[i] + query.dt * (v[i] + query.dt * gravity);
    int held = -1;  // zero inverse mass (read when first needed): only a dynamic body can give way to it
    for (const NearObject* p = nearBegin; p != nearEnd; ++p) {
      const NearObject& no = *p;
      const btCollisionObject* o = no.object;
      // A plane is met within reach of it (its bounds are unbounded); the query then asks it in its own frame.
      if (no.plane && no.planeNormal.dot(x[i]) - no.planeOffset > reach[i] + kBoundsSlack) continue;
      // A body that does not move is met only within reach of its bounds (which hold its shape).
      if (!no.moving && ((x[i] + Vec3::Constant(reach[i])).array() < no.lo.array()).any()) continue;
      if (!no.moving && ((x[i] - Vec3::Constant(reach[i])).array() > no.hi.array()).any()) continue;
      // (After the culls: most pairs with the ground plane end at its cull, and this is a call into Body.)
      if (!no.mover && (held < 0 ? (held = body.isHeld(i)) : held)) continue;
      // Another fragment's proxy moves with the particles around it: its reach is their relative travel (a
      // fragment broken off at 100 m/s would otherwise ask the convex query metres deep, where EPA is wrong).
      const double r = no.own ? std::min(reach[i], (no.rigid->getVelocityInLocalPoint(toBt(x[i] - toVec3(no.rigid->getCenterOfMassPosition()))) -
                                                    toBt(v[i])).length() * query.dt + fall * query.dt + query.margin)
                              : reach[i];
      // It is where the step ends (Bullet moved it there): met within that reach of its bounds there.
      if (no.own && (((predicted + Vec3::Constant(r)).array() < no.lo.array()).any() ||
                     ((predicted - Vec3::Constant(r)).array() > no.hi.array()).any()))
        continue;
      SurfacePoint s;
      bool swept = false;
      if (no.moving) {
        // A moving body: first the path it swept over the step (samples a quarter of its bounding radius apart).
        const double spacing = std::max(1e-3, std::min(r, 0.25 * no.radius));
        // The particle, its path's start and its predicted end all beyond the bounds' plane facing the fragment
        // by its growth (1e-6 m for the rounding of the planes' world forms): neither query can find it.
        const double beyond = no.side + std::max(r, spacing) + 1e-6;
        if (no.facing && no.endNormal.dot(x[i]) - no.endOffset > beyond &&
            no.endNormal.dot(predicted) - no.endOffset > beyond && no.startNormal.dot(x[i]) - no.startOffset > beyond)
          continue;
        const Vec3 local = no.r.transpose() * (x[i] - no.origin);
        const Vec3 q0 = no.startR.transpose() * (x[i] - no.startOrigin);
        const Vec3 q1 = no.r.transpose() * (predicted - no.origin);
        // Neither the path nor the particle comes within reach of its bounds: neither query can find it.
        const Vec3 grow = Vec3::Constant(std::max(r, spacing));
        const Vec3 pathLo = q0.cwiseMin(q1).cwiseMin(local) - grow, pathHi = q0.cwiseMax(q1).cwiseMax(local) + grow;
        if ((pathHi.array() < no.localLo.array()).any() || (pathLo.array() > no.localHi.array()).any()) continue;
        swept = sweptEntry(*o->getCollisionShape(), q0, q1, spacing, !no.own, no.localLo, no.localHi, s);
        if (!swept && !nearestSurfacePoint(*o->getCollisionShape(), local, r, s, !no.own)) continue;
      } else if (no.plane) {  // its normal and constant read once per query
        if (!planeSurfacePoint(no.planeLocalNormal, no.planeConstant, no.r.transpose() * (x[i] - no.origin), r, s)) continue;
      } else if (!nearestSurfacePoint(*o->getCollisionShape(), no.r.transpose() * (x[i] - no.origin), r, s, !no.own)) {
        continue;
      }
      ParticleContact c;
      c.particle = i;
      c.point = no.r * s.point + no.origin;
      c.normal = no.plane && !no.moving ? no.planeContactNormal : Vec3((no.r * s.normal).normalized());
      c.friction = query.friction * double(o->getFriction());
      c.rolling = query.rolling;
      if (const btRigidBody* b = no.rigid) {
        const Vec3 arm = c.point - toVec3(b->getCenterOfMassPosition());
        c.velocity = toVec3(b->getVelocityInLocalPoint(toBt(arm)));
        if (no.mover) {
          // 1/M + (r×n)ᵀI⁻¹(r×n): the body's inverse mass along n at the point (Müller et al. 2020, eq. 2).
          const Vec3 rn = arm.cross(c.normal);
          c.obstacleInverseMass = double(b->getInvMass()) + rn.dot(no.inverseInertia * rn);
          c.rolling = 0;  // its torque would have no opposite on the body: momentum would be lost
          // Counted for the split when it touches or can within the step (its travel, without the margin).
          touching.push_back(s.distance <= r - query.margin);
        }
      }
      if (!no.mover) touching.push_back(0);
      out.push_back(c);
      movers.push_back(no.mover);
    }
  }
  // Mass splitting: each of a body's touching contacts counts on its share of the body's give.
  counts.clear();
  for (std::size_t k = first; k < out.size(); ++k) {
    if (!movers[k] || !touching[k - first]) continue;
    auto it = std::find_if(counts.begin(), counts.end(), [&](const auto& e) { return e.first == movers[k]; });
    if (it == counts.end()) counts.emplace_back(movers[k], 1);
    else ++it->second;
  }
  for (std::size_t k = first; k < out.size(); ++k) {
    if (!movers[k]) continue;
    auto it = std::find_if(counts.begin(), counts.end(), [&](const auto& e) { return e.first == movers[k]; });
    if (it != counts.end()) out[k].obstacleInverseMass *= double(it->second);
  }
}

}  // namespace cleave::bullet
