// An outside user of cleave::core: cooks a box with the installed headers and library and checks two
// laws, so a broken install (wrong library, stale headers) cannot pass by merely linking.
#include <cmath>
#include <cstdio>

#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "cleave/presets.h"

int main() {
  auto mesh = cleave::makeBox(cleave::Vec3(0.2, 0.2, 0.2), 0.1);
  if (!mesh) return std::printf("makeBox: %s\n", mesh.error().c_str()), 1;
  const cleave::PresetSettings preset = cleave::presetSettings(cleave::Preset::Balanced);
  auto asset = cleave::cookBody(mesh.value(), preset.cook);
  if (!asset) return std::printf("cookBody: %s\n", asset.error().c_str()), 1;
  auto body = cleave::Body::create(asset.value(), preset.body);
  if (!body) return std::printf("Body::create: %s\n", body.error().c_str()), 1;

  // Lumped mass: density × volume, exactly (up to rounding).
  const double mass = body->totalMass(), expectedMass = 1000 * 0.2 * 0.2 * 0.2;
  // Free fall: the centre of mass of a body with no contacts falls ½·g·t² (internal shape-matching
  // corrections move no mass centre); the integrator may be one step off, so allow g·t·dt.
  const double dt = 1.0 / 60, t = 1.0, g = 9.81;
  const double y0 = body->centreOfMass().y();
  for (int k = 0; k < 60; ++k) body->step(dt);
  const double fall = y0 - body->centreOfMass().y();
  std::printf("outside_core: mass %.6f kg (expected %.6f), fell %.4f m in 1 s (free fall %.4f m)\n", mass, expectedMass,
              fall, 0.5 * g * t * t);
  if (std::fabs(mass - expectedMass) > 1e-9 * expectedMass) return std::printf("FAIL: mass\n"), 1;
  if (!(std::fabs(fall - 0.5 * g * t * t) <= g * t * dt)) return std::printf("FAIL: not a free fall\n"), 1;
  return 0;
}
