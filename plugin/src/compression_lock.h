// The compression lock (BulletCouplingSettings::contactLock): a dynamic Bullet body that has dented a
// fragment deep enough stops closing on it, by inelastic impulses between the body, the dented particles
// and the fragment's rigid motion, before the core step.
#pragma once

#include <span>
#include <vector>

#include <BulletDynamics/Dynamics/btRigidBody.h>

#include "cleave/body.h"

namespace cleave::bullet {

struct CompressionLock {
  btRigidBody* body = nullptr;      // the Bullet body
  int group = -1;                   // the fragment
  Vec3 bodyLinear = Vec3::Zero();   // m/s: the body's velocity change
  Vec3 bodyAngular = Vec3::Zero();  // rad/s: its angular velocity change
  Vec3 linear = Vec3::Zero();       // m/s: the fragment's rigid velocity change (impulse / M)
  Vec3 spin = Vec3::Zero();         // rad/s: its rigid angular velocity change about `centre`
  Vec3 centre = Vec3::Zero();       // m: the fragment's centre of mass
};

// Per (dynamic body, fragment) pair with contacts, h the coming step: with n the pair's mean normal (out of
// the body), e the body's depth along n (its support distance from its centre of mass) and each contact
// particle's dent d_k = n_k·(x_i − g_i) (g_i where the fragment's best rigid fit to its rest shape puts it),
// once max d_k ≥ lock·e (the fragment's surface has closed that far round the body):
//  - each particle dented that deep that still moves on into the fragment relative to its rigid motion
//    (u = n_k·(v_i − V − ω×r_i) > 0) takes −λn_k and the fragment, as a rigid body at it, +λn_k, with
//    λ = u / (1/m_i − 1/M − (r_i×n_k)ᵀI⁻¹(r_i×n_k)): an internal inelastic impulse, in `change`;
//  - if the body still closes on the fragment's rigid motion at the mean contact point a (n·v_rel > 0),
//    J = K⁻¹ v_rel stops their relative motion there, K = (1/M_b + 1/M)·1 − [r_b]×I_b⁻¹[r_b]× − [r]×I⁻¹[r]×
//    (the arms from the centres at the step's start), in the returned locks.
// A locking material (Prager 1957, "On ideal locking materials"): rigid past that strain. Linear and angular
// momentum are exchanged exactly; each impulse is a projection in the mass metric onto one constraint, so
// the kinetic energy falls (by ½u²/w, ½v_relᵀK⁻¹v_rel). Fragments with a held particle, bodies that are not
// convex, and lock ≤ 0 are left out. `change` gets each particle's velocity change (zero elsewhere).
std::vector<CompressionLock> compressionLocks(const Body& body, const std::vector<int>& group,
                                              std::span<const ParticleContact> contacts,
                                              std::span<btRigidBody* const> movers, double lock, double h,
                                              std::vector<Vec3>& change);

}  // namespace cleave::bullet
