#include "cleave/bullet/fracture_body.h"
#include "cleave/bullet/fracture_body_group.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>

#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <LinearMath/btTransformUtil.h>

#include "cleave/rotation.h"
#include "compression_lock.h"
#include "face_contacts.h"
#include "hull_plane_contacts.h"
#include "particle_contacts.h"
#include "rigid_mass.h"

namespace cleave::bullet {

Result<std::unique_ptr<FractureBody>> FractureBody::create(std::shared_ptr<const BodyAsset> asset,
                                                           const BodySettings& bodySettings,
                                                           const BulletCouplingSettings& coupling,
                                                           const btTransform& transform) {
  if (const Result<void> valid = validateCouplingSettings(coupling); !valid)
    return Error{"FractureBody::create: " + valid.error()};
  // A float basis is orthonormal only to ~1e-7; the core wants a rotation to 1e-9, so go through a quaternion.
  const btQuaternion q = transform.getRotation();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  const Quat rq(double(q.w()), double(q.x()), double(q.y()), double(q.z()));
  if (!(rq.norm() > 0.5)) return Error{"FractureBody::create: transform has no valid rotation"};
  pose.linear() = rq.normalized().toRotationMatrix();
  pose.translation() = toVec3(transform.getOrigin());
  auto body = Body::create(std::move(asset), bodySettings, pose);
  if (!body) return Error{"FractureBody::create: " + body.error()};
  return std::unique_ptr<FractureBody>(new FractureBody(std::move(body).value(), coupling));
}

namespace {

std::atomic<std::uint64_t> nextSerial{1};

// A dynamic body's velocities change by (dv, dw) after Bullet integrated its substep of h: its pose moves
// as the changed velocities would have moved it.
void changeVelocity(btRigidBody& b, const Vec3& dv, const Vec3& dw, double h) {
  b.setLinearVelocity(toBt(toVec3(b.getLinearVelocity()) + dv));
  b.setAngularVelocity(toBt(toVec3(b.getAngularVelocity()) + dw));
  const btTransform& t = b.getWorldTransform();
  const Vec3 turned = dw * h;
  const Mat3 turn = turned.norm() > 0 ? Mat3(Eigen::AngleAxisd(turned.norm(), turned.normalized())) : Mat3::Identity();
  const btTransform moved(toBtBasis(turn * toMat3(t.getBasis())), toBt(toVec3(t.getOrigin()) + dv * h));
  b.setWorldTransform(moved);
  b.setInterpolationWorldTransform(moved);
  b.setInterpolationLinearVelocity(b.getLinearVelocity());
  b.setInterpolationAngularVelocity(b.getAngularVelocity());
  b.activate();
}

}  // namespace

FractureBody::FractureBody(Body body, const BulletCouplingSettings& coupling)
    : body_(std::move(body)), coupling_(coupling), serial_(nextSerial.fetch_add(1)) {
  int groupCount = 0;
  groups_ = particleGroups(body_.clusters(), body_.particleCount(), &groupCount);
  handOffDebris();  // a body whose asset has small disconnected pieces starts with them as debris
  buildProxies();
}

FractureBody::~FractureBody() {
  if (group_) group_->remove(*this);
  removeFromWorld();
}

void FractureBody::addProxy(int g, int r0, int r1) {
  Proxy& p = proxies_.emplace_back();
  p.group = g;
  p.regionBegin = r0;
  p.regionEnd = r1;
  const auto& rest = body_.asset().mesh.rest;
  const auto& mass = body_.asset().mass;
  const int* i0 = regions_.particles.data() + regions_.particleOffsets[r0];
  const int* i1 = regions_.particles.data() + regions_.particleOffsets[r1];
  Vec3 lo = rest[*i0], hi = rest[*i0];
  for (const int* i = i0; i != i1; ++i) {
    lo = lo.cwiseMin(rest[*i]);
    hi = hi.cwiseMax(rest[*i]);
  }
  const RigidMass restMass = rigidMassOf(std::span<const int>(i0, i1), rest, mass);
  p.mass = restMass.mass;
  p.restCentre = restMass.centre;
  p.restFrame = principalFrame(restMass.inertia);

  p.shape = std::make_unique<btCompoundShape>(true, r1 - r0);
  for (int r = r0; r < r1; ++r) {
    auto hull = std::make_unique<btConvexHullShape>();
    for (int k = regions_.hullOffsets[r]; k < regions_.hullOffsets[r + 1]; ++k) hull->addPoint(btVector3(0, 0, 0), false);
    hull->setMargin(btScalar(coupling_.margin));
    p.shape->addChildShape(btTransform::getIdentity(), hull.get());
    p.hulls.push_back(std::move(hull));
  }
  btRigidBody::btRigidBodyConstructionInfo info(btScalar(p.mass), nullptr, p.shape.get(), btVector3(1, 1, 1));
  info.m_friction = btScalar(coupling_.friction);
  info.m_restitution = btScalar(coupling_.restitution);
  info.m_rollingFriction = btScalar(coupling_.rollingFriction);
  p.body = std::make_unique<OwnedRigidBody>(info, serial_, true, g);
  btRigidBody& b = *p.body;
  // No world gravity and no gyroscopic term: only Bullet's solver may change the velocities we write.
  b.setFlags(BT_DISABLE_WORLD_GRAVITY);
  b.setGravity(btVector3(0, 0, 0));
  b.setDamping(0, 0);  // also the link-time precision check: its mangled name carries btScalar
  const double e = (hi - lo).minCoeff();
  const double threshold = coupling_.ccdMotionThreshold < 0 ? 0.5 * e : coupling_.ccdMotionThreshold;
  const double radius = coupling_.ccdSweptSphereRadius < 0 ? 0.25 * e : coupling_.ccdSweptSphereRadius;
  b.setCcdMotionThreshold(btScalar(threshold));
  b.setCcdSweptSphereRadius(btScalar(radius));
  if (!coupling_.sleeping) b.forceActivationState(DISABLE_DEACTIVATION);
  b.setUserPointer(this);
  b.setUserIndex(int(proxies_.size()) - 1);
  for (int r = r0; r < r1; ++r) regionProxy_[r] = int(proxies_.size()) - 1;
}

void FractureBody::buildProxies() {
  int groupCount = 0;
  for (int g : groups_) groupCount = std::max(groupCount, g + 1);
  regions_ = buildProxyRegions(body_.asset(), groups_, groupCount, coupling_.regionSize, coupling_.minRegionParticles);
  groupSleeping_.assign(groupCount, 0);
  regionProxy_.assign(regions_.count(), -1);
  proxies_.clear();
  for (int g = 0; g < groupCount; ++g) {
    if (isDebrisGroup(g)) continue;  // a plain rigid body of its own (debris.cpp)
    const int r0 = regions_.groupRegionOffsets[g], r1 = regions_.groupRegionOffsets[g + 1];
    addProxy(g, r0, r1);
  }
  proxyImpulse_.assign(proxies_.size(), 0);
  // Proxies are sorted by fragment: siblings (one contiguous run) must not collide with each other. With
  // particle contacts no two of the body's proxies do: its fragments meet at the particles (meetsAtParticles).
  const int np = int(proxies_.size());
  for (int a = 0; a < np; ++a)
    for (int b = a + 1; b < np && (coupling_.particleContacts || proxies_[b].group == proxies_[a].group); ++b) {
      proxies_[a].body->setIgnoreCollisionCheck(proxies_[b].body.get(), true);
      proxies_[b].body->setIgnoreCollisionCheck(proxies_[a].body.get(), true);
    }
  for (Proxy& p : proxies_)
    for (const btCollisionObject* o : particleObjects_) p.body->setIgnoreCollisionCheck(o, true);
  for (int k = 0; k < np; ++k) writeProxy(k);
  splitInside_.clear();  // fragments renumbered: found again by the next contact query
}

void FractureBody::ignoreAtProxies(const btCollisionObject* object) {
  particleObjects_.push_back(object);
  for (Proxy& p : proxies_) {
    p.body->setIgnoreCollisionCheck(object, true);
    // Pairs Bullet already made with the object (and their manifolds) go; the rest are made again.
    if (world_ && p.body->getBroadphaseHandle())
      world_->getBroadphase()->getOverlappingPairCache()->cleanProxyFromPairs(p.body->getBroadphaseHandle(),
                                                                              world_->getDispatcher());
  }
}

ContactScratch& FractureBody::contactScratch() {
  if (!contactScratch_) contactScratch_ = std::make_unique<ContactScratch>();
  return *contactScratch_;
}

void FractureBody::forgetObjectsGone() {
  if (particleObjects_.empty()) return;
  // Pointers are only compared, never followed: an object the user deleted is still named here.
  std::vector<const btCollisionObject*>& listed = contactScratch().listed;
  std::vector<std::uint8_t>& present = contactScratch().present;
  listed.assign(particleObjects_.begin(), particleObjects_.end());
  std::sort(listed.begin(), listed.end());
  present.assign(listed.size(), 0);
  const btCollisionObjectArray& objects = world_->getCollisionObjectArray();
  for (int i = 0; i < objects.size(); ++i) {
    const auto at = std::lower_bound(listed.begin(), listed.end(), static_cast<const btCollisionObject*>(objects[i]));
    if (at != listed.end() && *at == objects[i]) present[std::size_t(at - listed.begin())] = 1;
  }
  if (std::find(present.begin(), present.end(), 0) == present.end()) return;  // none gone (every substep but a few)
  const auto gone = [&](const btCollisionObject* o) {
    return !present[std::size_t(std::lower_bound(listed.begin(), listed.end(), o) - listed.begin())];
  };
  for (const btCollisionObject* o : particleObjects_)
    if (gone(o))
      for (Proxy& p : proxies_) p.body->setIgnoreCollisionCheck(o, false);
  particleObjects_.erase(std::remove_if(particleObjects_.begin(), particleObjects_.end(), gone), particleObjects_.end());
}

void FractureBody::findContacts(btScalar dt) {
  const auto t0 = std::chrono::steady_clock::now();
  // Objects removed from the world since the last query: a long game that spawns and deletes bodies would
  // otherwise grow both lists (Bullet searches the ignore list for every pair test), and a new object at a
  // freed address would be ignored by the proxies.
  forgetObjectsGone();
  contacts_.clear();
  const int n = body_.particleCount();
  std::vector<std::uint8_t>& skip = contactScratch().skip;
  std::vector<const btCollisionObject*>& near = contactScratch().objects;
  skip.resize(std::size_t(n));
  for (int i = 0; i < n; ++i) skip[i] = particleDebris(i) >= 0;  // held particles meet dynamic bodies only
  ContactQuery query;
  query.dt = double(dt);
  query.margin = coupling_.margin;
  query.friction = coupling_.friction;
  query.rolling = coupling_.contactRolling;
  query.collisionGroup = coupling_.collisionGroup;
  query.collisionMask = coupling_.collisionMask;
  query.self = serial_;
  if (regions_.groupCount > 1) query.fragmentOrder = fragmentOrder();  // one fragment meets no proxy of its own
  near.clear();
  contactMovers_.clear();
  findParticleContacts(*world_, body_, groups_, regions_.groupCount, skip, query, contacts_, contactMovers_,
                       contactScratch(), &near);
  leaveOutSplitInside();
  nearMovers_.clear();
  for (const btCollisionObject* o : near) {
    if (ownedBy(*o, serial_)) continue;  // another fragment's proxy: already ignored, no faces, no substeps
    if (std::find(particleObjects_.begin(), particleObjects_.end(), o) == particleObjects_.end()) ignoreAtProxies(o);
    const btRigidBody* b = btRigidBody::upcast(o);
    if (b && !b->isStaticOrKinematicObject() && b->getInvMass() > 0)
      nearMovers_.push_back(btRigidBody::upcast(world_->getCollisionObjectArray()[o->getWorldArrayIndex()]));
  }
  appendFaceContacts(body_, groups_, skip, nearMovers_, query, pushedFaces_, contacts_, contactMovers_, contactFace_);
  contactQueryMs_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<int> FractureBody::fragmentOrder() const {
  // Lowest along gravity first (ties and no gravity: by index), so a fragment resting on another is the
  // proxy, pushed up at once, on the lower one's particles: the other way round the upper fragment's
  // particles rest on a dynamic proxy, where the friction balance of immovable ground does not act, and
  // a 0.3 m box walked 2 mm in 5 s on a 0.4 m one.
  const int count = regions_.groupCount;
  if (count <= 1) return std::vector<int>(std::size_t(count), 0);  // one fragment: nothing to order
  const Vec3 g = body_.settings().gravity;
  const Vec3 down = g.norm() > 0 ? Vec3(g.normalized()) : Vec3::Zero();
  std::vector<double> height(std::size_t(count), 0.0), mass(std::size_t(count), 0.0);
  const std::span<const Vec3> x = body_.positions();
  const std::span<const double> m = body_.masses();
  for (int i = 0; i < body_.particleCount(); ++i) {
    const std::size_t f = std::size_t(groups_[std::size_t(i)]);
    height[f] -= m[i] * down.dot(x[i]);
    mass[f] += m[i];
  }
  std::vector<int> byHeight(static_cast<std::size_t>(count));
  for (int f = 0; f < count; ++f) byHeight[std::size_t(f)] = f;
  for (int f = 0; f < count; ++f)
    if (mass[std::size_t(f)] > 0) height[std::size_t(f)] /= mass[std::size_t(f)];
  std::stable_sort(byHeight.begin(), byHeight.end(), [&](int a, int b) { return height[std::size_t(a)] < height[std::size_t(b)]; });
  std::vector<int> order(static_cast<std::size_t>(count));
  for (int k = 0; k < count; ++k) order[std::size_t(byHeight[std::size_t(k)])] = k;
  return order;
}

void FractureBody::leaveOutSplitInside() {
  // A fragment's proxy is the hull of its particles (with its margin), and a crack is not planar: just after
  // a fracture a neighbour's particles lie on or inside it. Pushed out at once they would fly off (position-level
  // pushes are velocities) and strain the pieces into more cracks; they meet that proxy once they have left it.
  // With no fresh proxies and none listed there is nothing to leave out (and no type test per contact).
  if (!freshProxies_ && splitInside_.empty()) return;
  const std::span<const Vec3> x = body_.positions();
  std::size_t kept = 0;
  for (std::size_t k = 0; k < contacts_.size(); ++k) {
    const ParticleContact& c = contacts_[k];
    const auto* own = contactMovers_[k] && ownedBy(*contactMovers_[k], serial_)
                          ? static_cast<const OwnedRigidBody*>(contactMovers_[k])
                          : nullptr;
    bool keep = true;
    if (own) {
      const std::pair<int, int> e(c.particle, own->fragment);
      const bool inside = c.normal.dot(x[std::size_t(c.particle)] - c.point) < 0;
      const auto at = std::lower_bound(splitInside_.begin(), splitInside_.end(), e);
      const bool listed = at != splitInside_.end() && *at == e;
      if (freshProxies_ && inside) {
        if (!listed) splitInside_.insert(at, e);
        keep = false;
      } else if (listed) {
        keep = !inside;
        if (!inside) splitInside_.erase(at);
      }
    }
    if (keep) {
      contacts_[kept] = c;
      contactMovers_[kept] = contactMovers_[k];
      ++kept;
    }
  }
  contacts_.resize(kept);
  contactMovers_.resize(kept);
  freshProxies_ = false;
}

void FractureBody::rememberPushedFaces() {
  pushedFaces_.clear();
  const std::span<const Vec3> j = body_.contactImpulses();
  for (std::size_t k = 0; k < contacts_.size(); ++k) {
    const ParticleContact& c = contacts_[k];
    if (c.face < 0 || !contactMovers_[k] || !(c.normal.dot(j[k]) > 0)) continue;
    const std::pair<const btRigidBody*, int> e(contactMovers_[k], contactFace_[std::size_t(c.face)]);
    if (pushedFaces_.empty() || pushedFaces_.back() != e) pushedFaces_.push_back(e);
  }
  std::sort(pushedFaces_.begin(), pushedFaces_.end());
  pushedFaces_.erase(std::unique(pushedFaces_.begin(), pushedFaces_.end()), pushedFaces_.end());
}

bool FractureBody::lockCompression(btScalar dt) {
  // Nothing to lock without a dynamic body in contact (spares the per-particle scratch every substep).
  if (!(coupling_.contactLock > 0) ||
      std::none_of(contactMovers_.begin(), contactMovers_.end(), [](const btRigidBody* b) { return b != nullptr; }))
    return false;
  // Contact work too: its time, and that of the query it repeats, adds to the substep's query time.
  const auto t0 = std::chrono::steady_clock::now();
  const double queried = contactQueryMs_;
  const auto addTime = [&] {
    contactQueryMs_ = queried + std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  std::vector<Vec3> change;
  const std::vector<CompressionLock> locks =
      compressionLocks(body_, groups_, contacts_, contactMovers_, coupling_.contactLock, double(dt), change);
  bool changed = !locks.empty();
  for (int i = 0; i < body_.particleCount(); ++i)
    if (!change[std::size_t(i)].isZero()) {
      body_.addVelocity(i, change[std::size_t(i)]);
      changed = true;
    }
  if (!changed) {
    addTime();
    return false;
  }
  const double h = double(dt);
  const std::span<const Vec3> x = body_.positions();
  for (const CompressionLock& l : locks) {
    changeVelocity(*l.body, l.bodyLinear, l.bodyAngular, h);  // the body, as pushMovers does
    // The fragment: the opposite impulse, as a rigid velocity change of its particles.
    for (int i = 0; i < body_.particleCount(); ++i)
      if (groups_[std::size_t(i)] == l.group && !body_.isHeld(i)) body_.addVelocity(i, l.linear + l.spin.cross(x[i] - l.centre));
  }
  findContacts(dt);
  addTime();
  return true;
}

void FractureBody::retireProxies() {
  for (Proxy& p : proxies_) {
    if (world_) world_->removeRigidBody(p.body.get());
    const int i0 = regions_.particleOffsets[p.regionBegin], i1 = regions_.particleOffsets[p.regionEnd];
    retired_.push_back({std::move(p), std::vector<int>(regions_.particles.begin() + i0, regions_.particles.begin() + i1)});
  }
  proxies_.clear();
}

void FractureBody::takeRetiredPushes() {
  for (RetiredProxy& r : retired_) takePush(r.proxy, r.particles);
  retired_.clear();  // each Proxy deletes its body before its shape
}

void FractureBody::addProxiesToWorld() {
  for (Proxy& p : proxies_) {
    if (p.outOfWorld) continue;
    world_->addRigidBody(p.body.get(), coupling_.collisionGroup, coupling_.collisionMask);
    p.body->setGravity(btVector3(0, 0, 0));
  }
}

bool enableMultipointContacts(btDiscreteDynamicsWorld& world) {
  auto* dispatcher = dynamic_cast<btCollisionDispatcher*>(world.getDispatcher());
  if (!dispatcher) return false;
  auto* config = dynamic_cast<btDefaultCollisionConfiguration*>(dispatcher->getCollisionConfiguration());
  if (!config) return false;
  config->setConvexConvexMultipointIterations(3, 3);
  config->setPlaneConvexMultipointIterations(8, 4);
  return registerHullPlaneContacts(*dispatcher);
}

void FractureBody::addToWorld(btDiscreteDynamicsWorld* world) {
  if (world == world_) return;
  removeFromWorld();
  if (!world) return;
  world_ = world;
  addProxiesToWorld();
  if (coupling_.particleContacts) findContacts(0);  // the proxies ignore what is near before Bullet's first substep
  for (Debris& d : debris_) world_->addRigidBody(d.body.get(), coupling_.collisionGroup, coupling_.collisionMask);
  world_->addAction(this);
}

void FractureBody::removeFromWorld() {
  pushedFaces_.clear();
  if (!world_) return;
  for (Proxy& p : proxies_) world_->removeRigidBody(p.body.get());
  for (Debris& d : debris_) world_->removeRigidBody(d.body.get());
  world_->removeAction(this);
  world_ = nullptr;
}

void FractureBody::readProxy(int g, btScalar dt) {
  Proxy& p = proxies_[g];
  const btRigidBody& b = *p.body;
  proxyImpulse_[g] = 0;
  p.readTransform = b.getWorldTransform();
  p.readLinear = b.getLinearVelocity();
  p.readAngular = b.getAngularVelocity();
  if (!b.isActive()) return;  // Bullet neither solved nor integrated it this substep
  const btVector3 lin = b.getLinearVelocity(), ang = b.getAngularVelocity();
  const btVector3 dLin = lin - p.writtenLinear, dAng = ang - p.writtenAngular;
  const std::span<const Vec3> x = body_.positions();
  const int i0 = regions_.particleOffsets[p.regionBegin], i1 = regions_.particleOffsets[p.regionEnd];
  if (!dLin.isZero() || !dAng.isZero()) {
    const Vec3 dv = toVec3(dLin), dw = toVec3(dAng);
    proxyImpulse_[g] = p.mass * dv.norm();
    for (int k = i0; k < i1; ++k) {
      const int i = regions_.particles[k];
      body_.addVelocity(i, dv + dw.cross(x[i] - p.centre));
    }
  }
  // Whatever moved the proxy beyond integrating its velocity (split-impulse push, CCD clamp) is a
  // position-only correction: move the particles rigidly by it, without changing their velocities.
  btTransform expected;
  btTransformUtil::integrateTransform(p.writtenTransform, lin, ang, dt, expected);
  const btTransform& actual = b.getWorldTransform();
  if (actual == expected) return;
  const Vec3 shift = toVec3(actual.getOrigin() - expected.getOrigin());
  const Mat3 turn = rotationBySvd(toMat3(actual.getBasis() * expected.getBasis().transpose()));
  for (int k = i0; k < i1; ++k) {
    const int i = regions_.particles[k];
    if (body_.isHeld(i)) continue;  // held particles follow their prescribed path only
    body_.setPosition(i, p.centre + shift + turn * (x[i] - p.centre));
  }
}

void FractureBody::writeProxy(int g) {
  Proxy& p = proxies_[g];
  btRigidBody& b = *p.body;
  const std::span<const Vec3> x = body_.positions(), v = body_.velocities();
  const std::span<const double> m = body_.masses();
  const auto& rest = body_.asset().mesh.rest;
  const int i0 = regions_.particleOffsets[p.regionBegin], i1 = regions_.particleOffsets[p.regionEnd];
  const double mass = p.mass > 0 ? p.mass : 1.0;
  Vec3 c = Vec3::Zero(), vel = Vec3::Zero();
  for (int k = i0; k < i1; ++k) {
    const int i = regions_.particles[k];
    c += m[i] * x[i];
    vel += m[i] * v[i];
  }
  c /= mass;
  vel /= mass;
  Mat3 apq = Mat3::Zero(), inertia = Mat3::Zero();
  Vec3 angularMomentum = Vec3::Zero();
  for (int k = i0; k < i1; ++k) {
    const int i = regions_.particles[k];
    const Vec3 d = x[i] - c;
    apq.noalias() += (m[i] * d) * (rest[i] - p.restCentre).transpose();
    inertia.noalias() += m[i] * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
    angularMomentum += m[i] * d.cross(v[i]);
  }
  // Proxy frame: the particles' best-fit rotation applied to its rest principal axes, so the inertia
  // tensor stays nearly diagonal in it; the off-diagonal terms deformation creates are dropped.
  const Mat3 frame = rotationBySvd(apq) * p.restFrame;
  const Vec3 principal = principalMoments(inertia, frame, mass);
  const Vec3 omega = angularVelocity(frame, principal, angularMomentum);

  const btTransform t(toBtBasis(frame), toBt(c));
  b.setWorldTransform(t);
  b.setInterpolationWorldTransform(t);
  b.setMassProps(btScalar(mass), toBt(principal));
  b.updateInertiaTensor();
  const bool active = b.isActive() || !world_;
  const btVector3 lin = active ? toBt(vel + gravityAhead_) : btVector3(0, 0, 0);
  const btVector3 ang = active ? toBt(omega) : btVector3(0, 0, 0);
  b.setLinearVelocity(lin);
  b.setAngularVelocity(ang);
  b.setInterpolationLinearVelocity(lin);
  b.setInterpolationAngularVelocity(ang);
  // Written velocities include g·dt at rest, so Bullet's rest test must allow for it.
  b.setSleepingThresholds(btScalar(coupling_.linearSleepingThreshold + gravityAhead_.norm()),
                          btScalar(coupling_.angularSleepingThreshold));

  // Region hulls in the proxy frame (child transforms stay identity; refreshing them updates the
  // compound's child AABB tree without bumping its revision, so Bullet keeps its contact manifolds).
  const Mat3 toLocal = frame.transpose();
  const int r0 = p.regionBegin;
  for (int r = r0; r < p.regionEnd; ++r) {
    btConvexHullShape& hull = *p.hulls[r - r0];
    btVector3* points = hull.getUnscaledPoints();
    for (int k = regions_.hullOffsets[r]; k < regions_.hullOffsets[r + 1]; ++k)
      points[k - regions_.hullOffsets[r]] = toBt(toLocal * (x[regions_.hullPoints[k]] - c));
    hull.recalcLocalAabb();
    p.shape->updateChildTransform(r - r0, btTransform::getIdentity(), false);
  }
  p.shape->recalculateLocalAabb();
  if (world_ && b.getBroadphaseHandle()) world_->updateSingleAabb(&b);  // not yet added during a rebuild

  p.centre = c;
  p.writtenTransform = t;
  p.writtenLinear = lin;
  p.writtenAngular = ang;
  p.readTransform = t;  // contact substeps write between their core steps: later pushes start from here
  p.readLinear = lin;
  p.readAngular = ang;
}

bool FractureBody::refreshSleeping() {
  if (!coupling_.sleeping || !world_) return true;
  bool anyAwake = false;
  const int np = int(proxies_.size());
  for (int k0 = 0; k0 < np;) {
    const int g = proxies_[k0].group;
    int k1 = k0;
    bool awake = false;
    for (; k1 < np && proxies_[k1].group == g; ++k1) awake = awake || proxies_[k1].body->isActive();
    anyAwake = anyAwake || awake;
    for (int k = k0; k < k1; ++k) {
      Proxy& p = proxies_[k];
      if (awake && !p.body->isActive()) p.body->activate(true);  // a fragment wakes whole
      // Bullet zeroes a sleeping body's velocity after every substep; a woken one starts from zero.
      if (!p.body->isActive()) p.writtenLinear = p.writtenAngular = btVector3(0, 0, 0);
    }
    if (bool(groupSleeping_[g]) != !awake) {
      groupSleeping_[g] = awake ? 0 : 1;
      for (int k = regions_.particleOffsets[proxies_[k0].regionBegin];
           k < regions_.particleOffsets[proxies_[k1 - 1].regionEnd]; ++k) {
        const int i = regions_.particles[k];
        if (!awake) body_.setVelocity(i, Vec3::Zero());
        body_.setHeld(i, Body::Hold::Asleep, !awake);  // held particles ignore gravity and clusters
      }
    }
    k0 = k1;
  }
  return anyAwake;
}

Result<void> FractureBody::pin(int particle, const btVector3& velocity) {
  if (particle >= 0 && particle < body_.particleCount() && particleDebris(particle) >= 0)
    return Error{"FractureBody::pin: particle " + std::to_string(particle) + " is debris (a rigid body carries it)"};
  return body_.pin(particle, Vec3(double(velocity.x()), double(velocity.y()), double(velocity.z())));
}

Result<void> FractureBody::unpin(int particle) { return body_.unpin(particle); }

Result<void> FractureBody::setSettings(const BodySettings& settings) {
  BodySettings s = settings;
  s.gravity = body_.settings().gravity;  // updateAction keeps it equal to the world's
  return body_.setSettings(s);
}

Result<void> FractureBody::setVelocity(const btVector3& linear, const btVector3& angular) {
  const Vec3 v = toVec3(linear), w = toVec3(angular);
  if (!isFiniteWithin(v, kMaxSpeed) || !isFiniteWithin(w, kMaxSpeed))
    return Error{"FractureBody::setVelocity: velocities must be finite, each component within ±" + std::to_string(kMaxSpeed)};
  const Vec3 c = body_.centreOfMass();
  const std::span<const Vec3> x = body_.positions();
  for (int i = 0; i < body_.particleCount(); ++i) {
    if (body_.isHeld(i) || particleDebris(i) >= 0) continue;
    if (const Result<void> r = body_.setVelocity(i, v + w.cross(x[i] - c)); !r) return Error{"FractureBody::setVelocity: " + r.error()};
  }
  for (int k = 0; k < int(proxies_.size()); ++k) writeProxy(k);
  return {};
}

void FractureBody::refreshGroupsAfterFracture() {
  int groupCount = 0;
  std::vector<int> groups = particleGroups(body_.clusters(), body_.particleCount(), &groupCount);
  if (groups == groups_) return;
  for (int i = 0; i < body_.particleCount(); ++i) body_.setHeld(i, Body::Hold::Asleep, false);  // a break wakes all
  retireProxies();
  groups_ = std::move(groups);
  handOffDebris();
  buildProxies();
  freshProxies_ = true;  // the pieces a crack parted do not push each other until they are apart
  if (world_) addProxiesToWorld();
  ++rebuilds_;
}

void FractureBody::collectFractureEvents() {
  // Called before the proxies are rebuilt, so regions_ still maps particles to this substep's proxies.
  const Clusters& clusters = body_.clusters();
  for (const cleave::FractureEvent& e : body_.fractureEvents()) {
    double impulse = 0;
    if (e.cluster >= 0 && e.cluster < clusters.count() && clusters.size(e.cluster) > 0) {
      const int proxy = regionProxy_[regions_.regionOf[clusters.members[clusters.memberOffsets[e.cluster]]]];
      if (proxy >= 0) impulse = proxyImpulse_[proxy];
    }
    events_.push_back({e.cluster, toBt(e.position), toBt(e.normal), btScalar(e.stretch), btScalar(impulse),
                       e.clustersSplit});
  }
}

namespace {
bool finiteTransform(const btTransform& t) {
  const btMatrix3x3& r = t.getBasis();
  const btVector3 rows[4] = {t.getOrigin(), r[0], r[1], r[2]};
  for (const btVector3& v : rows)
    if (!(std::isfinite(double(v.x())) && std::isfinite(double(v.y())) && std::isfinite(double(v.z())))) return false;
  return true;
}
}  // namespace

void FractureBody::quarantine() {
  frozen_ = true;
  frozeThisFrame_ = true;
  for (Proxy& p : proxies_) {
    btRigidBody& b = *p.body;
    // Re-added as static: the world files static objects apart (island sleeping, static filter pairs).
    if (world_) world_->removeRigidBody(&b);
    b.setCollisionFlags(b.getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
    b.setMassProps(0, btVector3(0, 0, 0));
    b.updateInertiaTensor();
    const btVector3 zero(0, 0, 0);
    b.setLinearVelocity(zero);
    b.setAngularVelocity(zero);
    b.setInterpolationLinearVelocity(zero);
    b.setInterpolationAngularVelocity(zero);
    b.clearForces();
    p.outOfWorld = !finiteTransform(p.writtenTransform);
    if (!p.outOfWorld) {
      b.setWorldTransform(p.writtenTransform);  // undoes Bullet's integration of the last substep
      b.setInterpolationWorldTransform(p.writtenTransform);
    }
    p.writtenLinear = p.writtenAngular = zero;
    if (world_ && !p.outOfWorld) world_->addRigidBody(&b, coupling_.collisionGroup, coupling_.collisionMask);
  }
}

void FractureBody::updateAction(btCollisionWorld* /*world*/, btScalar dt) {
  if (group_) return;  // the group steps it
  if (!beforeCoreStep(dt) || stepInSubstepsIfNeeded(dt)) return;
  stepCore(double(dt));
  afterCoreStep(dt);
}

bool FractureBody::stepInSubstepsIfNeeded(btScalar dt) {
  contactSubsteps_ = contactSubstepsNeeded(dt);
  if (contactSubsteps_ <= 1) return false;
  stepInContactSubsteps(dt, contactSubsteps_);
  return true;
}

bool FractureBody::beforeCoreStep(btScalar dt) {
  loadingMovers_.clear();
  for (const btRigidBody* b : pushingMovers_) loadingMovers_.emplace_back(b, contactSubsteps_);
  pushingMovers_.clear();
  if (!world_ || !(double(dt) >= kMinTimeStep) || frozen_) return false;  // the core's smallest step
  if (body_.isFrozen()) {  // frozen outside a step of ours (e.g. a restored frozen state)
    quarantine();
    return false;
  }
  takeRetiredPushes();
  for (int g = 0; g < int(proxies_.size()); ++g) readProxy(g, dt);
  const bool awake = refreshSleeping();
  const bool debrisMoving = followDebris();  // before the step, so the step's surface has them in place
  if (!awake && !debrisMoving) {  // everything sleeps: no core step, particles stay pinned
    setDebrisVelocities();          // sleeping debris: Bullet zeroed its velocities
    return false;
  }

  if (coupling_.useWorldGravity) {
    const Vec3 g = toVec3(world_->getGravity());
    if (g != body_.settings().gravity) {
      BodySettings s = body_.settings();
      s.gravity = g;
      body_.setSettings(s);
    }
  }
  if (coupling_.particleContacts) {
    findContacts(dt);
    lockCompression(dt);
  }
  return true;
}

void FractureBody::afterCoreStep(btScalar dt) {
  if (body_.isFrozen()) {  // quarantine: the step was undone; nothing of it may reach the world
    quarantine();
    return;
  }
  for (int k = 0; k < int(proxies_.size()); ++k) takeLatePush(k);
  pushMovers(dt);
  // The body's own proxies it pushed (its other fragments, met at these particles) pass it to their particles.
  if (coupling_.particleContacts)
    for (int k = 0; k < int(proxies_.size()); ++k) takeLatePush(k);
  gravityAhead_ = body_.settings().gravity * double(dt);
  setDebrisVelocities();
  if (!contacts_.empty()) {  // the contacts' impulses join Bullet's in the fracture events
    std::vector<Vec3> impulse(proxies_.size(), Vec3::Zero());
    const std::span<const Vec3> j = body_.contactImpulses();
    for (std::size_t k = 0; k < contacts_.size(); ++k) {
      const int proxy = regionProxy_[regions_.regionOf[contacts_[k].particle]];
      if (proxy >= 0) impulse[proxy] += j[k];
    }
    for (std::size_t k = 0; k < proxies_.size(); ++k) proxyImpulse_[k] += impulse[k].norm();
  }

  if (!body_.fractureEvents().empty()) collectFractureEvents();
  if (body_.lastStepStats().clustersSplit > 0) refreshGroupsAfterFracture();
  for (int k = 0; k < int(proxies_.size()); ++k)
    if (!groupSleeping_[proxies_[k].group]) writeProxy(k);
}

void FractureBody::takeLatePush(int g) {
  Proxy& p = proxies_[g];
  if (groupSleeping_[p.group]) return;  // not written this substep: readProxy takes the push next
  const int i0 = regions_.particleOffsets[p.regionBegin], i1 = regions_.particleOffsets[p.regionEnd];
  proxyImpulse_[g] += takePush(p, std::span<const int>(regions_.particles.data() + i0, std::size_t(i1 - i0)));
}

double FractureBody::takePush(Proxy& p, std::span<const int> particles) {
  const btRigidBody& b = *p.body;
  const btVector3 dLin = b.getLinearVelocity() - p.readLinear, dAng = b.getAngularVelocity() - p.readAngular;
  const btTransform now = b.getWorldTransform();
  if (dLin.isZero() && dAng.isZero() && now == p.readTransform) return 0;
  const Vec3 dv = toVec3(dLin), dw = toVec3(dAng);
  const Vec3 centre = toVec3(p.readTransform.getOrigin());
  const Vec3 shift = toVec3(now.getOrigin() - p.readTransform.getOrigin());
  const Mat3 turn = rotationBySvd(toMat3(now.getBasis() * p.readTransform.getBasis().transpose()));
  const std::span<const Vec3> x = body_.positions();
  for (const int i : particles) {
    if (body_.isHeld(i)) continue;
    body_.addVelocity(i, dv + dw.cross(x[i] - centre));
    body_.setPosition(i, centre + shift + turn * (x[i] - centre));
  }
  p.readTransform = now;  // taken: a later push is measured from here
  p.readLinear = b.getLinearVelocity();
  p.readAngular = b.getAngularVelocity();
  return p.mass * dv.norm();
}

}  // namespace cleave::bullet
