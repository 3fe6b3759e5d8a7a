// Presets: valid settings, ordered by work (substeps, passes) and by stiffness (cantilever sag).
#include <gtest/gtest.h>

#include <utility>

#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "cleave/presets.h"

using namespace cleave;

namespace {

double sag(Preset preset) {
  const PresetSettings p = presetSettings(preset);
  auto asset = cookBody(makeBox(Vec3(4, 1, 1), Eigen::Vector3i(12, 3, 3)).value(), p.cook).value();
  BodySettings settings = p.body;
  settings.linearDamping = 2;
  Body body = Body::create(asset, settings).value();
  double s = 0;
  int tip = 0;
  for (int i = 0; i < body.particleCount(); ++i)
    if (asset->mesh.rest[i].x() < -2 + 1e-9) body.pin(i);
  for (int k = 0; k < 300; ++k) body.step(1.0 / 60);
  for (int i = 0; i < body.particleCount(); ++i)
    if (asset->mesh.rest[i].x() > 2 - 1e-9) s += asset->mesh.rest[i].y() - body.positions()[i].y(), ++tip;
  return s / tip;
}

}  // namespace

TEST(Presets, AreValidNamedAndOrderedByStiffness) {
  for (const char* name : {"fast", "balanced", "accurate"}) {
    const auto p = presetFromName(name);
    ASSERT_TRUE(p.has_value()) << name;
    EXPECT_TRUE(validateSettings(presetSettings(*p).body).ok()) << name << ": " << validateSettings(presetSettings(*p).body).error();
  }
  EXPECT_FALSE(presetFromName("quick").has_value());
  // Work per step: substeps (each a prediction and a velocity update) and passes (iterations × substeps).
  auto work = [](Preset p) {
    const BodySettings& s = presetSettings(p).body;
    return std::pair{s.substeps, s.iterations * s.substeps};
  };
  for (auto [cheaper, dearer] : {std::pair{Preset::Fast, Preset::Balanced}, std::pair{Preset::Balanced, Preset::Accurate}}) {
    EXPECT_LE(work(cheaper).first, work(dearer).first);
    EXPECT_LE(work(cheaper).second, work(dearer).second);
    EXPECT_NE(work(cheaper), work(dearer));
  }
  const double fast = sag(Preset::Fast), balanced = sag(Preset::Balanced), accurate = sag(Preset::Accurate);
  std::printf("[ presets  ] cantilever sag: fast %.3f m, balanced %.3f m, accurate %.3f m\n", fast, balanced, accurate);
  EXPECT_GT(fast, balanced);
  EXPECT_GT(balanced, accurate);
}
