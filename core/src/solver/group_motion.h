// Each particle group's rigid motion through Body::step, so that a free body keeps its momenta.
//
// Shape matching with exact best-fit rotations exerts no net force or torque (Müller et al. 2005), but
// the step around it loses spin: the prediction moves particles on straight lines (a spinning group
// comes out stretched and turned short), the passes pull it back onto the goals (at stiffness α, in
// finitely many passes, with a warm-started rotation that lags), and the velocity (p − x)/h of a
// turning particle is a chord, not the tangent. So per group holding no held particle (pinned, asleep or carried):
//  1. from the predicted motion (after forces) take its angular momentum L about its centre of mass
//     and its inertia I, and its rotation R over the step: exp(h·ω), ω = I⁻¹L, turned (by the least
//     rotation) so that ½ L·I′⁻¹L with the turned inertia I′ = R I Rᵀ stays as it was, as the free
//     rigid body keeps it (projection onto that invariant: Hairer, Lubich, Wanner 2006, §IV.4); a turn
//     beyond kMaxTurn (group_motion.cpp) is cut to it;
//  2. predict the offsets from the centre turned by R instead of moved along h·(ω × d) (rotateOffsets),
//     and start the warm quaternion of its clusters from their last rotation turned by R
//     (advanceWarmStarts): a rigidly spinning group then reaches its goals exactly, by any method,
//     source, stiffness or pass count;
//  3. after the velocity update, replace the chord of that rigid turn by its tangent at the end
//     (transportVelocities: + (R[ω]×Rᵀ − (I − Rᵀ)/h)(x − c′), with c′ the centre moved by h·v̄);
//  4. give back what the passes took: v += Δω × (x − c), I·Δω = e^(−d·h)·L − L′, with L′, c and I the
//     group's after the update, which changes neither the group's linear momentum nor its relative
//     motion; and the rounding the passes left in its linear momentum, as a uniform Δv̄
//     (measureMomentaLoss, restoreMomenta).
// Pins, forces, gravity, damping, velocities set before the step and contacts in the passes change the momenta as they
// should: the predicted motion includes them, and the restoration only returns the passes' loss.
// Every sum over particles runs in particle order on one thread (the per-particle passes are
// independent), so results do not depend on the task system's threads.
#pragma once

#include <cstdint>
#include <vector>

#include <span>

#include "cleave/clusters.h"
#include "cleave/types.h"

namespace cleave {

// Sums over each group's particles (#G each), positions relative to the step's origin: mass, centre
// of mass, mean velocity, and about those the angular momentum and the second moment
// Σ m (x − c)(x − c)ᵀ (the inertia tensor is its trace·I minus it). Zero for a held group: it gets no
// rigid treatment, so nothing reads them (a pinned body skips the two serial sums of its step).
struct GroupSums {
  std::vector<double> mass;    // kg
  std::vector<Vec3> centre;    // m
  std::vector<Vec3> velocity;  // m/s
  std::vector<Vec3> angular;   // kg·m²/s
  std::vector<Mat3> second;    // kg·m²
};

struct GroupMotion {
  GroupSums predicted;  // of the predicted motion
  GroupSums after;      // after the velocity update (measureMomentaLoss's scratch; then what it gives back)
  // The rigid turn over the step: held (a held particle: no rigid treatment), ω and R (zero and
  // identity where held or not spinning).
  std::vector<std::uint8_t> held;
  std::vector<Vec3> spin;  // rad/s
  std::vector<Mat3> rotation;
  // The predicted motion's inverse inertia about its centre per free group (zero where held), taken once
  // for the spin and kept for the contacts' friction balance.
  std::vector<Mat3> inverseInertia;
  // measureMomentaLoss's scratch: the contacts' impulse and its moment about c′ per group.
  std::vector<Vec3> contactLinear;   // N·s
  std::vector<Vec3> contactAngular;  // N·m·s
  std::vector<double> rollingBudget;  // N·m·s
};

// Fills `motion` from positions x − o and predicted velocities (p − (x − o))/h (step 1 above).
void measureGroupMotion(const std::vector<int>& group, int groupCount, const std::vector<double>& mass,
                        const std::vector<std::uint8_t>& heldParticle, const Vec3& origin, const std::vector<Vec3>& x,
                        const std::vector<Vec3>& p, double h, GroupMotion& motion);

// Particles [begin, end): p += (R − I − h[ω]×)(x − o − c) (step 2).
void rotateOffsets(int begin, int end, const std::vector<int>& group, const GroupMotion& motion, double h,
                   const Vec3& origin, const std::vector<Vec3>& x, std::vector<Vec3>& p);

// Clusters [begin, end): warm ← R·warm, R of the group of the cluster's first member (step 2).
void advanceWarmStarts(int begin, int end, const Clusters& clusters, const std::vector<int>& group,
                       const GroupMotion& motion, std::vector<Quat>& warm);

// Particles [begin, end), after updateVelocities (x the new positions):
// v += decay·(R[ω]×Rᵀ − (I − Rᵀ)/h)(x − o − c − h·v̄) (step 3).
void transportVelocities(int begin, int end, const std::vector<int>& group, const GroupMotion& motion, double h,
                         double decay, const Vec3& origin, const std::vector<Vec3>& x, std::vector<Vec3>& v);

// Step 4, what to give back to every group not held: Δv̄ = decay·(v̄ + J/M) − v̄′ and
// I·Δω = decay·(L + Σ r × j) − L′ (primes: the sums at (x, v)), into motion.after's velocity and angular, and
// its centre c. J = Σ j are the impulses the contacts gave the group's particles in the passes (impulse[k]
// on particle impulseParticle[k], N·s, summed in that order; r its final offset from c′), which the passes'
// loss must not take back; then |decay·(L + Σ r × j)| is cut by up to Σ rolling[k] (N·m·s, the contacts'
// rolling resistance times their normal impulse), along it.
// A group whose inertia is singular about an axis (one particle, or collinear ones) gets no spin about
// it (pseudo-inverse).
void measureMomentaLoss(const std::vector<int>& group, int groupCount, const std::vector<double>& mass, double decay,
                        const Vec3& origin, const std::vector<Vec3>& x, const std::vector<Vec3>& v,
                        std::span<const int> impulseParticle, std::span<const Vec3> impulse,
                        std::span<const double> rolling, GroupMotion& motion);

// Particles [begin, end), after measureMomentaLoss: vOut = vIn + Δv̄ + Δω × (x − o − c) for groups not held,
// speeds clamped to maxSpeed again, vOut = vIn for held ones (per particle: any split of the range gives the
// same bits; vOut may be vIn).
void restoreMomenta(int begin, int end, const std::vector<int>& group, const GroupMotion& motion, double maxSpeed,
                    const Vec3& origin, const std::vector<Vec3>& x, const std::vector<Vec3>& vIn,
                    std::vector<Vec3>& vOut);

}  // namespace cleave
