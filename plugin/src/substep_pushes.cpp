// FractureBody's pushes on the dynamic bodies its contacts touch, over the core substeps of one step
// (BodySettings::substeps, see docs/coupling.md): each substep meets each body where its velocity and the
// earlier substeps' pushes have moved it, and the sum of the pushes is applied to it once, after the step.
#include <algorithm>

#include "cleave/bullet/fracture_body.h"
#include "rolling_couples.h"

namespace cleave::bullet {

namespace {

Mat3 turnBy(const Vec3& angle) {
  return angle.norm() > 0 ? Mat3(Eigen::AngleAxisd(angle.norm(), angle.normalized())) : Mat3::Identity();
}

}  // namespace

void FractureBody::measureGroupVelocities(double h) {
  // Each fragment's mean velocity as the core's substep will predict it (gravity for the substep included).
  int groupCount = 0;
  for (int g : groups_) groupCount = std::max(groupCount, g + 1);
  std::vector<double> mass(std::size_t(groupCount), 0.0);
  groupVelocity_.assign(std::size_t(groupCount), Vec3::Zero());
  const std::span<const Vec3> v = body_.velocities();
  const std::span<const double> m = body_.masses();
  const Vec3 fall = body_.settings().gravity * h;
  for (int i = 0; i < body_.particleCount(); ++i) {
    if (body_.isHeld(i)) continue;
    const std::size_t g = std::size_t(groups_[i]);
    mass[g] += m[i];
    groupVelocity_[g] += m[i] * (v[i] + fall);
  }
  for (std::size_t g = 0; g < mass.size(); ++g)
    if (mass[g] > 0) groupVelocity_[g] /= mass[g];
}

void FractureBody::startPushes(double dt) {
  moverMotion_.clear();
  contactMotion_.assign(contacts_.size(), -1);
  coreSubsteps_ = body_.settings().substeps;
  coreStep_ = dt;
  if (std::none_of(contactMovers_.begin(), contactMovers_.end(), [](const btRigidBody* b) { return b; })) return;
  const double h = dt / coreSubsteps_;
  measureGroupVelocities(h);
  for (std::size_t k = 0; k < contacts_.size(); ++k) {
    btRigidBody* b = contactMovers_[k];
    if (!b) continue;
    auto at = std::find_if(moverMotion_.begin(), moverMotion_.end(), [&](const MoverMotion& m) { return m.body == b; });
    if (at == moverMotion_.end()) {
      MoverMotion m;
      m.body = b;
      m.velocity = toVec3(b->getLinearVelocity());
      m.spin = toVec3(b->getAngularVelocity());
      m.endCentre = toVec3(b->getCenterOfMassPosition());
      m.endRotation = toMat3(b->getWorldTransform().getBasis());
      m.inverseInertia = toMat3(b->getInvInertiaTensorWorld());
      // Bullet has moved it over the whole step; the first substep ends (N − 1)·h before that.
      const double back = (coreSubsteps_ - 1) * h;
      if (back > 0) {
        m.shift = -back * m.velocity;
        m.turn = turnBy(-back * m.spin);
      }
      at = moverMotion_.insert(moverMotion_.end(), m);
    }
    contactMotion_[k] = int(at - moverMotion_.begin());
  }
  if (coreSubsteps_ > 1) {
    contactsFound_ = contacts_;
    pushInSubstep(-1, {});  // the first substep's contacts, where it sees the bodies
  }
}

std::span<const ParticleContact> FractureBody::pushInSubstep(int substep, std::span<const Vec3> j) {
  const double h = coreStep_ / coreSubsteps_;
  if (substep >= 0) {
    // This substep's pushes, at the arm that exchanges angular momentum exactly (see pushMovers).
    const std::span<const Vec3> x = body_.positions();
    std::vector<Vec3> linear(moverMotion_.size(), Vec3::Zero()), angular(moverMotion_.size(), Vec3::Zero());
    for (std::size_t k = 0; k < contacts_.size(); ++k) {
      const int m = contactMotion_[k];
      if (m < 0 || j[k].isZero()) continue;
      const MoverMotion& b = moverMotion_[std::size_t(m)];
      const int i = contacts_[k].particle;
      const Vec3 y = x[i] + h * (b.velocity - groupVelocity_[std::size_t(groups_[i])]);
      linear[std::size_t(m)] -= j[k];
      angular[std::size_t(m)] += (y - (b.endCentre + b.shift)).cross(-j[k]);
    }
    const bool last = substep + 1 == coreSubsteps_;
    for (std::size_t m = 0; m < moverMotion_.size(); ++m) {
      MoverMotion& b = moverMotion_[m];
      b.linear += linear[m];
      b.angular += angular[m];
      if (last) {  // pushMovers moves its pose by them, with the rolling couple
        b.lastLinear = linear[m];
        b.lastAngular = angular[m];
        continue;
      }
      // The push gives the body its velocity change over this substep (as pushMovers does after the last),
      // then the body moves on over the next with its velocities.
      const btRigidBody& r = *b.body;
      const Vec3 dv = toVec3(r.getLinearFactor()).cwiseProduct(linear[m]) * double(r.getInvMass());
      const Vec3 dw = toVec3(r.getAngularFactor()).cwiseProduct(b.inverseInertia * angular[m]);
      b.velocity += dv;
      b.spin += dw;
      b.shift += h * dv + h * b.velocity;
      b.turn = turnBy(h * b.spin) * turnBy(h * dw) * b.turn;
    }
    if (last) return contacts_;
    measureGroupVelocities(h);
  }
  // Each contact with a body moves with it, from the pose it was found at to where this substep sees it.
  for (std::size_t k = 0; k < contacts_.size(); ++k) {
    const int m = contactMotion_[k];
    if (m < 0) continue;
    const MoverMotion& b = moverMotion_[std::size_t(m)];
    const ParticleContact& found = contactsFound_[k];
    ParticleContact& c = contacts_[k];
    const Vec3 centre = b.endCentre + b.shift;
    c.point = centre + b.turn * (found.point - b.endCentre);
    c.normal = (b.turn * found.normal).normalized();
    c.velocity = b.velocity + b.spin.cross(c.point - centre);
  }
  return contacts_;
}

Body::SubstepContacts FractureBody::substepHook() {
  if (moverMotion_.empty()) return {};
  return [this](int substep, std::span<const Vec3> j) { return pushInSubstep(substep, j); };
}

void FractureBody::stepCore(double dt) {
  startPushes(dt);
  body_.step(dt, contacts_, substepHook(), *tasks_);
}

void FractureBody::pushMovers(btScalar dt) {
  rememberPushedFaces();
  // Each dynamic body gets the opposite of what its contacts gave the particles, summed over the core
  // substeps (pushInSubstep), once. The particles' angular momentum changed by Σ (x′ − h·v̄)×j per substep
  // (x′ their positions after it, v̄ their fragment's velocity before it: the core's positions move with
  // the pushes); the body's changes by −Σ y×j + h·V×J when pushed at y (V its velocity in the substep):
  // so y = x′ + h·(V − v̄) exchanges it exactly.
  (void)dt;  // the step's length is coreStep_, in double (a contact substep's dt is rounded to btScalar)
  const double h = coreStep_ / coreSubsteps_;
  const std::span<const Vec3> j = body_.contactImpulses();
  const std::span<const Vec3> x = body_.positions();
  // Rolling resistance between each body and the fragments it touches: a couple, −L to the body, +L to
  // the fragment as a rigid spin (its particles' linear momentum unchanged), so nothing is lost.
  std::vector<std::pair<btRigidBody*, Vec3>> spins;
  for (const MoverMotion& m : moverMotion_)
    if (!m.linear.isZero() || !m.angular.isZero())
      spins.emplace_back(m.body, toVec3(m.body->getAngularVelocity()) +
                                     toVec3(m.body->getAngularFactor()).cwiseProduct(m.inverseInertia * m.angular));
  std::vector<Vec3> couple(moverMotion_.size(), Vec3::Zero());
  for (const RollingCouple& c : rollingCouples(body_, groups_, contacts_, contactMovers_, j, coupling_.contactRolling, spins)) {
    if (c.impulse.isZero()) continue;
    const auto at = std::find_if(moverMotion_.begin(), moverMotion_.end(), [&](const MoverMotion& m) { return m.body == c.body; });
    couple[std::size_t(at - moverMotion_.begin())] -= c.impulse;
    for (int i = 0; i < body_.particleCount(); ++i)
      if (groups_[std::size_t(i)] == c.group && !body_.isHeld(i)) body_.addVelocity(i, c.spin.cross(x[i] - c.centre));
  }
  // In double, as btRigidBody::applyImpulse would (its linear and angular factors included); the pose
  // moved as the substeps moved it (from its pose now: another body of a group may have pushed it too),
  // and by the last substep's velocity change.
  for (std::size_t k = 0; k < moverMotion_.size(); ++k) {
    const MoverMotion& m = moverMotion_[k];
    if (m.linear.isZero() && m.angular.isZero()) continue;
    btRigidBody& b = *m.body;
    if (std::find(pushingMovers_.begin(), pushingMovers_.end(), &b) == pushingMovers_.end()) pushingMovers_.push_back(&b);
    const Vec3 linearFactor = toVec3(b.getLinearFactor()), angularFactor = toVec3(b.getAngularFactor());
    const Vec3 angular = m.angular + couple[k];
    b.setLinearVelocity(toBt(toVec3(b.getLinearVelocity()) + linearFactor.cwiseProduct(m.linear) * double(b.getInvMass())));
    b.setAngularVelocity(toBt(toVec3(b.getAngularVelocity()) + angularFactor.cwiseProduct(m.inverseInertia * angular)));
    const Vec3 dv = coreSubsteps_ > 1 ? Vec3(linearFactor.cwiseProduct(m.lastLinear) * double(b.getInvMass()))
                                      : Vec3(linearFactor.cwiseProduct(m.linear) * double(b.getInvMass()));
    const Vec3 dw = angularFactor.cwiseProduct(m.inverseInertia * (coreSubsteps_ > 1 ? Vec3(m.lastAngular + couple[k]) : angular));
    const btTransform& t = b.getWorldTransform();
    const btTransform moved(toBtBasis(turnBy(dw * h) * (m.turn * toMat3(t.getBasis()))),
                            toBt(toVec3(t.getOrigin()) + m.shift + dv * h));
    b.setWorldTransform(moved);
    b.setInterpolationWorldTransform(moved);
    b.setInterpolationLinearVelocity(b.getLinearVelocity());
    b.setInterpolationAngularVelocity(b.getAngularVelocity());
    b.activate();
  }
}

}  // namespace cleave::bullet
