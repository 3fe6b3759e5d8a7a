#include "cleave/bullet/coupling_settings.h"

#include <cmath>

namespace cleave::bullet {

std::string validateCouplingSettings(const BulletCouplingSettings& s) {
  auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(s.regionSize) || s.regionSize > 1e6) return "regionSize must be finite and at most 1e6 m";
  if (s.minRegionParticles < 1) return "minRegionParticles must be at least 1";
  if (!finite(s.impactLocality) || s.impactLocality < 0 || s.impactLocality > 1) return "impactLocality must be in [0, 1]";
  if (!finite(s.impactRadius) || s.impactRadius <= 0 || s.impactRadius > 1e6) return "impactRadius must be in (0, 1e6] m";
  if (!finite(s.margin) || s.margin < 0 || s.margin > 1e3) return "margin must be in [0, 1000] m";
  if (!finite(s.friction) || s.friction < 0) return "friction must be finite and non-negative";
  if (!finite(s.restitution) || s.restitution < 0 || s.restitution > 1) return "restitution must be in [0, 1]";
  if (!finite(s.rollingFriction) || s.rollingFriction < 0) return "rollingFriction must be finite and non-negative";
  if (!finite(s.ccdMotionThreshold) || s.ccdMotionThreshold > 1e6) return "ccdMotionThreshold must be finite";
  if (!finite(s.ccdSweptSphereRadius) || s.ccdSweptSphereRadius > 1e6) return "ccdSweptSphereRadius must be finite";
  if (!finite(s.linearSleepingThreshold) || s.linearSleepingThreshold < 0)
    return "linearSleepingThreshold must be finite and non-negative";
  if (!finite(s.angularSleepingThreshold) || s.angularSleepingThreshold < 0)
    return "angularSleepingThreshold must be finite and non-negative";
  if (s.debrisMaxParticles < 0) return "debrisMaxParticles must be 0 (no debris) or a positive particle count";
  return {};
}

}  // namespace cleave::bullet
