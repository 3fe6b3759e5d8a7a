// Test helper: the Stanford bunny (demos/assets/bunny.obj) as a tetrahedral mesh, a shape the tests did
// not start from. Uses the tests' CLEAVE_ASSETS definition.
#pragma once

#include <algorithm>
#include <string>

#include "cleave/surface_mesh.h"
#include "cleave/tetrahedralize.h"

namespace cleave {

// The bunny scaled to `height` (m) and tetrahedralised to about `vertices` vertices.
inline Result<TetMesh> tetrahedralisedBunny(double height, int vertices) {
  Result<TriangleSurface> s = readObj(std::string(CLEAVE_ASSETS) + "/bunny.obj");
  if (!s) return Error{s.error()};
  double lo = 1e300, hi = -1e300;
  for (const Vec3& v : s->vertices) lo = std::min(lo, v.y()), hi = std::max(hi, v.y());
  for (Vec3& v : s->vertices) v *= height / (hi - lo);
  TetrahedralizeOptions options;
  options.targetVertexCount = vertices;
  return tetrahedralizeSurface(*s, options);
}

}  // namespace cleave
