// BulletCouplingSettings: how a cleave body appears in a Bullet world (proxies, filters, CCD, sleeping).
#pragma once

#include <string>

namespace cleave::bullet {

struct BulletCouplingSettings {
  // Proxy regions: each fragment (particle group) is cut in rest space by a grid of about this cell
  // size; every cell becomes one proxy rigid body (a convex hull). ≤ 0: one proxy per fragment.
  double regionSize = 0.5;     // m
  int minRegionParticles = 8;  // cells with fewer particles join the nearest region of their fragment
  // false (default): one proxy per fragment, a compound of its region hulls: Bullet's solve sees the
  //   fragment's full mass, so resting and stacking are exact, but impulses reach the particles as a
  //   rigid velocity change (impacts do not deform the body, hence do not fracture it).
  // true: one proxy per region (siblings ignore each other): impacts act locally and deform (and can
  //   fracture) the body, but Bullet sees only the region's mass, so resting fragments sink about
  //   1-2 cm into the ground at 60 Hz (the core carries the other regions' weight after the solve).
  bool proxyPerRegion = false;

  // Local impacts with one proxy per fragment (experimental, off by default): this fraction of every
  // contact impulse Bullet's solver applied (btManifoldPoint: normal + friction impulses, at the contact
  // point) goes to the fragment's particles within impactRadius of the point (weights falling linearly
  // with distance), so an impact deforms, and with fracture on can break, the fragment; the rest of the
  // velocity change stays rigid and is chosen so that the fragment's linear and angular momentum change
  // exactly as Bullet's solver said. Measured (tests/plugin/test_bullet_coupling.cpp): at 0.5 momentum
  // holds and kinetic energy never exceeds its initial value at mass ratios 0.1-10 and a 200 kg ball at
  // 25 m/s breaks the ball_wall scene's wall (none at 0). Measured once by hand (not a test): at 1.0 a
  // ratio-10 impact gains 3.75 % kinetic energy (Bullet sized the impulse for the whole fragment's mass),
  // and the 1 m box dropped 0.3 m onto a plane dips deeper before it rests (lowest particle 3.7 cm below
  // the plane at 0.5, 5.3 cm at 1.0, 1.7 cm at 0; at rest all on the margin), so it stays off by default.
  double impactLocality = 0;   // 0..1 (ignored with proxyPerRegion, whose proxies are local already)
  double impactRadius = 0.25;  // m
  double margin = 0.01;      // m: collision margin of the proxy hulls (Bullet's default 0.04 floats bodies)
  double friction = 0.5;     // dimensionless, Bullet's combined friction = product of the two bodies'
  double restitution = 0.0;  // dimensionless, Bullet's combined restitution = product of the two bodies'
  double rollingFriction = 0.0;  // dimensionless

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

// Empty when usable, else a message naming the bad field.
std::string validateCouplingSettings(const BulletCouplingSettings& settings);

}  // namespace cleave::bullet
