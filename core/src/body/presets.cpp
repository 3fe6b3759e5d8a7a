#include "cleave/presets.h"

namespace cleave {

PresetSettings presetSettings(Preset preset) {
  PresetSettings p;
  p.cook.rings = 5;
  switch (preset) {  // each the cheapest 5-ring setting of cleave-bench-stiffness at or under a Jolt sag
    case Preset::Fast: p.body.iterations = 3; break;
    case Preset::Balanced:
      p.body.iterations = 1;
      p.body.substeps = 3;
      break;
    case Preset::Accurate:
      p.body.iterations = 2;
      p.body.substeps = 10;
      break;
  }
  return p;
}

std::optional<Preset> presetFromName(std::string_view name) {
  if (name == "fast") return Preset::Fast;
  if (name == "balanced") return Preset::Balanced;
  if (name == "accurate") return Preset::Accurate;
  return std::nullopt;
}

}  // namespace cleave
