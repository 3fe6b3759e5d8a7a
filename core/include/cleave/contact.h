// ParticleContact: a half-space a particle must stay out of during one Body::step (an explicit input of
// the step, e.g. from a collision detector), with Coulomb friction.
#pragma once

#include "cleave/types.h"

namespace cleave {

// Particle `particle` must end each shape-matching pass on the positive side of the plane through
// `point` with normal `normal` (n·(x − point) ≥ 0); while it is pushed out, its tangential motion
// relative to the surface is cut by up to friction × the push (Coulomb). Position-level and inelastic:
// a particle that hits the plane stops along the normal. Several contacts of one particle are applied
// in the order given; contacts of different particles are independent, so the result does not
// depend on their order in the input nor on the task system's threads.
struct ParticleContact {
  int particle = -1;
  Vec3 point = Vec3::Zero();         // m, world: a point of the obstacle's surface at the end of the step
  Vec3 normal = Vec3::UnitY();       // unit, world: out of the obstacle
  Vec3 velocity = Vec3::Zero();      // m/s, world: the obstacle surface's velocity there (friction only)
  double friction = 0.5;             // Coulomb coefficient μ ≥ 0 (dimensionless)
  // Rolling resistance (m, ≥ 0): the spin of the particle's group (its angular momentum about its centre
  // of mass) is cut by up to this × the contact's normal impulse per step, as Bullet's rolling friction
  // does, so that a ball or a rocking body comes to rest. 0: none.
  double rolling = 0;
  // Two-way contacts (1/kg, ≥ 0): the obstacle's effective inverse mass at the point along the normal,
  // 1/M + (r×n)ᵀI⁻¹(r×n) for a rigid body. Each push is then shared, the particle taking
  // (1/m)/(1/m + this) of it and the obstacle's surface giving way by the rest (Müller et al. 2020, XPBD
  // rigid coupling); the caller applies the opposite of contactImpulses() to the obstacle at the particle.
  // An obstacle with several contacts should have this times their count (mass splitting). 0: immovable.
  double obstacleInverseMass = 0;
  // A surface triangle's contact, for an obstacle that fits between particles: three consecutive contacts
  // with the same face ≥ 0, one per particle of the triangle, each with its barycentric weight (the three
  // sum to 1) and the same point, normal and obstacleInverseMass. The triangle's point Σ weight·x must stay
  // out, the push shared by the three particles by weight/mass, with Coulomb friction at that point (the
  // first's friction and velocity); no rolling. -1: a contact of its particle alone.
  int face = -1;
  double weight = 1;  // dimensionless, in [0, 1]
};

// Contacts Body::step ignores (and counts in StepStats::contactsIgnored): a particle index out of
// range, a non-finite or out-of-bounds point or velocity, a normal whose length is not 1 within this,
// or a negative or non-finite friction, rolling resistance or obstacle inverse mass; a face's three
// contacts when one of them is refused, they are not consecutive with distinct particles, or their
// weights are not in [0, 1] summing to 1 within this.
constexpr double kContactNormalTolerance = 1e-6;

}  // namespace cleave
