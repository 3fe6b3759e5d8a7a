#include "cleave/bullet/coupling_settings.h"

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
      {"impactLocality", R::impactLocality, s.impactLocality},
      {"impactRadius", R::impactRadius, s.impactRadius},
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

}  // namespace cleave::bullet
