// Surface writers for renderers: Wavefront OBJ (+ its .mtl) and ASCII PLY, one file per frame.
// Fracture faces are their own OBJ group and material ("g fracture" / "usemtl fracture") and carry a
// per-face "fracture" flag in PLY, so a renderer can give the inside of cracks another material.
#pragma once

#include <string>

#include "cleave/result.h"
#include "surface_frame.h"

namespace cleave::run {

// The two materials the OBJ files refer to (exterior grey, fracture red), once per output folder.
Result<void> writeObjMaterials(const std::string& path);
// `materialFile` is the .mtl's file name as the OBJ refers to it (same folder).
Result<void> writeObjSurface(const std::string& path, const FrameSurface& surface, const std::string& materialFile);
// ASCII PLY (meshio 7 cannot read per-face properties of binary PLY): vertices with normals; faces with "fracture" (uchar) and "fragment" (int).
Result<void> writePlySurface(const std::string& path, const FrameSurface& surface);

}  // namespace cleave::run
