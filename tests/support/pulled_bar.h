// The core tests' small fracture scene: a 2 × 1 × 1 m box (8 × 4 × 4 cells, 1-ring clusters), weightless
// and brittle (toughness 0.05, deformation limit 0.2), its end faces pulled apart at 1 m/s each; it
// cracks within a few steps at 1/60 s (test_fracture, test_uncut_surface, test_clusters).
#pragma once

#include <memory>

#include "cleave/body.h"
#include "cleave/body_asset.h"
#include "cleave/mesh_generators.h"

namespace cleave::test {

inline std::shared_ptr<const BodyAsset> pulledBarAsset() {
  return cookBody(makeBox(Vec3(2, 1, 1), Eigen::Vector3i(8, 4, 4)).value(), CookSettings{.rings = 1}).value();
}

inline BodySettings pulledBarSettings() {
  BodySettings settings;
  settings.fracture.enabled = true;
  settings.fracture.toughness = 0.05;
  settings.fracture.deformationLimit = 0.2;
  settings.gravity.setZero();
  return settings;
}

// Pins the end faces (|x| > 0.99 m at rest) of a body of pulledBarAsset() to move apart along x.
inline void pullBarEnds(Body& body, const BodyAsset& asset) {
  for (int i = 0; i < body.particleCount(); ++i)
    if (asset.mesh.rest[i].x() > 0.99) body.pin(i, Vec3(1, 0, 0));
    else if (asset.mesh.rest[i].x() < -0.99) body.pin(i, Vec3(-1, 0, 0));
}

}  // namespace cleave::test
