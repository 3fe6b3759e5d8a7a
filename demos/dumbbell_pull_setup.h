// The paper's Fig. 7 dumbbell pull (Tsuji et al.): the body held at its top (rest y > 0.27 m) and its
// lower end (rest y < −0.27 m) pulled down at 0.5 m/s, weightless, fracture with toughness 0.2 and
// deformation limit 0.6. One definition for cleave-dumbbell, the benchmarks and the core tests.
#pragma once

#include "cleave/body.h"
#include "cleave/body_asset.h"

namespace cleave::demo {

constexpr double kHoldAbove = 0.27;   // m: particles with rest y above this are held still
constexpr double kPullBelow = -0.27;  // m: particles with rest y below this are pulled down
constexpr double kPullSpeed = 0.5;    // m/s

inline BodySettings dumbbellPullSettings(int iterations, RotationMethod rotation = RotationMethod::WarmQuaternion) {
  BodySettings s;
  s.iterations = iterations;
  s.rotationMethod = rotation;
  s.gravity.setZero();
  s.fracture.enabled = true;
  s.fracture.surfaces = true;
  s.fracture.toughness = 0.2;
  s.fracture.deformationLimit = 0.6;
  return s;
}

// Held (+1), pulled (−1) or free (0) for a rest position of the dumbbell.
inline int dumbbellRole(const Vec3& rest) {
  if (rest.y() > kHoldAbove) return 1;
  if (rest.y() < kPullBelow) return -1;
  return 0;
}

// Pins the held and pulled particles of a body of the paper dumbbell (by its asset's rest positions).
inline void pinDumbbellPull(Body& body) {
  const auto& rest = body.asset().mesh.rest;
  for (int i = 0; i < body.particleCount(); ++i) {
    const int role = dumbbellRole(rest[i]);
    if (role > 0) body.pin(i);
    if (role < 0) body.pin(i, Vec3(0, -kPullSpeed, 0));
  }
}

}  // namespace cleave::demo
