// A shatter like the bench's, smaller: a 0.8 m box at 0.08 m cells (1-ring clusters), weightless and
// brittle (toughness 0.05, deformation limit 0.2, 10 iterations), the particles within 0.25 m of the
// middle of its +z face struck at 30 m/s into it; it breaks within a few steps at 1/60 s
// (test_topology_passes, test_page_array).
#pragma once

#include "cleave/body.h"
#include "cleave/mesh_generators.h"

namespace cleave::test {

inline Body struckBox() {
  const TetMesh mesh = makeBox(Vec3(0.8, 0.8, 0.8), 0.08).value();
  auto asset = cookBody(mesh, CookSettings{.density = 500, .rings = 1}).value();
  BodySettings settings;
  settings.iterations = 10;
  settings.gravity.setZero();
  settings.fracture.enabled = true;
  settings.fracture.toughness = 0.05;
  settings.fracture.deformationLimit = 0.2;
  Body body = Body::create(asset, settings).value();
  for (int i = 0; i < body.particleCount(); ++i)
    if ((mesh.rest[i] - Vec3(0, 0, 0.4)).norm() < 0.25) body.setVelocity(i, Vec3(0, 0, -30)).value();
  return body;
}

}  // namespace cleave::test
