// TriangleSurface utilities: OBJ output, closedness, enclosed volume, tet-mesh boundary extraction.
#include "cleave/surface_mesh.h"

#include <cstdio>
#include <fstream>

namespace cleave {

std::string formatObj(const TriangleSurface& surface) {
  std::string out;
  out.reserve(surface.vertices.size() * 64 + surface.triangles.size() * 24);
  char buf[128];
  for (const Vec3& p : surface.vertices) {
    std::snprintf(buf, sizeof buf, "v %.17g %.17g %.17g\n", p.x(), p.y(), p.z());
    out += buf;
  }
  for (const Tri& t : surface.triangles) {
    std::snprintf(buf, sizeof buf, "f %d %d %d\n", t[0] + 1, t[1] + 1, t[2] + 1);
    out += buf;
  }
  return out;
}

Result<void> writeObj(const TriangleSurface& surface, const std::string& path) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Error{path + ": cannot open file for writing"};
  const std::string text = formatObj(surface);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  if (!out) return Error{path + ": write failed"};
  return {};
}

bool isClosedSurface(const TriangleSurface& surface) {
  const int n = static_cast<int>(surface.vertices.size());
  for (const Tri& t : surface.triangles)
    for (int v : t)
      if (v < 0 || v >= n) return false;
  return isClosedManifold(surface.triangles);
}

double enclosedVolume(const TriangleSurface& surface) {
  double v = 0;
  for (const Tri& t : surface.triangles) {
    const Vec3& a = surface.vertices[t[0]];
    const Vec3& b = surface.vertices[t[1]];
    const Vec3& c = surface.vertices[t[2]];
    v += a.dot(b.cross(c));  // signed volume of the tet (origin, a, b, c) times 6
  }
  return v / 6.0;
}

TriangleSurface boundarySurface(const TetMesh& mesh) { return TriangleSurface{mesh.rest, mesh.boundaryFaces}; }

}  // namespace cleave
