#include "rolling_couples.h"

#include <algorithm>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "cleave/bullet/precision.h"

namespace cleave::bullet {

std::vector<RollingCouple> rollingCouples(const Body& body, const std::vector<int>& group,
                                          std::span<const ParticleContact> contacts,
                                          std::span<btRigidBody* const> movers, std::span<const Vec3> impulses,
                                          double rolling, const std::vector<std::pair<btRigidBody*, Vec3>>& spins) {
  std::vector<RollingCouple> couples;
  if (!(rolling > 0)) return couples;
  std::vector<double> normalImpulse;  // N·s per couple
  for (std::size_t k = 0; k < contacts.size(); ++k) {
    btRigidBody* b = movers[k];
    if (!b) continue;
    const double jn = contacts[k].normal.dot(impulses[k]);
    if (!(jn > 0)) continue;
    const int g = group[std::size_t(contacts[k].particle)];
    auto at = std::find_if(couples.begin(), couples.end(), [&](const RollingCouple& c) { return c.body == b && c.group == g; });
    if (at == couples.end()) {
      couples.push_back({b, g});
      normalImpulse.push_back(0);
      at = couples.end() - 1;
    }
    normalImpulse[std::size_t(at - couples.begin())] += jn;
  }
  const std::span<const Vec3> x = body.positions(), v = body.velocities();
  const std::span<const double> m = body.masses();
  for (std::size_t c = 0; c < couples.size(); ++c) {
    RollingCouple& rc = couples[c];
    // The fragment's free particles: mass, centre, inertia and angular momentum about the centre.
    // A fragment with a held particle is held in place: it takes the couple as a support does, unturned.
    double mass = 0;
    bool heldFragment = false;
    Vec3 centre = Vec3::Zero();
    for (int i = 0; i < body.particleCount(); ++i) {
      if (group[std::size_t(i)] != rc.group) continue;
      if (body.isHeld(i)) heldFragment = true;
      else mass += m[i], centre += m[i] * x[i];
    }
    Mat3 fragmentInverse = Mat3::Zero();
    Vec3 fragmentSpin = Vec3::Zero();
    if (mass > 0 && !heldFragment) {
      centre /= mass;
      Mat3 inertia = Mat3::Zero();
      Vec3 momentum = Vec3::Zero();
      for (int i = 0; i < body.particleCount(); ++i) {
        if (group[std::size_t(i)] != rc.group || body.isHeld(i)) continue;
        const Vec3 d = x[i] - centre;
        inertia.noalias() += m[i] * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
        momentum += m[i] * d.cross(v[i]);
      }
      const Eigen::LDLT<Mat3> solve(inertia);
      if (solve.info() == Eigen::Success && solve.isPositive() && inertia.determinant() > 0) {
        fragmentInverse = solve.solve(Mat3::Identity());
        fragmentSpin = fragmentInverse * momentum;
      }
    }
    const btRigidBody& b = *rc.body;
    const Mat3 bodyInverse = toVec3(b.getAngularFactor()).asDiagonal() * toMat3(b.getInvInertiaTensorWorld());
    Vec3 bodySpin = toVec3(b.getAngularVelocity());
    for (const auto& [sb, s] : spins)
      if (sb == rc.body) bodySpin = s;
    const Mat3 both = bodyInverse + fragmentInverse;
    const Eigen::FullPivLU<Mat3> lu(both);
    Vec3 impulse = lu.rank() == 3 ? Vec3(lu.solve(bodySpin - fragmentSpin)) : Vec3::Zero();
    const double limit = rolling * normalImpulse[c], size = impulse.norm();
    if (size > limit) impulse *= limit / size;
    rc.impulse = impulse;
    rc.spin = fragmentInverse * impulse;
    rc.centre = centre;
  }
  return couples;
}

}  // namespace cleave::bullet
