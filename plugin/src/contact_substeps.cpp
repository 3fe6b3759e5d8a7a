// FractureBody contact substeps: a Bullet substep split while a fast dynamic body is near the particles
// (BulletCouplingSettings::contactTravel, see there and docs/coupling.md).
#include <algorithm>
#include <cmath>

#include "cleave/bullet/fracture_body.h"

#include <LinearMath/btTransformUtil.h>

namespace cleave::bullet {

namespace {

// Moves a body by its velocities over `seconds` (negative: back), as Bullet's integration would.
void moveBy(btRigidBody& b, double seconds) {
  const Vec3 angle = toVec3(b.getAngularVelocity()) * seconds;
  const Mat3 turn = angle.norm() > 0 ? Mat3(Eigen::AngleAxisd(angle.norm(), angle.normalized())) : Mat3::Identity();
  const btTransform& t = b.getWorldTransform();
  const Vec3 origin = toVec3(t.getOrigin()) + seconds * toVec3(b.getLinearVelocity());
  const btTransform moved(toBtBasis(turn * toMat3(t.getBasis())), toBt(origin));
  b.setWorldTransform(moved);
  b.setInterpolationWorldTransform(moved);
}

}  // namespace

int FractureBody::contactSubstepsNeeded(btScalar dt) const {
  // The core refuses a step over kMaxTimeStep: a longer Bullet substep (a variable-step world, a hitch
  // with maxSubSteps 0) is split rather than dropped, whatever the contact settings.
  const double coreLimited = std::max(1.0, std::ceil(double(dt) / kMaxTimeStep));
  if (!coupling_.particleContacts || !(coupling_.contactTravel > 0) || nearMovers_.empty()) return int(coreLimited);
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
    // A body heavier than the cleave body meets it in finer substeps, by √(mass ratio) (Macklin et al. 2019).
    const double ratio = double(b->getInvMass()) * body_.totalMass();
    const double heavy = coupling_.heavyContactSubsteps && ratio > 0 && ratio < 1 ? std::sqrt(ratio) : 1.0;
    const double allowed = coupling_.contactTravel * double(radius) * heavy;
    if (!(allowed > 0)) continue;
    double need = std::ceil(speed * double(dt) / allowed);
    // While it presses the particles the step may lengthen but not shorten: a position-based body's
    // stiffness goes as 1/h², so a shorter h would raise the energy its dent holds by (h_old/h_new)².
    // Only with the heavy substeps, whose counts swing widest (without them the soak froze a body with it).
    if (coupling_.heavyContactSubsteps)
      for (const auto& [loading, count] : loadingMovers_)
        if (loading == b) need = std::min(need, double(count));
    substeps = std::max(substeps, need);
  }
  return int(std::max(coreLimited, std::clamp(substeps, 1.0, double(coupling_.maxContactSubsteps))));
}

void FractureBody::advanceProxies(double h) {
  // The body's other fragments meet these particles at their proxies' poses at the contact substep's end, as
  // Bullet leaves them for a whole substep (the contact query sweeps back from there); taken as read, so
  // takeLatePush does not count the move as a push.
  for (Proxy& p : proxies_) {
    if (groupSleeping_[std::size_t(p.group)]) continue;
    btRigidBody& b = *p.body;
    btTransform end;
    btTransformUtil::integrateTransform(p.writtenTransform, b.getLinearVelocity(), b.getAngularVelocity(), btScalar(h), end);
    b.setWorldTransform(end);
    b.setInterpolationWorldTransform(end);
    p.readTransform = end;
    p.readLinear = b.getLinearVelocity();
    p.readAngular = b.getAngularVelocity();
  }
}

void FractureBody::stepInContactSubsteps(btScalar dt, int count) {
  const double h = double(dt) / count;
  // Bullet has moved the near bodies over the whole substep: back to where they started (as the contact
  // sweep takes it: the end pose less the substep's motion), then on over each contact substep with the
  // velocities the contacts leave them.
  const std::vector<btRigidBody*> movers = nearMovers_;
  for (btRigidBody* b : movers) moveBy(*b, -double(dt));
  double queryMs = contactQueryMs_;
  int k = 0;
  for (; k < count && !frozen_; ++k) {
    for (btRigidBody* b : movers) moveBy(*b, h);
    if (coupling_.particleContacts) advanceProxies(h);
    if (coupling_.particleContacts) {
      findContacts(btScalar(h));
      lockCompression(btScalar(h));
    }
    queryMs += contactQueryMs_;
    stepCore(h);
    afterCoreStep(btScalar(h));
  }
  for (btRigidBody* b : movers) moveBy(*b, (count - k) * h);  // the rest of the substep, if the body froze
  contactQueryMs_ = queryMs;  // the whole Bullet substep's
  if (frozen_) return;
  // The proxies carry the next Bullet substep's gravity, as after an unsplit substep.
  gravityAhead_ = body_.settings().gravity * double(dt);
  for (int p = 0; p < int(proxies_.size()); ++p)
    if (!groupSleeping_[proxies_[p].group]) writeProxy(p);
}

}  // namespace cleave::bullet
