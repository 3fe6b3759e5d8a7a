#include "group_motion.h"

#include <cmath>

#include "cleave/rotation.h"

namespace cleave {

namespace {

// Inertia eigenvalues below this fraction of the largest count as zero (no spin about that axis).
constexpr double kInertiaRelativeThreshold = 1e-12;
// The largest turn a step predicts (rad): a faster spin is turned this far and moves on straight lines
// beyond it, as no spin the step resolves turns further (and a wildly deforming fragment's I⁻¹L,
// which is no rigid spin, cannot turn its prediction around).
constexpr double kMaxTurn = 0.5;
// The energy projection stops once ½ u·I⁻¹u is this close to its target, relative (rounding).
constexpr double kEnergyTolerance = 1e-15;
constexpr int kProjectionSteps = 4;

Mat3 inertiaInverse(const Mat3& second) {
  return pseudoInverseSymmetric(second.trace() * Mat3::Identity() - second, kInertiaRelativeThreshold);
}

Mat3 cross(const Vec3& w) {
  Mat3 k;
  k << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return k;
}

// GroupSums for positions r(i) and velocities u(i), in two passes (the centres first, then the moments
// about them: their rounding scales with the group's size, not with its distance from the origin).
// Groups marked in `held` are skipped (their sums stay zero): no step of the rigid motion reads them.
template <class R, class U>
void sumGroups(const std::vector<int>& group, int groupCount, const std::vector<double>& mass,
               const std::vector<std::uint8_t>& held, const R& r, const U& u, GroupSums& out) {
  out.mass.assign(groupCount, 0.0);
  out.centre.assign(groupCount, Vec3::Zero());
  out.velocity.assign(groupCount, Vec3::Zero());
  out.angular.assign(groupCount, Vec3::Zero());
  out.second.assign(groupCount, Mat3::Zero());
  // A run of one group's particles (a group's particles are mostly contiguous) sums into locals,
  // loaded at its start and stored at its end: the same adds in the same order, kept in registers.
  const int n = static_cast<int>(group.size());
  auto skipRun = [&](int& i) {  // past a held group's run: true if it was one
    const int g = group[i];
    if (!held[g]) return false;
    while (i < n && group[i] == g) ++i;
    return true;
  };
  for (int i = 0; i < n;) {
    if (skipRun(i)) continue;
    const int g = group[i];
    double m = out.mass[g];
    Vec3 centre = out.centre[g], velocity = out.velocity[g];
    for (; i < n && group[i] == g; ++i) {
      m += mass[i];
      centre += mass[i] * r(i);
      velocity += mass[i] * u(i);
    }
    out.mass[g] = m;
    out.centre[g] = centre;
    out.velocity[g] = velocity;
  }
  for (int g = 0; g < groupCount; ++g) {
    const double inv = out.mass[g] > 0 ? 1.0 / out.mass[g] : 0.0;
    out.centre[g] *= inv;
    out.velocity[g] *= inv;
  }
  for (int i = 0; i < n;) {
    if (skipRun(i)) continue;
    const int g = group[i];
    const Vec3 centre = out.centre[g], velocity = out.velocity[g];
    Vec3 angular = out.angular[g];
    Mat3 second = out.second[g];
    for (; i < n && group[i] == g; ++i) {
      const Vec3 d = r(i) - centre;
      angular += mass[i] * d.cross(u(i) - velocity);
      second.noalias() += mass[i] * d * d.transpose();
    }
    out.angular[g] = angular;
    out.second[g] = second;
  }
}

// The rotation over h of a free rigid body with angular momentum l, inverse inertia iInv (world axes)
// and ω = iInv·l: exp(h·ω), then turned by the least rotation that puts Rᵀl back on the energy
// ellipsoid u·iInv·u = l·iInv·l of the sphere |u| = |l|, by a few Newton steps along the sphere (on
// unit vectors and iInv over its largest entry: no overflow whatever the scales). The explicit
// rotation's energy error is of second order in its turn, and so is the correction: one reaching
// further than the turn times the explicit rotation's own move of Rᵀl/|l| is not made (near a
// principal axis the gradient vanishes and the explicit rotation is already right).
Mat3 freeRotation(const Vec3& l, const Mat3& iInv, const Vec3& omega, double h) {
  const double angle = omega.norm() * h;
  const double lNorm = l.norm();
  const double scale = iInv.cwiseAbs().maxCoeff();
  if (!(angle > 0 && lNorm > 0 && scale > 0)) return Mat3::Identity();
  const Mat3 explicitR = Eigen::AngleAxisd(angle, omega / omega.norm()).toRotationMatrix();
  const Mat3 m = iInv / scale;
  const Vec3 l1 = l / lNorm;
  const double target = 0.5 * l1.dot(m * l1);
  const Vec3 u0 = explicitR.transpose() * l1;
  const double reach = angle * (u0 - l1).norm();
  Vec3 u = u0;
  for (int k = 0; k < kProjectionSteps; ++k) {
    const Vec3 mu = m * u;
    const double f = 0.5 * u.dot(mu) - target;
    if (!(std::abs(f) > kEnergyTolerance * target)) break;
    const Vec3 grad = mu - u.dot(mu) * u;  // ∇(½ u·M u) along the unit sphere
    const double gradNorm = grad.norm();
    if (!(std::abs(f) <= reach * gradNorm)) break;  // a Newton step beyond the reach (or none)
    const Vec3 next = (u - (f / gradNorm) * (grad / gradNorm)).normalized();
    if (!((next - u0).norm() <= reach)) break;
    u = next;
  }
  // Rᵀl = |l|·u: R = explicitR·S with S u = u0.
  return explicitR * Quat::FromTwoVectors(u, u0).toRotationMatrix();
}

}  // namespace

void measureGroupMotion(const std::vector<int>& group, int groupCount, const std::vector<double>& mass,
                        const std::vector<std::uint8_t>& heldParticle, const Vec3& origin, const std::vector<Vec3>& x,
                        const std::vector<Vec3>& p, double h, GroupMotion& motion) {
  const double invH = 1.0 / h;
  motion.held.assign(groupCount, 0);
  for (int i = 0; i < static_cast<int>(group.size()); ++i)
    if (heldParticle[i]) motion.held[group[i]] = 1;
  sumGroups(
      group, groupCount, mass, motion.held, [&](int i) -> Vec3 { return x[i] - origin; },
      [&](int i) -> Vec3 { return (p[i] - (x[i] - origin)) * invH; }, motion.predicted);
  motion.spin.assign(groupCount, Vec3::Zero());
  motion.rotation.assign(groupCount, Mat3::Identity());
  motion.inverseInertia.assign(groupCount, Mat3::Zero());
  for (int g = 0; g < groupCount; ++g) {
    if (motion.held[g]) continue;
    const Mat3 iInv = motion.inverseInertia[g] = inertiaInverse(motion.predicted.second[g]);
    const Vec3 l = motion.predicted.angular[g];
    const Vec3 omega = iInv * l;
    const double turn = omega.norm() * h;
    if (!(turn > 0)) continue;
    if (turn <= kMaxTurn) {
      motion.spin[g] = omega;
      motion.rotation[g] = freeRotation(l, iInv, omega, h);
    } else {
      motion.spin[g] = omega * (kMaxTurn / turn);
      motion.rotation[g] = Eigen::AngleAxisd(kMaxTurn, omega / omega.norm()).toRotationMatrix();
    }
  }
}

void rotateOffsets(int begin, int end, const std::vector<int>& group, const GroupMotion& motion, double h,
                   const Vec3& origin, const std::vector<Vec3>& x, std::vector<Vec3>& p) {
  // The group's motion is read once per run of its particles (p could alias it otherwise).
  for (int i = begin; i < end;) {
    const int g = group[i];
    if (motion.held[g]) {
      ++i;
      continue;
    }
    const Mat3 r = motion.rotation[g];
    const Vec3 c = motion.predicted.centre[g], spin = motion.spin[g];
    for (; i < end && group[i] == g; ++i) {
      const Vec3 d = (x[i] - origin) - c;
      p[i] += (r * d - d) - h * spin.cross(d);
    }
  }
}

void advanceWarmStarts(int begin, int end, const Clusters& clusters, const std::vector<int>& group,
                       const GroupMotion& motion, std::vector<Quat>& warm) {
  // The group's quaternion is rebuilt only where the group changes (as in transportVelocities).
  int last = -1;
  Quat turn = Quat::Identity();
  for (int c = begin; c < end; ++c) {
    const int k0 = clusters.memberOffsets[c];
    if (k0 == clusters.memberOffsets[c + 1]) continue;
    const int g = group[clusters.members[k0]];
    if (motion.held[g]) continue;
    if (g != last) {
      turn = Quat(motion.rotation[g]);
      last = g;
    }
    warm[c] = (turn * warm[c]).normalized();
  }
}

void transportVelocities(int begin, int end, const std::vector<int>& group, const GroupMotion& motion, double h,
                         double decay, const Vec3& origin, const std::vector<Vec3>& x, std::vector<Vec3>& v) {
  // The group's matrix is rebuilt only where the group changes (a group's particles are mostly
  // contiguous).
  int last = -1;
  Mat3 t = Mat3::Zero();
  Vec3 c = Vec3::Zero();
  for (int i = begin; i < end; ++i) {
    const int g = group[i];
    if (motion.held[g]) continue;
    if (g != last) {
      const Mat3& r = motion.rotation[g];
      t = decay * (r * cross(motion.spin[g]) * r.transpose() - (Mat3::Identity() - r.transpose()) / h);
      c = motion.predicted.centre[g] + h * motion.predicted.velocity[g];
      last = g;
    }
    v[i] += t * ((x[i] - origin) - c);
  }
}

void measureMomentaLoss(const std::vector<int>& group, int groupCount, const std::vector<double>& mass, double decay,
                        const Vec3& origin, const std::vector<Vec3>& x, const std::vector<Vec3>& v,
                        std::span<const int> impulseParticle, std::span<const Vec3> impulse,
                        std::span<const double> rolling, GroupMotion& motion) {
  const GroupSums& before = motion.predicted;
  GroupSums& after = motion.after;
  sumGroups(
      group, groupCount, mass, motion.held, [&](int i) -> Vec3 { return x[i] - origin; },
      [&](int i) -> Vec3 { return v[i]; }, after);
  // The contacts' impulses per group, in the order given (serial: no thread changes the sums).
  std::vector<Vec3>& linear = motion.contactLinear;
  std::vector<Vec3>& angular = motion.contactAngular;
  std::vector<double>& budget = motion.rollingBudget;
  linear.assign(groupCount, Vec3::Zero());
  angular.assign(groupCount, Vec3::Zero());
  budget.assign(groupCount, 0.0);
  for (int k = 0; k < static_cast<int>(impulse.size()); ++k) {
    if (impulse[k].isZero()) continue;
    const int i = impulseParticle[k];
    const int g = group[i];
    if (motion.held[g]) continue;  // gets nothing back
    linear[g] += impulse[k];
    angular[g] += ((x[i] - origin) - after.centre[g]).cross(impulse[k]);
    budget[g] += rolling[k];
  }
  // Δv̄ and Δω per group, into after.velocity and after.angular (the sums are not needed past this).
  for (int g = 0; g < groupCount; ++g) {
    if (motion.held[g]) continue;
    const double invMass = after.mass[g] > 0 ? 1.0 / after.mass[g] : 0.0;
    const bool pushed = !linear[g].isZero() || !angular[g].isZero();  // untouched groups: no +0 to flip a −0
    after.velocity[g] = decay * (pushed ? Vec3(before.velocity[g] + linear[g] * invMass) : before.velocity[g]) -
                        after.velocity[g];
    Vec3 target = decay * (pushed ? Vec3(before.angular[g] + angular[g]) : before.angular[g]);
    if (budget[g] > 0) {  // rolling resistance
      const double spin = target.norm();
      target *= spin > budget[g] ? 1.0 - budget[g] / spin : 0.0;
    }
    after.angular[g] = inertiaInverse(after.second[g]) * (target - after.angular[g]);
  }
}

void restoreMomenta(int begin, int end, const std::vector<int>& group, const GroupMotion& motion, double maxSpeed,
                    const Vec3& origin, const std::vector<Vec3>& x, const std::vector<Vec3>& vIn,
                    std::vector<Vec3>& vOut) {
  const GroupSums& after = motion.after;
  for (int i = begin; i < end;) {
    const int g = group[i];
    if (motion.held[g]) {
      vOut[i] = vIn[i];
      ++i;
      continue;
    }
    const Vec3 dv = after.velocity[g], dw = after.angular[g], c = after.centre[g];  // once per run (v could alias them)
    for (; i < end && group[i] == g; ++i) {
      Vec3 vi = vIn[i] + dv + dw.cross((x[i] - origin) - c);
      const double speed2 = vi.squaredNorm();
      if (speed2 > maxSpeed * maxSpeed) vi *= maxSpeed / std::sqrt(speed2);
      vOut[i] = vi;
    }
  }
}

}  // namespace cleave
