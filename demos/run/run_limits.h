// The sizes a run may ask for, checked before any work starts. The JSON scene reader and cleave-run's
// options use these same numbers, so no way of asking (frames, duration / timeStep, --frames) goes further.
#pragma once

#include <cstdint>

namespace cleave::run {

inline constexpr int kMaxFrames = 1'000'000;  // frames of a run, however they are given
inline constexpr int kMaxSubsteps = 1000;     // Bullet steps per frame
// Output files a run may write without --allow-large-outputs (bytes, estimated before the run).
inline constexpr std::uint64_t kDefaultMaxOutputBytes = std::uint64_t(2) << 30;  // 2 GiB
inline constexpr std::uintmax_t kMaxSceneBytes = 16u << 20;                      // a scene file (16 MiB)

}  // namespace cleave::run
