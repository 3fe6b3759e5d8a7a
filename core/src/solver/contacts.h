// Particle contacts inside the shape-matching passes: pure kernels over particle ranges [begin, end).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "cleave/contact.h"
#include "cleave/types.h"
#include "solver/group_motion.h"

namespace cleave {

// The step's valid contacts grouped by particle: particle i's are index[offsets[i] .. offsets[i+1]),
// indices into the input, in input order (a stable counting sort, serial).
struct ContactTable {
  std::vector<int> offsets;  // #V + 1
  std::vector<int> index;    // #valid contacts of one particle
  std::vector<int> faces;    // the first of each valid face's three contacts, in input order
  std::vector<int> touched;  // the particles with a valid contact, ascending (the passes visit only these)
  int ignored = 0;           // contacts refused (see kContactNormalTolerance)
  std::vector<std::uint8_t> single;  // scratch of buildContactTable, kept across steps
  std::vector<int> next;
};

// Builds `table` from the input; a contact on a held particle is kept (see the passes below).
void buildContactTable(std::span<const ParticleContact> contacts, int particleCount, ContactTable& table);

// Per particle i of [begin, end), per contact k of it in order, with p relative to origin o, for a free
// particle:
// with g = m·w (w the obstacle's inverse mass, 0 if immovable) and D = n·shift[k] the push so far:
// depth d = −n·(p + o − a) − g·D; if d > 0: p += d/(1 + g)·n (the obstacle gives way by the rest; Müller
// et al. 2020, "Detailed rigid body simulation with extended position based dynamics", eq. 2–4). Then, once
// the contact has pushed this step (D > 0), the tangential slip s of the relative motion (p − (x − o)) − h·u
// over the step, less the friction already applied, is cut by min(|s|/(1 + g), μD) (position-based Coulomb
// friction over the step, Macklin et al. 2014, "Unified particle physics for real-time applications",
// eq. 24); shift[k] += the change of p. A held particle (zero inverse mass) does not move: against a
// movable obstacle (w > 0) the obstacle gives way by all of it, shift[k] taking the push d/g that the
// same impulse would give a free particle, and friction min(|s|/g, μD) likewise (the limit 1/m → 0 of the
// above); against an immovable one nothing is done.
void projectContacts(int begin, int end, const ContactTable& table, std::span<const ParticleContact> contacts,
                     double h, const Vec3& origin, const std::vector<Vec3>& x, const std::vector<double>& mass,
                     const std::vector<std::uint8_t>& held, std::vector<Vec3>& p, std::vector<Vec3>& shift);

// Per face f of the table in order (serial: a face moves three particles), its contacts k, k+1, k+2 with
// particles i_j and weights b_j, w the obstacle's inverse mass and D = Σ m_j·n·shift[k+j] (the impulse × h
// so far): C = −n·(Σ b_j(p_j + o) − a) − w·D; if C > 0, λ = C / (Σ b_j²/m_j + w) and p_j += (b_j/m_j)·λ·n
// for the particles not held (Müller et al. 2020, eq. 2–4, the point's generalized inverse mass Σ b_j²/m_j,
// over the free vertices); shift[k+j] += (b_j/m_j)·λ·n for every vertex (a held one's kept in shift only,
// so the obstacle takes all of λ). Then Coulomb friction at the point with contact k's μ, as projectContacts
// does for a particle: its slip over the step relative to the surface (velocity × h), less the friction
// applied so far, is cut by λ_t = min(|slip| / (Σ b_j²/m_j + w), μ·D), shared as (b_j/m_j)·λ_t.
void projectFaceContacts(const ContactTable& table, std::span<const ParticleContact> contacts, double h,
                         const Vec3& origin, const std::vector<Vec3>& x, const std::vector<double>& mass,
                         const std::vector<std::uint8_t>& held, std::vector<Vec3>& p, std::vector<Vec3>& shift);

// After the passes, per free group: per particle, friction also resists the group's own deformation (a
// landing's squash, the sag under its weight), which an irregular mesh or clustering leaves uneven, and
// that net would walk a body at rest. So of the net tangential impulse F of its contacts with immovable
// obstacles (obstacleInverseMass 0; tangent to their mean normal n̄, r their centre, weighted by normal
// impulse) it keeps only what its rigid motion warrants (Coulomb's law on the fragment): with M, v̄ and ω
// its mass, mean velocity and spin brought into the step, J its other contact impulses, ū the obstacles'
// velocity, s = (I − n̄n̄ᵀ)(v̄ + J/M − ū) and s_ω = (I − n̄n̄ᵀ)(ω × r): F's part along s, from −M|s|
// (stopping it) to M·min(|s|, −s_ω·ŝ) (as far as the spin rolls the patch back: a rolling ball, the
// pivot of a tipping body once its centre moves). The change Δ goes to those contacts by normal impulse
// and to the group's positions as the translation move = h·Δ/M, so momentum changes by the recorded
// impulses. A patch whose normals spread beyond kFrictionPatchCosine (a corner) keeps its friction.
// `scratch`: its per-group sums, kept by the body so that a step with contacts allocates nothing here.
struct FrictionScratch;
void balanceFriction(const ContactTable& table, std::span<const ParticleContact> contacts, double h,
                     const std::vector<int>& group, const std::vector<double>& mass, const GroupMotion& motion,
                     const std::vector<Vec3>& p, std::vector<Vec3>& shift, std::vector<Vec3>& move,
                     FrictionScratch& scratch);

// balanceFriction's per-group contact patch: what it sums over a group's contacts with immovable obstacles.
struct FrictionPatch {
  double push = 0;               // N·s: Σ normal impulse
  Vec3 normal = Vec3::Zero();    // Σ normal impulse × normal
  Vec3 at = Vec3::Zero();        // Σ normal impulse × offset from the group's centre
  Vec3 velocity = Vec3::Zero();  // Σ normal impulse × obstacle velocity
  Vec3 other = Vec3::Zero();     // N·s: the group's contact impulses but the patch's friction
  Vec3 friction = Vec3::Zero();  // N·s: the patch's friction, Σ tangential impulse
  bool flat = false;
  Vec3 unit = Vec3::Zero();      // normal's direction, once the sums are taken (when flat)
};
struct FrictionScratch {
  std::vector<FrictionPatch> patch;  // #G
  std::vector<Vec3> delta;           // #G: the change of each group's friction (N·s)
  std::vector<Vec3> impulse;         // per contact: its impulse after the passes (N·s)
};

}  // namespace cleave
