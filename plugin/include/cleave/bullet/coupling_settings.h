// BulletCouplingSettings: how a cleave body appears in a Bullet world (proxies, filters, CCD, sleeping).
#pragma once

#include "cleave/result.h"
#include "cleave/settings.h"

namespace cleave::bullet {

struct BulletCouplingSettings {
  // Proxy regions: each fragment (particle group) is cut in rest space by a grid of about this cell
  // size; every cell becomes one convex hull of the fragment's proxy (a compound). ≤ 0: one hull.
  double regionSize = 0.5;     // m
  int minRegionParticles = 8;  // particles: cells with fewer join the nearest region of their fragment
  // true (default): contacts with Bullet's rigid bodies at the particles: static, kinematic and dynamic
  // ones, other cleave bodies' debris, and other cleave bodies' proxies when this body was created before
  // them (so each pair of cleave bodies meets once). Each substep every particle within reach of such an
  // object (what it can travel in the substep, plus `margin`) gets a contact with the object's nearest
  // surface point: closed forms for planes, boxes, spheres and capsules, libccd's GJK+EPA for other
  // convex shapes, the nearest child of a compound, the nearest triangle of a triangle mesh or heightfield.
  // The core enforces them inside its shape-matching passes (non-penetration, Coulomb friction with
  // `friction` × the object's; no restitution), so the particles that touch stop at once and the body
  // deforms, and can break, where it lands. A dynamic body shares each push by its effective inverse mass
  // at the point and gets the opposite impulse there (momentum exchanged exactly); a cleave body's proxy
  // passes its push to that body's particles, rigidly. The proxies ignore those objects
  // (setIgnoreCollisionCheck), so no contact is counted twice. Fragments of one body meet at the particles
  // too (docs/coupling.md).
  // false: the proxy coupling: each fragment's proxy takes its contacts in Bullet's solve, which sees the
  // fragment's full mass, and their impulses reach the particles as a rigid velocity change, so impacts
  // neither deform nor break the body.
  bool particleContacts = true;
  // m: rolling resistance of those contacts (ParticleContact::rolling) and of the couple between a dynamic
  // body and each fragment it touches (their relative spin cut by up to this × the normal impulse).
  double contactRolling = 0.01;
  // Fast dynamic bodies at the particles: while a dynamic Bullet body near a fragment moves more than
  // contactTravel × its bounding radius relative to the cleave body's centre of mass within one Bullet
  // substep, that substep of this body is split into as many contact substeps (at most
  // maxContactSubsteps), each finding the contacts again, stepping the core and pushing the body, which
  // moves on over it; so a fast small ball meets the surface a fraction of its size at a time. 0: off.
  double contactTravel = 0.5;   // dimensionless: a fraction of the moving body's bounding radius
  int maxContactSubsteps = 64;  // contact substeps per Bullet substep, ≥ 1
  // Heavy dynamic bodies: the allowed travel shrinks by √(M_body / M) for a body of mass M heavier than the
  // cleave body (Macklin et al. 2019's small steps for a large mass ratio), so a ball ten or a hundred
  // times a soft body's mass does not plough through it; a body pressing the particles then gets no more
  // contact substeps than in the last Bullet substep (so it gains no energy squeezing a body onto the
  // ground). Off by default: the finer substeps stiffen the body a ball hits, which then breaks less, and
  // a body under repeated throws can freeze (docs/coupling.md, "Heavy balls").
  bool heavyContactSubsteps = false;
  // Heavy dynamic bodies at the particles: once a dynamic Bullet body has dented a fragment by this
  // fraction of its own depth along the contacts' mean normal (measured against the fragment's best rigid
  // fit to its rest shape) and still closes on it, it stops moving relative to the fragment's rigid motion
  // at the contact, and the dented particles stop moving on into the fragment: inelastic impulses, momentum
  // exchanged exactly, kinetic energy never gained (a locking material; compression_lock.h). Without it a
  // ball as heavy as a soft body pushes its front through it (the body's passes cannot carry the ball's
  // momentum away fast enough). 0: off.
  double contactLock = 0.25;  // dimensionless: a fraction of the moving body's depth
  double margin = 0.01;      // m: collision margin of the proxy hulls (Bullet's default 0.04 floats bodies)
  double friction = 0.5;     // dimensionless, Bullet's combined friction = product of the two bodies'
  double restitution = 0.0;  // dimensionless, Bullet's combined restitution = product of the two bodies'
  // Bullet's rolling friction, a length (m): the combined value (this × the other body's friction) times
  // the normal impulse bounds the rolling impulse, and Bullet caps it at the combined value itself. The
  // default holds a sphere's or a lying capsule's proxy hull on the vertex it lands on (a rigid polyhedron
  // tips off one vertex under float rounding) and barely slows a rolling ball (docs/limits.md).
  double rollingFriction = 0.001;  // m

