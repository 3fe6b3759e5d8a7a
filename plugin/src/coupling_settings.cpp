#include "cleave/bullet/coupling_settings.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace cleave::bullet {

Result<void> validateCouplingSettings(const BulletCouplingSettings& s) {
  namespace R = coupling_range;
  const struct {
    const char* name;
    const SettingRange& range;
    double value;
  } fields[] = {
      {"regionSize", R::regionSize, s.regionSize},
      {"minRegionParticles", R::minRegionParticles, double(s.minRegionParticles)},
      {"contactRolling", R::contactRolling, s.contactRolling},
      {"contactTravel", R::contactTravel, s.contactTravel},
      {"maxContactSubsteps", R::maxContactSubsteps, double(s.maxContactSubsteps)},
      {"contactLock", R::contactLock, s.contactLock},
      {"margin", R::margin, s.margin},
      {"friction", R::friction, s.friction},
      {"restitution", R::restitution, s.restitution},
      {"rollingFriction", R::rollingFriction, s.rollingFriction},
      {"collisionGroup", R::collisionFilter, double(s.collisionGroup)},
      {"collisionMask", R::collisionFilter, double(s.collisionMask)},
      {"ccdMotionThreshold", R::ccdMotionThreshold, s.ccdMotionThreshold},
      {"ccdSweptSphereRadius", R::ccdSweptSphereRadius, s.ccdSweptSphereRadius},
      {"linearSleepingThreshold", R::sleepingThreshold, s.linearSleepingThreshold},
      {"angularSleepingThreshold", R::sleepingThreshold, s.angularSleepingThreshold},
      {"debrisMaxParticles", R::debrisMaxParticles, double(s.debrisMaxParticles)},
  };
  for (const auto& f : fields)
    if (!f.range.contains(f.value)) {
      std::ostringstream out;
      out << f.name << " must be in " << (f.range.loOpen ? "(" : "[") << f.range.lo << ", " << f.range.hi << "], got "
          << f.value;
      return Error{out.str()};
    }
  return {};
}

double maxCouplingStep(const Vec3& gravity, const BulletCouplingSettings& settings) {
  const double g = gravity.norm();
  return g > 0 ? std::sqrt(std::max(settings.margin, 0.0) / (2 * g)) : std::numeric_limits<double>::infinity();
}

Result<void> validateCouplingStep(double dt, const Vec3& gravity, const BulletCouplingSettings& settings) {
  const double limit = maxCouplingStep(gravity, settings);
  if (dt <= limit) return {};
  std::ostringstream out;
  out << "timeStep " << dt << " s with gravity " << gravity.norm() << " m/s² is too large for the proxies' margin "
      << settings.margin << " m: a resting body would sink through static ground (gravity·timeStep² must be at most "
      << "margin / 2; the largest step here is " << limit << " s: use more substeps, or a larger margin)";
  return Error{out.str()};
}

}  // namespace cleave::bullet
