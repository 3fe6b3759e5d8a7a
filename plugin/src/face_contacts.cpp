#include "face_contacts.h"

#include <algorithm>
#include <cmath>

#include <BulletCollision/CollisionShapes/btConvexShape.h>

#include "cleave/bullet/precision.h"
#include "surface_distance.h"
#include "triangle_closest_point.h"

namespace cleave::bullet {

namespace {

// A triangle's point this close to a particle (in weight) is that particle's (its own contact serves).
constexpr double kAtVertex = 1e-3;

}  // namespace

void appendFaceContacts(const Body& body, const std::vector<int>& group, const std::vector<std::uint8_t>& skip,
                        const std::vector<btRigidBody*>& near, const ContactQuery& query,
                        const std::vector<std::pair<const btRigidBody*, int>>& kept,
                        std::vector<ParticleContact>& out, std::vector<btRigidBody*>& movers, std::vector<int>& faceOf) {
  faceOf.clear();
  // Compounds and meshes meet the particles only: without a convex body near there is nothing to do.
  if (std::none_of(near.begin(), near.end(), [](const btRigidBody* b) { return b->getCollisionShape()->isConvex(); }))
    return;
  const auto x = body.positions();
  const auto v = body.velocities();
  const double fall = body.settings().gravity.norm() * query.dt;
  const std::vector<Tri>& faces = body.asset().mesh.boundaryFaces;
  int face = 0;
  for (const ParticleContact& c : out) face = std::max(face, c.face + 1);
  // Particles against a static or kinematic object: a face contact there would squeeze them between it and
  // the body (conflicting pushes that add energy), so the body meets them at the particles only.
  std::vector<std::uint8_t> held(x.size());
  for (std::size_t k = 0; k < out.size(); ++k)
    if (!movers[k]) held[std::size_t(out[k].particle)] = 1;
  for (btRigidBody* b : near) {
    const btCollisionShape& shape = *b->getCollisionShape();
    if (!shape.isConvex()) continue;  // compounds and meshes: their particle contacts only
    const std::size_t first = out.size();
    int others = 0;  // the body's contacts so far
    for (std::size_t k = 0; k < first; ++k) others += movers[k] == b;
    const btTransform& t = b->getWorldTransform();
    const Mat3 r = toMat3(t.getBasis());
    const Vec3 origin = toVec3(t.getOrigin()), velocity = toVec3(b->getLinearVelocity());
    const Vec3 com = toVec3(b->getCenterOfMassPosition());
    const Mat3 inverseInertia = toMat3(b->getInvInertiaTensorWorld());
    btVector3 localCentre;
    btScalar radius = 0;
    shape.getBoundingSphere(localCentre, radius);
    const Vec3 centre = r * toVec3(localCentre) + origin;
    const Vec3 start = centre - query.dt * velocity;  // where the centre was at the step's start
    const double travel = velocity.norm() * query.dt;
    int count = 0;
    for (int fi = 0; fi < int(faces.size()); ++fi) {
      const Tri& f = faces[std::size_t(fi)];
      const int i0 = f[0], i1 = f[1], i2 = f[2];
      if (skip[i0] || skip[i1] || skip[i2] || group[i0] != group[i1] || group[i0] != group[i2]) continue;
      if (held[i0] || held[i1] || held[i2]) continue;
      double reach = 0;
      for (const int i : f) reach = std::max(reach, (v[i].norm() + fall) * query.dt);
      reach += query.margin + travel;
      const Vec3 lo = x[i0].cwiseMin(x[i1]).cwiseMin(x[i2]), hi = x[i0].cwiseMax(x[i1]).cwiseMax(x[i2]);
      const double wide = double(radius) + reach;
      if (((centre.array() + wide) < lo.array()).any() || ((centre.array() - wide) > hi.array()).any()) continue;
      const Vec3 normal = (x[i1] - x[i0]).cross(x[i2] - x[i0]);  // outward (the boundary's orientation)
      if (!(normal.squaredNorm() > 0)) continue;
      const Vec3 nf = normal.normalized();
      const Vec3 w = closestTriangleWeights(centre, x[i0], x[i1], x[i2]);
      if (w.maxCoeff() > 1 - kAtVertex) continue;  // at a particle: its own contact serves
      const Vec3 q = w[0] * x[i0] + w[1] * x[i1] + w[2] * x[i2];
      // It started behind the triangle's plane (the other side's), unless this face pushed it last step.
      const bool keptSide = std::binary_search(kept.begin(), kept.end(), std::pair<const btRigidBody*, int>(b, fi));
      if (!(nf.dot(start - q) > 0) && !keptSide) continue;
      SurfacePoint s;
      if (!nearestSurfacePoint(shape, r.transpose() * (q - origin), reach, s)) continue;
      // Outside: its nearest surface point and normal there, which must face the triangle. Inside: out along
      // the triangle's normal by the depth (its nearest way out may run along the triangle and open it).
      // Passed (a kept face, the centre now behind its plane): held beyond the body's support point along −nf,
      // so the ball that came from outside stays outside (it no longer slips in between the particles).
      Vec3 point, n;
      if (keptSide && !(nf.dot(centre - q) > 0)) {
        n = -nf;
        point = r * toVec3(static_cast<const btConvexShape&>(shape).localGetSupportingVertex(toBt(r.transpose() * n))) + origin;
      } else if (s.distance >= 0) {
        point = r * s.point + origin;
        n = (r * s.normal).normalized();
        if (!(n.dot(nf) < 0)) continue;
      } else {
        n = -nf;
        point = q - s.distance * n;
      }
      const Vec3 arm = point - com;
      const Vec3 rn = arm.cross(n);
      ParticleContact c;
      c.point = point;
      c.normal = n;
      c.velocity = toVec3(b->getVelocityInLocalPoint(toBt(arm)));
      c.friction = query.friction * double(b->getFriction());
      c.rolling = 0;
      // 1/M + (r×n)ᵀI⁻¹(r×n): the body's inverse mass along n at the point (Müller et al. 2020, eq. 2).
      c.obstacleInverseMass = double(b->getInvMass()) + rn.dot(inverseInertia * rn);
      c.face = face++;
      faceOf.push_back(fi);
      for (int j = 0; j < 3; ++j) {
        c.particle = f[std::size_t(j)];
        c.weight = w[j];
        out.push_back(c);
        movers.push_back(b);
      }
      ++count;
    }
    for (std::size_t k = first; k < out.size(); ++k) out[k].obstacleInverseMass *= double(std::max(1, others + count));
  }
}

}  // namespace cleave::bullet
