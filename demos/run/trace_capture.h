// Capturing regression-trace records (trace.h) from a running scene: the header that describes the
// scene's bodies and rigid bodies, and the state of one step.
#pragma once

#include <cstdint>

#include "scene.h"
#include "scene_world.h"
#include "trace.h"

namespace cleave::run {

TraceHeader makeTraceHeader(const Scene& scene, const SceneWorld& world, int positionsEvery);
TraceState captureState(const SceneWorld& world, std::int64_t step, bool full);

}  // namespace cleave::run
