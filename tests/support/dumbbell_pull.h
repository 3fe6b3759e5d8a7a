// The paper's Fig. 7 set-up for the core tests: the dumbbell held at its top (rest y > 0.27 m), its lower end
// (rest y < −0.27 m) pulled down at 0.5 m/s, weightless, toughness 0.2, deformation limit 0.6, warm-started
// quaternion rotation (test_fracture, test_work_blocks).
#pragma once

#include "cleave/body.h"
#include "cleave/body_asset.h"

namespace cleave::test {

inline BodySettings dumbbellPullSettings(int iterations) {
  BodySettings settings;
  settings.iterations = iterations;
  settings.rotationMethod = RotationMethod::WarmQuaternion;
  settings.gravity.setZero();
  settings.fracture.enabled = true;
  settings.fracture.toughness = 0.2;
  settings.fracture.deformationLimit = 0.6;
  return settings;
}

// Pins the held top and the pulled lower end of a body of the paper dumbbell.
inline void pinDumbbellPull(Body& body, const BodyAsset& asset) {
  for (int i = 0; i < body.particleCount(); ++i) {
    if (asset.mesh.rest[i].y() > 0.27) body.pin(i);
    if (asset.mesh.rest[i].y() < -0.27) body.pin(i, Vec3(0, -0.5, 0));
  }
}

}  // namespace cleave::test
