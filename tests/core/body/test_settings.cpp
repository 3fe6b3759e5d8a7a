// BodySettings ranges: every field is accepted at both ends of its range and refused just beyond,
// with a message naming the field; NaN is refused everywhere.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "cleave/settings.h"

namespace cleave {
namespace {

struct Field {
  const char* name;
  SettingRange range;
  std::function<void(BodySettings&, double)> set;
  bool integer = false;
};

std::vector<Field> fields() {
  namespace R = setting_range;
  return {
      {"iterations", R::iterations, [](BodySettings& s, double v) { s.iterations = int(v); }, true},
      {"stiffness", R::stiffness, [](BodySettings& s, double v) { s.stiffness = v; }},
      {"quaternionIterations", R::quaternionIterations,
       [](BodySettings& s, double v) { s.quaternionIterations = int(v); }, true},
      {"gravity", R::gravityComponent, [](BodySettings& s, double v) { s.gravity.y() = v; }},
      {"linearDamping", R::linearDamping, [](BodySettings& s, double v) { s.linearDamping = v; }},
      {"maxSpeed", R::maxSpeed, [](BodySettings& s, double v) { s.maxSpeed = v; }},
      {"fracture.toughness", R::toughness,
       [](BodySettings& s, double v) { s.fracture.toughness = v, s.fracture.deformationLimit = R::deformationLimit.hi; }},
      {"fracture.deformationLimit", R::deformationLimit,
       [](BodySettings& s, double v) { s.fracture.deformationLimit = v, s.fracture.toughness = 1e-9; }},
      {"fracture.maxSplitsPerStep", R::maxSplitsPerStep,
       [](BodySettings& s, double v) { s.fracture.maxSplitsPerStep = int(v); }, true},
      {"fracture.maxCracksPerStep", R::maxCracksPerStep,
       [](BodySettings& s, double v) { s.fracture.maxCracksPerStep = int(v); }, true},
      {"fracture.maxDivisionPiecesPerStep", R::maxDivisionPiecesPerStep,
       [](BodySettings& s, double v) { s.fracture.maxDivisionPiecesPerStep = int(v); }, true},
      {"fracture.maxPiecesPerTet", R::maxPiecesPerTet,
       [](BodySettings& s, double v) { s.fracture.maxPiecesPerTet = int(v); }, true},
      {"fracture.minClusterSize", R::minClusterSize, [](BodySettings& s, double v) { s.fracture.minClusterSize = int(v); },
       true},
      {"fracture.compressiveToughness", R::compressiveToughness,
       [](BodySettings& s, double v) { s.fracture.compressiveToughness = v; }},
      {"fracture.crackSmoothing", R::crackSmoothing, [](BodySettings& s, double v) { s.fracture.crackSmoothing = v; }},
      {"fracture.snapRadius", R::snapRadius, [](BodySettings& s, double v) { s.fracture.snapRadius = v; }},
      {"plasticity.yield", R::yield, [](BodySettings& s, double v) { s.plasticity.yield = v; }},
      {"plasticity.flowRate", R::flowRate, [](BodySettings& s, double v) { s.plasticity.flowRate = v; }},
      {"plasticity.hardening", R::hardening, [](BodySettings& s, double v) { s.plasticity.hardening = v; }},
      {"plasticity.maxStrain", R::maxStrain, [](BodySettings& s, double v) { s.plasticity.maxStrain = v; }},
  };
}

TEST(Settings, DefaultsAreValid) { EXPECT_TRUE(validateSettings(BodySettings{}).ok()) << validateSettings({}).error(); }

TEST(Settings, EveryFieldAcceptsItsRangeEndsAndRefusesBeyondThem) {
  for (const Field& f : fields()) {
    const double step = f.integer ? 1 : std::max(1e-9, 1e-6 * std::max(std::abs(f.range.lo), std::abs(f.range.hi)));
    const double lo = f.range.loOpen ? f.range.lo + step : f.range.lo;
    for (double v : {lo, f.range.hi}) {
      BodySettings s;
      f.set(s, v);
      EXPECT_TRUE(validateSettings(s).ok()) << f.name << " = " << v << ": " << validateSettings(s).error();
    }
    for (double v : {f.range.loOpen ? f.range.lo : f.range.lo - step, f.range.hi + step,
                     std::numeric_limits<double>::quiet_NaN()}) {
      if (f.integer && std::isnan(v)) continue;
      BodySettings s;
      f.set(s, v);
      const Result<void> r = validateSettings(s);
      EXPECT_FALSE(r.ok()) << f.name << " = " << v << " was accepted";
      EXPECT_NE(r.error().find(f.name), std::string::npos) << f.name << " = " << v << ": \"" << r.error() << "\"";
    }
  }
}

TEST(Settings, DeformationLimitBelowToughnessIsRefused) {
  BodySettings s;
  s.fracture.toughness = 0.5;
  s.fracture.deformationLimit = 0.4;
  const Result<void> r = validateSettings(s);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("deformationLimit"), std::string::npos) << r.error();
}

}  // namespace
}  // namespace cleave
