// tetrahedralizeSurface: validates a closed surface and meshes it with the BCC lattice mesher.
#include "cleave/tetrahedralize.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "lattice_mesher.h"
#include "surface_distance.h"

namespace cleave {

namespace {

// Entry-wise std::isfinite: Eigen's allFinite() computes x − x, which raises FE_INVALID on infinities.
bool finite3(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

// Names the first edge that breaks closedness, or returns an empty string when the surface is closed.
std::string firstOpenEdge(const TriangleSurface& s) {
  std::vector<std::pair<int, int>> directed;
  directed.reserve(s.triangles.size() * 3);
  for (const Tri& t : s.triangles)
    for (int k = 0; k < 3; ++k) directed.emplace_back(t[k], t[(k + 1) % 3]);
  std::sort(directed.begin(), directed.end());
  std::ostringstream msg;
  for (size_t i = 0; i < directed.size(); ++i) {
    const auto& e = directed[i];
    if (i > 0 && directed[i - 1] == e) {
      msg << "edge (" << e.first + 1 << ", " << e.second + 1 << ") is used twice in the same direction";
      return msg.str();
    }
    if (!std::binary_search(directed.begin(), directed.end(), std::make_pair(e.second, e.first))) {
      msg << "edge (" << e.first + 1 << ", " << e.second + 1 << ") has no opposite edge (hole or flipped face)";
      return msg.str();
    }
  }
  return {};
}

}  // namespace

Result<TetMesh> tetrahedralizeSurface(const TriangleSurface& surface, const TetrahedralizeOptions& options,
                                      LatticeMeshReport* report) {
  const std::string source = "tetrahedralize";
  if (surface.triangles.empty()) return Error{source + ": surface has no triangles"};
  const int nv = static_cast<int>(surface.vertices.size());
  for (int v = 0; v < nv; ++v)
    if (!finite3(surface.vertices[v]))
      return Error{source + ": vertex " + std::to_string(v + 1) + " has a non-finite coordinate"};
  for (size_t t = 0; t < surface.triangles.size(); ++t)
    for (int v : surface.triangles[t])
      if (v < 0 || v >= nv)
        return Error{source + ": triangle " + std::to_string(t + 1) + " references a vertex outside 1.." +
                     std::to_string(nv)};
  const std::string open = firstOpenEdge(surface);
  if (!open.empty()) return Error{source + ": surface is not closed: " + open};
  const double volume = enclosedVolume(surface);
  if (!(volume > 0)) return Error{source + ": surface encloses no volume (inside out?)"};
  if (!std::isfinite(options.cellSize) || options.cellSize < 0)
    return Error{source + ": cell size must be finite and >= 0"};
  if (options.cellSize == 0 && (options.targetVertexCount < 8 || options.targetVertexCount > kMaxTetrahedralizeVertices))
    return Error{source + ": target vertex count " + std::to_string(options.targetVertexCount) + " is outside 8.." +
                 std::to_string(kMaxTetrahedralizeVertices)};
  // A BCC lattice has 2 vertices per cube: 2·V/h³ estimates the mesh's vertices before any is made.
  if (options.cellSize > 0 && 2 * volume / std::pow(options.cellSize, 3) > kMaxTetrahedralizeVertices) {
    char b[200];
    std::snprintf(b, sizeof b, ": cell size %g m would make about %.2g vertices in this surface (%.3g m^3), more than %d",
                  options.cellSize, 2 * volume / std::pow(options.cellSize, 3), volume, kMaxTetrahedralizeVertices);
    return Error{source + b};
  }

  const SurfaceDistance distance(surface);
  ShapeQuery shape;
  shape.closest = [&distance](const Vec3& p) { return distance.query(p); };
  for (const Tri& t : surface.triangles)
    for (int v : t) shape.bounds.extend(surface.vertices[v]);
  if (options.cellSize > 0) return meshShape(shape, options.cellSize, options.minSnapQuality, source, report);
  return meshShapeToCount(shape, volume, options.targetVertexCount, options.countTolerance, options.minSnapQuality,
                          source, report);
}

}  // namespace cleave
