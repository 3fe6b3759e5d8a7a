// Presets: settings picked from the measured Pareto front of the speed–accuracy sweep
// (bench/results/debian12-2core/presets.csv, `scripts/bench`, run of 2026-12-14 05:34 at commit 5bef0c7),
// 2-core AMD EPYC, 1 thread, shared machine. Cost = ms per 60 Hz frame on the paper's dumbbell pull; sag
// error = cantilever tip deflection error relative to a converged reference (120 iterations, dt 1/240), as a
// fraction of the reference; crack roughness here is the sweep's (all crack vertices of each fragment).
//
// | preset   | iterations | rings | ms/frame | sag error | drop RMS (m) | crack roughness |
// |----------|------------|-------|----------|-----------|--------------|-----------------|
// | fast     | 2          | 5     | 0.18     | 1.08      | 0.0134       | 0.067           |
// | balanced | 10         | 5     | 0.74     | 0.86      | 0.0154       | 0.058           |
// | accurate | 60         | 5     | 3.36     | 0.24      | 0.0153       | 0.058           |
//
// All three use the warm-started quaternion rotation at dt = 1/60 s. Rings are part of the asset
// (CookSettings), so a preset gives both halves.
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
