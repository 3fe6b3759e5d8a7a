// Presets: settings picked from the Pareto front of the speed–accuracy sweep (`scripts/bench`; the
// sweep, the accuracy measures and each preset's cost are in bench/results/ and docs/performance.md).
// From fast to accurate: more shape-matching iterations at the same cluster size, so stiffer, more
// accurate and slower. All three use the default rotation (RotationMethod::WarmNewton) and are tuned for
// dt = 1/60 s. Rings are part of the asset (CookSettings), so a preset gives both halves.
#pragma once

#include <optional>
#include <string_view>

#include "cleave/body_asset.h"
#include "cleave/settings.h"

namespace cleave {

enum class Preset { Fast, Balanced, Accurate };

struct PresetSettings {
  CookSettings cook;
  BodySettings body;
};

PresetSettings presetSettings(Preset preset);

// "fast", "balanced" or "accurate"; nullopt for anything else.
std::optional<Preset> presetFromName(std::string_view name);

}  // namespace cleave
