#include "cleave/settings.h"

#include <cmath>
#include <sstream>

namespace cleave {

namespace {

// "name must be in [lo, hi] (unit), got v".
Error outOfRange(const char* name, const SettingRange& r, double v, const char* unit = "") {
  std::ostringstream out;
  out << name << " must be in " << (r.loOpen ? "(" : "[") << r.lo << ", " << r.hi << "]";
  if (*unit) out << " " << unit;
  out << ", got " << v;
  return Error{out.str()};
}

}  // namespace

Result<void> validateSettings(const BodySettings& s) {
  namespace R = setting_range;
  if (!R::iterations.contains(s.iterations)) return outOfRange("iterations", R::iterations, s.iterations);
  if (!R::substeps.contains(s.substeps)) return outOfRange("substeps", R::substeps, s.substeps);
  if (!R::stiffness.contains(s.stiffness)) return outOfRange("stiffness", R::stiffness, s.stiffness);
  if (!R::quaternionIterations.contains(s.quaternionIterations))
    return outOfRange("quaternionIterations", R::quaternionIterations, s.quaternionIterations);
  if (!R::linearGoals.contains(s.linearGoals)) return outOfRange("linearGoals", R::linearGoals, s.linearGoals);
  for (int k = 0; k < 3; ++k)
    if (!R::gravityComponent.contains(s.gravity[k]))
      return outOfRange("gravity (each component)", R::gravityComponent, s.gravity[k], "m/s²");
  if (!R::linearDamping.contains(s.linearDamping)) return outOfRange("linearDamping", R::linearDamping, s.linearDamping, "1/s");
  if (!R::maxSpeed.contains(s.maxSpeed)) return outOfRange("maxSpeed", R::maxSpeed, s.maxSpeed, "m/s");
  const FractureSettings& f = s.fracture;
  if (!R::toughness.contains(f.toughness)) return outOfRange("fracture.toughness", R::toughness, f.toughness);
  if (!R::compressiveToughness.contains(f.compressiveToughness))
    return outOfRange("fracture.compressiveToughness", R::compressiveToughness, f.compressiveToughness);
  if (!R::deformationLimit.contains(f.deformationLimit))
    return outOfRange("fracture.deformationLimit", R::deformationLimit, f.deformationLimit);
  if (!(f.deformationLimit >= f.toughness)) return Error{"fracture.deformationLimit must be ≥ fracture.toughness"};
  if (!R::maxSplitsPerStep.contains(f.maxSplitsPerStep))
    return outOfRange("fracture.maxSplitsPerStep", R::maxSplitsPerStep, f.maxSplitsPerStep);
  if (!R::maxCracksPerStep.contains(f.maxCracksPerStep))
    return outOfRange("fracture.maxCracksPerStep", R::maxCracksPerStep, f.maxCracksPerStep);
  if (!R::maxDivisionPiecesPerStep.contains(f.maxDivisionPiecesPerStep))
    return outOfRange("fracture.maxDivisionPiecesPerStep", R::maxDivisionPiecesPerStep, f.maxDivisionPiecesPerStep);
  if (!R::crackSpread.contains(f.crackSpread)) return outOfRange("fracture.crackSpread", R::crackSpread, f.crackSpread);
  if (!R::minClusterSize.contains(f.minClusterSize))
    return outOfRange("fracture.minClusterSize", R::minClusterSize, f.minClusterSize);
  if (!R::crackSmoothing.contains(f.crackSmoothing))
    return outOfRange("fracture.crackSmoothing", R::crackSmoothing, f.crackSmoothing);
  if (!R::snapRadius.contains(f.snapRadius)) return outOfRange("fracture.snapRadius", R::snapRadius, f.snapRadius);
  if (!R::maxPiecesPerTet.contains(f.maxPiecesPerTet))
    return outOfRange("fracture.maxPiecesPerTet", R::maxPiecesPerTet, f.maxPiecesPerTet);
  const PlasticitySettings& pl = s.plasticity;
  if (!R::yield.contains(pl.yield)) return outOfRange("plasticity.yield", R::yield, pl.yield);
  if (!R::flowRate.contains(pl.flowRate)) return outOfRange("plasticity.flowRate", R::flowRate, pl.flowRate, "1/s");
  if (!R::hardening.contains(pl.hardening)) return outOfRange("plasticity.hardening", R::hardening, pl.hardening);
  if (!R::maxStrain.contains(pl.maxStrain)) return outOfRange("plasticity.maxStrain", R::maxStrain, pl.maxStrain);
  return {};
}

}  // namespace cleave
