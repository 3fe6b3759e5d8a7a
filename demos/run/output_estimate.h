// The bytes a run's outputs will take, estimated before the run from the first frame's surface (a
// breaking body adds crack faces, so a run that fractures writes more) and the frames each format is
// asked for; the trace's size is exact. cleave-run refuses estimates above its limit unless told.
#pragma once

#include <cstdint>
#include <string>

#include "scene.h"
#include "scene_world.h"
#include "trace.h"

namespace cleave::run {

struct OutputEstimate {
  std::uint64_t bytes = 0;
  std::string detail;  // per output, e.g. "obj 91 frames x 1.2 MB, stats.csv 540 rows"
};

// `outputs`: the scene's outputs are written (not --no-outputs); `record`: the trace being recorded, if any.
OutputEstimate estimateOutputs(const Scene& scene, const SceneWorld& world, bool outputs, const TraceHeader* record);

// "1.5 GB", "320 kB": decimal units, three significant figures.
std::string byteText(double bytes);

}  // namespace cleave::run
