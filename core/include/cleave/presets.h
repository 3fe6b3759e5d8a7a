// Presets: settings picked from the stiffness-per-millisecond curve (`scripts/bench`,
// cleave-bench-stiffness; each preset's sag and cost are in bench/results/ and docs/performance.md).
// From fast to accurate: stiffer and slower at the same cluster size (5 rings), by more passes and then
// by substeps. All three use the default rotation (RotationMethod::WarmNewton) and are tuned for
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
