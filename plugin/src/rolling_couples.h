// Rolling resistance between a dynamic Bullet body and a fragment it touches at the particles: an angular
// impulse couple that opposes their relative spin, as Bullet's rolling friction does between two bodies.
#pragma once

#include <span>
#include <vector>

#include <BulletDynamics/Dynamics/btRigidBody.h>

#include "cleave/body.h"

namespace cleave::bullet {

struct RollingCouple {
  btRigidBody* body = nullptr;  // the Bullet body; it gets −impulse
  int group = -1;               // the fragment; it gets +impulse as a rigid spin about its centre
  Vec3 impulse = Vec3::Zero();  // N·m·s
  Vec3 spin = Vec3::Zero();     // rad/s: the fragment's angular velocity change, I⁻¹·impulse
  Vec3 centre = Vec3::Zero();   // m: the fragment's centre of mass (its free particles')
};

// One couple per (body, fragment) pair with contacts that pushed (Σ max(0, n·j) > 0), in order of first
// contact. L = (I_b⁻¹ + I_f⁻¹)⁻¹ (ω_b − ω_f) stops the relative spin, cut to at most rolling × the pair's
// normal impulse (m × N·s), so the kinetic energy never grows; ω_b is `spin(body)` (its angular
// velocity after the contacts' push) and I_b⁻¹ its world inverse inertia with its angular factor, ω_f =
// I_f⁻¹ L_f of the fragment's free (not held) particles; a fragment with a held particle is a support
// (I_f⁻¹ = 0, spin 0). No linear impulse arises.
std::vector<RollingCouple> rollingCouples(const Body& body, const std::vector<int>& group,
                                          std::span<const ParticleContact> contacts,
                                          std::span<btRigidBody* const> movers, std::span<const Vec3> impulses,
                                          double rolling, const std::vector<std::pair<btRigidBody*, Vec3>>& spins);

}  // namespace cleave::bullet
