// Shared fixtures of the plugin tests: a Bullet world that owns its rigid bodies, cleave assets, and
// geometric measures (signed distance to a body's surface, state hashes).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include <btBulletDynamicsCommon.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <BulletSoftBody/btSoftRigidDynamicsWorld.h>

#include "cleave/body_asset.h"
#include "cleave/bullet/fracture_body.h"
#include "cleave/mesh_generators.h"

namespace cleave::bullet::test {

// A world (discrete or soft-rigid) and the rigid bodies the test adds; removes them before deletion.
struct TestWorld {
  explicit TestWorld(bool softRigid = false, btVector3 gravity = btVector3(0, -9.81f, 0)) {
    if (softRigid) {
      config = std::make_unique<btSoftBodyRigidBodyCollisionConfiguration>();
    } else {
      config = std::make_unique<btDefaultCollisionConfiguration>();
    }
    dispatcher = std::make_unique<btCollisionDispatcher>(config.get());
    broadphase = std::make_unique<btDbvtBroadphase>();
    solver = std::make_unique<btSequentialImpulseConstraintSolver>();
    if (softRigid) {
      world = std::make_unique<btSoftRigidDynamicsWorld>(dispatcher.get(), broadphase.get(), solver.get(), config.get());
    } else {
      world = std::make_unique<btDiscreteDynamicsWorld>(dispatcher.get(), broadphase.get(), solver.get(), config.get());
    }
    world->setGravity(gravity);
  }
  ~TestWorld() {
    for (auto& b : bodies) world->removeRigidBody(b.get());
  }

  template <class Shape>
  Shape* own(std::unique_ptr<Shape> shape) {
    Shape* s = shape.get();
    shapes.push_back(std::move(shape));
    return s;
  }

  // mass 0: static.
  btRigidBody* addRigid(btCollisionShape* shape, btScalar mass, const btVector3& origin, btScalar restitution = 0,
                        btScalar friction = 0.5f) {
    btVector3 inertia(0, 0, 0);
    if (mass > 0) shape->calculateLocalInertia(mass, inertia);
    btRigidBody::btRigidBodyConstructionInfo info(mass, nullptr, shape, inertia);
    info.m_startWorldTransform.setOrigin(origin);
    info.m_restitution = restitution;
    info.m_friction = friction;
    bodies.push_back(std::make_unique<btRigidBody>(info));
    world->addRigidBody(bodies.back().get());
    return bodies.back().get();
  }

  btRigidBody* addBall(btScalar radius, btScalar mass, const btVector3& origin, btScalar restitution = 0) {
    btRigidBody* b = addRigid(own(std::make_unique<btSphereShape>(radius)), mass, origin, restitution);
    b->setCcdMotionThreshold(0.5f * radius);  // fast impacts: Bullet's CCD on the rigid ball
    b->setCcdSweptSphereRadius(0.8f * radius);
    return b;
  }

  std::unique_ptr<btCollisionConfiguration> config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btBroadphaseInterface> broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::unique_ptr<btDiscreteDynamicsWorld> world;
  std::vector<std::unique_ptr<btTriangleMesh>> meshes;  // declared first: destroyed after the shapes using them
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btRigidBody>> bodies;
};

// 1 m cube, cells³ cubes: (cells+1)³ particles (cells = 6: 343 particles, 1000 kg at 1000 kg/m³).
inline std::shared_ptr<const BodyAsset> boxAsset(double size = 1.0, int cells = 6, int rings = 1) {
  auto mesh = makeBox(Vec3::Constant(size), Eigen::Vector3i::Constant(cells));
  return cookBody(std::move(mesh).value(), CookSettings{.density = 1000, .rings = rings}).value();
}

// Sphere of radius 0.5 m with ≈1.4k particles.
inline std::shared_ptr<const BodyAsset> sphereAsset(int rings = 5, double radius = 0.5, double cellSize = 0.098) {
  auto mesh = makeSphere(radius, cellSize);
  return cookBody(std::move(mesh).value(), CookSettings{.density = 1000, .rings = rings}).value();
}

// The ball_wall scene's wall: brittle, 10 warm-quaternion passes, surfaces off (particle groups are counted).
inline BodySettings brittleWallSettings() {
  BodySettings s;
  s.iterations = 10;
  s.rotationMethod = RotationMethod::WarmQuaternion;
  s.fracture.enabled = true;
  s.fracture.surfaces = false;
  s.fracture.toughness = 0.08;
  s.fracture.deformationLimit = 0.4;
  return s;
}

// Free space: no gravity (the momentum tests).
inline BodySettings weightless() {
  BodySettings s;
  s.gravity = Vec3::Zero();
  return s;
}

// Particle contacts on, sleeping off.
inline BulletCouplingSettings awakeAtParticles() {
  BulletCouplingSettings c;
  c.particleContacts = true;
  c.sleeping = false;
  return c;
}

inline std::unique_ptr<FractureBody> makeBody(std::shared_ptr<const BodyAsset> asset, const btVector3& origin,
                                              const BodySettings& settings = {},
                                              const BulletCouplingSettings& coupling = {}) {
  btTransform t = btTransform::getIdentity();
  t.setOrigin(origin);
  return std::move(FractureBody::create(std::move(asset), settings, coupling, t)).value();
}

inline double rigidKineticEnergy(const btRigidBody& b) {
  const btVector3 w = b.getAngularVelocity();
  const btVector3 iw = b.getInvInertiaTensorWorld().inverse() * w;
  return 0.5 * double(1 / b.getInvMass()) * double(b.getLinearVelocity().length2()) + 0.5 * double(w.dot(iw));
}

inline double closestOnTriangleDistance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  // Ericson, Real-Time Collision Detection §5.1.5 (closest point on triangle by Voronoi regions).
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double denom = 1 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

// Signed distance from p to the body's boundary surface (negative inside), using the winding number.
inline double signedSurfaceDistance(const FractureBody& body, const Vec3& p) {
  const auto x = body.positions();
  double d = 1e300, winding = 0;
  for (const Tri& f : body.body().asset().mesh.boundaryFaces) {
    const Vec3 a = x[f[0]] - p, b = x[f[1]] - p, c = x[f[2]] - p;
    d = std::min(d, closestOnTriangleDistance(Vec3::Zero(), a, b, c));
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double num = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    winding += 2 * std::atan2(num, den);  // Van Oosterom & Strackee solid angle
  }
  const bool inside = std::abs(winding) > 2 * M_PI;  // |winding| ≈ 4π inside, ≈ 0 outside
  return inside ? -d : d;
}

inline void fnv(std::uint64_t& h, const void* data, std::size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
}

inline std::uint64_t sceneHash(const FractureBody& body, const std::vector<const btRigidBody*>& rigids) {
  std::uint64_t h = 1469598103934665603ull;
  for (const Vec3& x : body.positions()) fnv(h, x.data(), sizeof(double) * 3);
  for (const btRigidBody* b : rigids) {
    btTransform t = b->getWorldTransform();
    btScalar m[16];
    t.getOpenGLMatrix(m);
    fnv(h, m, sizeof(m));
  }
  return h;
}

inline double maxParticleSpeed(const FractureBody& body) {
  double s = 0;
  for (const Vec3& v : body.body().velocities()) s = std::max(s, v.norm());
  return s;
}

}  // namespace cleave::bullet::test