  // Collision filter of the proxies (Bullet's group/mask bits; the defaults collide with everything).
  int collisionGroup = 1;   // btBroadphaseProxy::DefaultFilter
  int collisionMask = -1;   // btBroadphaseProxy::AllFilter

  // Gravity: the core body integrates gravity itself (proxies have world gravity disabled).
  bool useWorldGravity = true;  // true: the body's gravity follows world->getGravity() every substep

  // Continuous collision detection on the proxies (Bullet's ccd motion threshold / swept sphere).
  // < 0: automatic from the region's smallest rest extent e: threshold 0.5·e, radius 0.25·e. 0: off.
  double ccdMotionThreshold = -1;    // m per substep
  double ccdSweptSphereRadius = -1;  // m

  // Sleeping: a fragment whose proxies Bullet has all deactivated is frozen (no core step for it).
  bool sleeping = true;                  // false: proxies use DISABLE_DEACTIVATION
  double linearSleepingThreshold = 0.05;  // m/s, region mean speed below which Bullet counts rest time
  double angularSleepingThreshold = 0.1;  // rad/s

  // Debris (off by default): after each substep's fracture, every fragment (particle group) with at
  // most this many particles, and no particle pinned through FractureBody::pin, is handed off to a plain
  // btRigidBody (convex hull of its particles, its mass and particle inertia, its linear and angular
  // momentum, world gravity on, the filter group/mask above) owned by the FractureBody; the core body
  // then only carries its particles along rigidly (FractureBody::debris). 0: off; otherwise >= 1.
  int debrisMaxParticles = 0;  // particles
};

// The accepted values of each numeric coupling setting (see cleave::SettingRange); validateCouplingSettings
// and cleave-run's scene reader both take their bounds from here.
namespace coupling_range {
inline constexpr SettingRange regionSize{-1e6, 1e6};         // m (≤ 0: one proxy per fragment)
inline constexpr SettingRange minRegionParticles{1, 1e6};
inline constexpr SettingRange contactRolling{0, 1};            // m
inline constexpr SettingRange contactTravel{0, 1e3};            // (0: off)
inline constexpr SettingRange maxContactSubsteps{1, 4096};
inline constexpr SettingRange contactLock{0, 1e3};               // (0: off)
inline constexpr SettingRange margin{0, 1};                   // m
inline constexpr SettingRange friction{0, 100};
inline constexpr SettingRange restitution{0, 1};
inline constexpr SettingRange rollingFriction{0, 100};
inline constexpr SettingRange collisionFilter{-32768, 32767};  // group and mask bits
inline constexpr SettingRange ccdMotionThreshold{-1e6, 1e6};   // m (< 0: automatic)
inline constexpr SettingRange ccdSweptSphereRadius{-1e6, 1e6}; // m (< 0: automatic)
inline constexpr SettingRange sleepingThreshold{0, 1e4};       // m/s or rad/s
inline constexpr SettingRange debrisMaxParticles{0, 1e6};
}  // namespace coupling_range

// Success when every field lies in its range, else a message naming the first bad field, its range
// and the value given.
Result<void> validateCouplingSettings(const BulletCouplingSettings& settings);

// The largest Bullet substep (s) at which the proxies' contacts hold a body up under `gravity` (m/s²):
// a resting body falls |g|·dt² per substep before Bullet's contact stops it, and past half the hulls'
// margin it sinks into static ground (docs/limits.md). dt ≤ √(margin / (2|g|)): 1/44 s at 9.81 m/s²
// and the default 1 cm margin. Infinite without gravity.
double maxCouplingStep(const Vec3& gravity, const BulletCouplingSettings& settings);

// Success when dt ≤ maxCouplingStep(gravity, settings), else a message naming timeStep and gravity,
// with the largest step for this gravity and margin.
Result<void> validateCouplingStep(double dt, const Vec3& gravity, const BulletCouplingSettings& settings);

}  // namespace cleave::bullet
