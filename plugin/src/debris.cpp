// FractureBody debris: small fragments handed off to plain Bullet rigid bodies (see fracture_body.h).
#include <algorithm>

#include "cleave/bullet/fracture_body.h"
#include "cleave/rotation.h"
#include "particle_contacts.h"
#include "rigid_mass.h"

namespace cleave::bullet {

bool FractureBody::isDebrisGroup(int group) const {
  if (particleDebris_.empty()) return false;
  const int r0 = regions_.groupRegionOffsets[group], r1 = regions_.groupRegionOffsets[group + 1];
  if (r0 == r1 || regions_.particleOffsets[r0] == regions_.particleOffsets[r0 + 1]) return false;
  return particleDebris_[regions_.particles[regions_.particleOffsets[r0]]] >= 0;
}

void FractureBody::handOffDebris() {
  if (coupling_.debrisMaxParticles <= 0) return;
  const int n = body_.particleCount();
  particleDebris_.resize(n, -1);
  int groupCount = 0;
  for (int g : groups_) groupCount = std::max(groupCount, g + 1);
  std::vector<std::vector<int>> members(groupCount);
  std::vector<std::uint8_t> eligible(groupCount, 1);
  for (int i = 0; i < n; ++i) {
    const int g = groups_[i];
    members[g].push_back(i);
    if (particleDebris_[i] >= 0 || body_.isPinned(i)) eligible[g] = 0;  // already debris, or gripped by the user
  }
  for (int g = 0; g < groupCount; ++g)
    if (eligible[g] && !members[g].empty() && static_cast<int>(members[g].size()) <= coupling_.debrisMaxParticles)
      handOff(members[g]);
}

void FractureBody::handOff(const std::vector<int>& particles) {
  const std::span<const Vec3> x = body_.positions(), v = body_.velocities();
  const std::span<const double> m = body_.masses();
  const RigidMass rigid = rigidMassOf(particles, x, m);
  const double mass = rigid.mass;
  const Vec3& c = rigid.centre;
  Vec3 p = Vec3::Zero();
  for (int i : particles) p += m[i] * v[i];
  const Vec3 vel = p / mass;
  Vec3 angularMomentum = Vec3::Zero();  // about the centre of mass
  for (int i : particles) angularMomentum += m[i] * (x[i] - c).cross(v[i] - vel);
  // Principal frame of the particles' inertia: Bullet's diagonal inertia is then exact in it.
  const Mat3 frame = principalFrame(rigid.inertia);
  const Vec3 principal = principalMoments(rigid.inertia, frame, mass);
  const Vec3 omega = angularVelocity(frame, principal, angularMomentum);

  const int index = static_cast<int>(debris_.size());
  Debris& d = debris_.emplace_back();
  d.particles = particles;
  d.shape = std::make_unique<btConvexHullShape>();
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (int i : particles) {
    const Vec3 local = frame.transpose() * (x[i] - c);
    d.offsets.push_back(local);
    lo = lo.cwiseMin(local);
    hi = hi.cwiseMax(local);
    d.shape->addPoint(toBt(local), false);
  }
  d.shape->recalcLocalAabb();
  d.shape->setMargin(btScalar(coupling_.margin));
  d.fragmentRotation = toMat3(groupTransform(groups_[particles.front()]).getBasis());
  d.bodyRotation = frame;

  btRigidBody::btRigidBodyConstructionInfo info(btScalar(mass), nullptr, d.shape.get(), toBt(principal));
  info.m_startWorldTransform = btTransform(toBtBasis(frame), toBt(c));
  info.m_friction = btScalar(coupling_.friction);
  info.m_restitution = btScalar(coupling_.restitution);
  info.m_rollingFriction = btScalar(coupling_.rollingFriction);
  info.m_linearSleepingThreshold = btScalar(coupling_.linearSleepingThreshold);
  info.m_angularSleepingThreshold = btScalar(coupling_.angularSleepingThreshold);
  d.body = std::make_unique<OwnedRigidBody>(info, serial_, false, -1);
  btRigidBody& b = *d.body;
  b.setLinearVelocity(toBt(vel));
  b.setAngularVelocity(toBt(omega));
  // Automatic CCD from the smallest extent, at least the margin's diameter (chips can be single particles).
  const double e = std::max((hi - lo).minCoeff(), 2 * coupling_.margin);
  b.setCcdMotionThreshold(btScalar(coupling_.ccdMotionThreshold < 0 ? 0.5 * e : coupling_.ccdMotionThreshold));
  b.setCcdSweptSphereRadius(btScalar(coupling_.ccdSweptSphereRadius < 0 ? 0.25 * e : coupling_.ccdSweptSphereRadius));
  if (!coupling_.sleeping) b.forceActivationState(DISABLE_DEACTIVATION);
  b.setUserPointer(this);
  b.setUserIndex(-1);
  b.setUserIndex2(index);
  // The particles stay in the core body, carried: followDebris() places them every substep.
  for (int i : particles) {
    particleDebris_[i] = index;
    body_.setHeld(i, Body::Hold::Carried, true);
  }
  if (world_) world_->addRigidBody(&b, coupling_.collisionGroup, coupling_.collisionMask);  // world gravity on
  debrisEvents_.push_back(index);
}

bool FractureBody::followDebris() {
  bool active = false;
  for (const Debris& d : debris_) {
    const btTransform& t = d.body->getWorldTransform();
    const Mat3 r = toMat3(t.getBasis());
    const Vec3 c = toVec3(t.getOrigin());
    for (std::size_t k = 0; k < d.particles.size(); ++k) body_.setPosition(d.particles[k], c + r * d.offsets[k]);
    active = active || d.body->isActive();
  }
  return active;
}

void FractureBody::setDebrisVelocities() {
  for (const Debris& d : debris_) {
    const Vec3 c = toVec3(d.body->getWorldTransform().getOrigin());
    const Vec3 v = toVec3(d.body->getLinearVelocity()), w = toVec3(d.body->getAngularVelocity());
    for (int i : d.particles) body_.setVelocity(i, v + w.cross(body_.positions()[i] - c));
  }
}

}  // namespace cleave::bullet
