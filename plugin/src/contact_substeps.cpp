// FractureBody contact substeps: a Bullet substep split while a fast dynamic body is near the particles
// (BulletCouplingSettings::contactTravel, see there and docs/coupling.md).
#include <algorithm>
#include <cmath>

#include "cleave/bullet/fracture_body.h"

namespace cleave::bullet {

namespace {

Mat3 turnBy(const Vec3& angle) {
  return angle.norm() > 0 ? Mat3(Eigen::AngleAxisd(angle.norm(), angle.normalized())) : Mat3::Identity();
}

}  // namespace

int FractureBody::contactSubstepsNeeded(btScalar dt) const {
  if (!coupling_.particleContacts || !(coupling_.contactTravel > 0) || nearMovers_.empty()) return 1;
  // Per near body: its fastest point relative to the cleave body's centre of mass, over the travel allowed
  // (so it cannot sink past a triangle within one contact substep). The particles' spread about their
  // mean is left out: that is what the contacts resolve.
  const Vec3 mean = body_.totalMass() > 0 ? Vec3(body_.linearMomentum() / body_.totalMass()) : Vec3::Zero();
  double substeps = 1;
  for (const btRigidBody* b : nearMovers_) {
    btVector3 centre;
    btScalar radius = 0;
    b->getCollisionShape()->getBoundingSphere(centre, radius);
    const double spin = double(b->getAngularVelocity().length()) * (double(radius) + double(centre.length()));
    const double speed = (toVec3(b->getLinearVelocity()) - mean).norm() + spin;
    const double allowed = coupling_.contactTravel * double(radius);
    if (allowed > 0) substeps = std::max(substeps, std::ceil(speed * double(dt) / allowed));
  }
  return int(std::clamp(substeps, 1.0, double(coupling_.maxContactSubsteps)));
}

void FractureBody::stepInContactSubsteps(btScalar dt, int count) {
  const double h = double(dt) / count;
  // Bullet has moved the near bodies over the whole substep: back to where they started (as the contact
  // sweep takes it: the end pose less the substep's motion), then on over each contact substep with the
  // velocities the contacts leave them.
  for (btRigidBody* b : nearMovers_) {
    const btTransform& t = b->getWorldTransform();
    const Mat3 r = turnBy(-toVec3(b->getAngularVelocity()) * double(dt)) * toMat3(t.getBasis());
    b->setWorldTransform(btTransform(toBtBasis(r), toBt(toVec3(t.getOrigin()) - double(dt) * toVec3(b->getLinearVelocity()))));
  }
  const std::vector<btRigidBody*> movers = nearMovers_;
  double queryMs = contactQueryMs_;
  for (int k = 0; k < count && !frozen_; ++k) {
    for (btRigidBody* b : movers) {
      const btTransform& t = b->getWorldTransform();
      const Mat3 r = turnBy(toVec3(b->getAngularVelocity()) * h) * toMat3(t.getBasis());
      const btTransform moved(toBtBasis(r), toBt(toVec3(t.getOrigin()) + h * toVec3(b->getLinearVelocity())));
      b->setWorldTransform(moved);
      b->setInterpolationWorldTransform(moved);
    }
    findContacts(btScalar(h));
    queryMs += contactQueryMs_;
    if (std::any_of(contactMovers_.begin(), contactMovers_.end(), [](const btRigidBody* b) { return b; }))
      measureGroupVelocities(btScalar(h));
    body_.step(h, contacts_, *tasks_);
    afterCoreStep(btScalar(h));
  }
  contactQueryMs_ = queryMs;  // the whole Bullet substep's
  if (frozen_) return;
  // The proxies carry the next Bullet substep's gravity, as after an unsplit substep.
  gravityAhead_ = body_.settings().gravity * double(dt);
  for (int k = 0; k < int(proxies_.size()); ++k)
    if (!groupSleeping_[proxies_[k].group]) writeProxy(k);
}

}  // namespace cleave::bullet
