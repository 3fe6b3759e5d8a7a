#include "compression_lock.h"

#include <algorithm>

#include <BulletCollision/CollisionShapes/btConvexShape.h>
#include <Eigen/Cholesky>

#include "cleave/bullet/precision.h"
#include "cleave/rotation.h"

namespace cleave::bullet {

namespace {

struct Pair {
  btRigidBody* body = nullptr;
  int group = -1;
  Vec3 normal = Vec3::Zero();  // Σ n_k
  Vec3 point = Vec3::Zero();   // Σ a_k
  std::vector<int> contacts;
};

Mat3 crossMatrix(const Vec3& u) {
  Mat3 c;
  c << 0, -u.z(), u.y(), u.z(), 0, -u.x(), -u.y(), u.x(), 0;
  return c;
}

// A fragment's free particles: mass, centres (now and at rest), momenta, inertia and best-fit rotation.
struct Fragment {
  double mass = 0;
  Vec3 centre = Vec3::Zero(), restCentre = Vec3::Zero(), velocity = Vec3::Zero(), spin = Vec3::Zero();
  Vec3 angular = Vec3::Zero();  // N·m·s about the centre
  Mat3 inverse = Mat3::Zero();  // its inverse inertia
  Mat3 turn = Mat3::Identity();
};

bool measure(const Body& body, const std::vector<int>& group, int g, Fragment& f) {
  const std::span<const Vec3> x = body.positions(), v = body.velocities();
  const std::span<const double> m = body.masses();
  const std::vector<Vec3>& rest = body.asset().mesh.rest;
  Vec3 momentum = Vec3::Zero();
  for (int i = 0; i < body.particleCount(); ++i) {
    if (group[std::size_t(i)] != g) continue;
    if (body.isHeld(i)) return false;  // held in place: a support, not locked to the body
    f.mass += m[i], f.centre += m[i] * x[i], f.restCentre += m[i] * rest[std::size_t(i)], momentum += m[i] * v[i];
  }
  if (!(f.mass > 0)) return false;
  f.centre /= f.mass;
  f.restCentre /= f.mass;
  f.velocity = momentum / f.mass;
  Mat3 inertia = Mat3::Zero(), apq = Mat3::Zero();
  for (int i = 0; i < body.particleCount(); ++i) {
    if (group[std::size_t(i)] != g) continue;
    const Vec3 d = x[i] - f.centre;
    inertia.noalias() += m[i] * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
    apq.noalias() += (m[i] * d) * (rest[std::size_t(i)] - f.restCentre).transpose();
    f.angular += m[i] * d.cross(v[i]);
  }
  const Eigen::LDLT<Mat3> solve(inertia);
  if (solve.info() != Eigen::Success || !solve.isPositive() || !(inertia.determinant() > 0)) return false;
  f.inverse = solve.solve(Mat3::Identity());
  f.spin = f.inverse * f.angular;
  f.turn = rotationBySvd(apq);
  return true;
}

}  // namespace

std::vector<CompressionLock> compressionLocks(const Body& body, const std::vector<int>& group,
                                              std::span<const ParticleContact> contacts,
                                              std::span<btRigidBody* const> movers, double lock, double h,
                                              std::vector<Vec3>& change) {
  std::vector<CompressionLock> locks;
  change.assign(std::size_t(body.particleCount()), Vec3::Zero());
  if (!(lock > 0)) return locks;
  std::vector<Pair> pairs;
  for (std::size_t k = 0; k < contacts.size(); ++k) {
    btRigidBody* b = movers[k];
    if (!b) continue;
    const int g = group[std::size_t(contacts[k].particle)];
    auto at = std::find_if(pairs.begin(), pairs.end(), [&](const Pair& p) { return p.body == b && p.group == g; });
    if (at == pairs.end()) {
      pairs.emplace_back();
      at = pairs.end() - 1;
      at->body = b;
      at->group = g;
    }
    at->normal += contacts[k].normal;
    at->point += contacts[k].point;
    at->contacts.push_back(int(k));
  }
  const std::span<const Vec3> x = body.positions(), v = body.velocities();
  const std::span<const double> m = body.masses();
  const std::vector<Vec3>& rest = body.asset().mesh.rest;
  for (const Pair& pair : pairs) {
    btRigidBody& b = *pair.body;
    const auto* convex = dynamic_cast<const btConvexShape*>(b.getCollisionShape());
    if (!convex || !(pair.normal.norm() > 0)) continue;
    const Vec3 n = pair.normal.normalized(), a = pair.point / double(pair.contacts.size());
    // The body's depth along n: from its centre of mass to its support point.
    const btTransform& t = b.getWorldTransform();
    const Mat3 r = toMat3(t.getBasis());
    const Vec3 com = toVec3(b.getCenterOfMassPosition());
    const Vec3 support = r * toVec3(convex->localGetSupportingVertex(toBt(r.transpose() * n))) + toVec3(t.getOrigin());
    const double depth = n.dot(support - com);
    if (!(depth > 0)) continue;
    Fragment f;
    if (!measure(body, group, pair.group, f)) continue;
    std::vector<double> dent(pair.contacts.size());
    double deepest = 0;
    for (std::size_t q = 0; q < pair.contacts.size(); ++q) {
      const ParticleContact& c = contacts[std::size_t(pair.contacts[q])];
      const Vec3 fit = f.centre + f.turn * (rest[std::size_t(c.particle)] - f.restCentre);
      dent[q] = c.normal.dot(x[c.particle] - fit);
      deepest = std::max(deepest, dent[q]);
    }
    if (!(deepest >= lock * depth)) continue;
    // The dented particles: each stops moving on into the fragment relative to its rigid motion (which the
    // impulses leave unchanged); the fragment's rigid share accumulates in rigidV, rigidW.
    Vec3 rigidV = Vec3::Zero(), rigidW = Vec3::Zero();
    for (std::size_t q = 0; q < pair.contacts.size(); ++q) {
      if (!(dent[q] >= lock * depth)) continue;
      const ParticleContact& c = contacts[std::size_t(pair.contacts[q])];
      const int i = c.particle;
      const Vec3 ri = x[i] - f.centre;
      const Vec3 now = v[i] + change[std::size_t(i)] + rigidV + rigidW.cross(ri);
      const double u = c.normal.dot(now - f.velocity - f.spin.cross(ri));
      const Vec3 rn = ri.cross(c.normal);
      const double w = 1.0 / m[i] - 1.0 / f.mass - rn.dot(f.inverse * rn);
      if (!(u > 0) || !(w > 0)) continue;
      const double lambda = u / w;
      change[std::size_t(i)] -= (lambda / m[i]) * c.normal;
      rigidV += (lambda / f.mass) * c.normal;
      rigidW += lambda * (f.inverse * rn);
    }
    for (int i = 0; i < body.particleCount(); ++i)
      if (group[std::size_t(i)] == pair.group) change[std::size_t(i)] += rigidV + rigidW.cross(x[i] - f.centre);
    // The body against the fragment's rigid motion at a. The impulse acts at the step's start, where the
    // particles are: the body's arm is from its centre there (Bullet has moved it on by h·v already), so its
    // angular momentum changes by −a×J as the fragment's by a×J.
    const Vec3 vb0 = toVec3(b.getLinearVelocity());
    const Vec3 rf = a - f.centre, rb = a - (com - h * vb0);
    const Vec3 relative = vb0 + toVec3(b.getAngularVelocity()).cross(rb) - (f.velocity + f.spin.cross(rf));
    if (!(n.dot(relative) > 0)) continue;
    const Mat3 bodyInverse = toVec3(b.getAngularFactor()).asDiagonal() * toMat3(b.getInvInertiaTensorWorld());
    const Mat3 k = (double(b.getInvMass()) + 1.0 / f.mass) * Mat3::Identity() -
                   crossMatrix(rb) * bodyInverse * crossMatrix(rb) - crossMatrix(rf) * f.inverse * crossMatrix(rf);
    const Eigen::LDLT<Mat3> solveK(k);
    if (solveK.info() != Eigen::Success || !solveK.isPositive()) continue;
    const Vec3 j = solveK.solve(relative);  // N·s, on the fragment; the body gets −j
    CompressionLock l;
    l.body = pair.body;
    l.group = pair.group;
    l.bodyLinear = toVec3(b.getLinearFactor()).cwiseProduct(-j) * double(b.getInvMass());
    l.bodyAngular = bodyInverse * rb.cross(-j);
    l.linear = j / f.mass;
    l.spin = f.inverse * rf.cross(j);
    l.centre = f.centre;
    locks.push_back(l);
  }
  return locks;
}

}  // namespace cleave::bullet
