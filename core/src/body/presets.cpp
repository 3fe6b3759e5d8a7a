#include "cleave/presets.h"

namespace cleave {

PresetSettings presetSettings(Preset preset) {
  PresetSettings p;
  p.cook.rings = 5;
  switch (preset) {
    case Preset::Fast: p.body.iterations = 2; break;
    case Preset::Balanced: p.body.iterations = 10; break;
    case Preset::Accurate: p.body.iterations = 60; break;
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
