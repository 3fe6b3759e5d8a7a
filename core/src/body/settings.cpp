#include "cleave/settings.h"

#include <cmath>

namespace cleave {

std::string validateSettings(const BodySettings& s) {
  auto finite = [](double v) { return std::isfinite(v); };
  if (s.iterations < 1 || s.iterations > 10000) return "iterations must be in 1..10000";
  if (!(finite(s.stiffness) && s.stiffness >= 0 && s.stiffness <= 1)) return "stiffness must be in [0, 1]";
  if (s.quaternionIterations < 1 || s.quaternionIterations > 100) return "quaternionIterations must be in 1..100";
  if (!isFinite(s.gravity)) return "gravity must be finite (m/s²)";
  if (!(finite(s.linearDamping) && s.linearDamping >= 0)) return "linearDamping must be ≥ 0 (1/s)";
  if (!(finite(s.maxSpeed) && s.maxSpeed > 0)) return "maxSpeed must be > 0 (m/s)";
  const FractureSettings& f = s.fracture;
  if (!(finite(f.toughness) && f.toughness > 0)) return "fracture.toughness must be > 0";
  if (!(finite(f.deformationLimit) && f.deformationLimit >= f.toughness))
    return "fracture.deformationLimit must be ≥ fracture.toughness";
  if (f.maxSplitsPerStep < 1) return "fracture.maxSplitsPerStep must be ≥ 1";
  if (f.minClusterSize < 1) return "fracture.minClusterSize must be ≥ 1";
  if (!(finite(f.crackSmoothing) && f.crackSmoothing >= 0 && f.crackSmoothing <= 1))
    return "fracture.crackSmoothing must be in [0, 1]";
  if (!(finite(f.snapRadius) && f.snapRadius >= 0)) return "fracture.snapRadius must be ≥ 0";
  const PlasticitySettings& pl = s.plasticity;
  if (!(finite(pl.yield) && pl.yield >= 0)) return "plasticity.yield must be ≥ 0";
  if (!(finite(pl.flowRate) && pl.flowRate >= 0)) return "plasticity.flowRate must be ≥ 0 (1/s)";
  if (!(finite(pl.hardening) && pl.hardening >= 0)) return "plasticity.hardening must be ≥ 0";
  if (!(finite(pl.maxStrain) && pl.maxStrain >= 0)) return "plasticity.maxStrain must be ≥ 0";
  return {};
}

}  // namespace cleave
