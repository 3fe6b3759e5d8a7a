// VTK output for ParaView: one .vtu (UnstructuredGrid, classic connectivity/offsets/types layout,
// ASCII) per written frame holding the surface triangles, and a .pvd collection indexing them by time.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "cleave/result.h"
#include "surface_frame.h"

namespace cleave::run {

// Triangles (VTK_TRIANGLE) with point data "normal" and cell data "fracture", "fragment", "body".
Result<void> writeSurfaceVtu(const std::string& path, const FrameSurface& surface);

class VtkSeries {
 public:
  // Files go to folder/<stem>_NNNN.vtu and folder/<stem>.pvd.
  VtkSeries(std::string folder, std::string stem) : folder_(std::move(folder)), stem_(std::move(stem)) {}
  // Writes the frame's .vtu and rewrites the .pvd, so the collection is valid after every frame.
  Result<void> add(int frame, double time, const FrameSurface& surface);

 private:
  std::string folder_, stem_;
  std::vector<std::pair<double, std::string>> entries_;
};

}  // namespace cleave::run
