// glTF 2.0 binary (.glb) of one frame's surface through tinygltf: one mesh with two primitives sharing
// the vertices, "exterior" and "fracture", each with its own material.
#pragma once

#include <string>

#include "cleave/result.h"
#include "surface_frame.h"

namespace cleave::run {

Result<void> writeGltfSurface(const std::string& path, const FrameSurface& surface);

}  // namespace cleave::run
