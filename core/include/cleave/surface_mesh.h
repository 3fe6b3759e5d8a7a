// TriangleSurface: a triangle soup/mesh in m (OBJ in, OBJ out), with closedness and enclosed volume.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "cleave/result.h"
#include "cleave/tet_mesh.h"
#include "cleave/types.h"

namespace cleave {

struct TriangleSurface {
  std::vector<Vec3> vertices;  // positions (units of the source file; the library reads them as m)
  std::vector<Tri> triangles;  // counter-clockwise seen from outside
};

// Limits checked before anything is allocated, so a hostile file cannot exhaust memory.
struct ObjLimits {
  long long maxFileBytes = 512LL << 20;  // bytes: readObj refuses larger files
  int maxVertices = 10'000'000;
  int maxTriangles = 20'000'000;
  int maxFaceCorners = 1024;  // corners of one polygon, before fan triangulation
};

// Parses OBJ text: "v x y z [w]" and "f a b c ..." with corners "v", "v/vt", "v//vn", "v/vt/vn"; negative
// indices count back from the last vertex; polygons are fan-triangulated; other statements are ignored.
// Errors read "<name>:<line>: <problem>" (non-finite coordinate, index out of range, face with fewer than
// three corners, repeated corner, malformed number, limits exceeded).
Result<TriangleSurface> parseObj(std::string_view text, const std::string& name, const ObjLimits& limits = {});

// Reads and parses an OBJ file; the file size is checked against limits.maxFileBytes before reading.
Result<TriangleSurface> readObj(const std::string& path, const ObjLimits& limits = {});

// OBJ text of a surface ("v" lines with 17 significant digits, then 1-based "f" lines).
std::string formatObj(const TriangleSurface& surface);

// Writes formatObj(surface) to path, or an error naming the file.
Result<void> writeObj(const TriangleSurface& surface, const std::string& path);

// True when indices are valid and every edge is shared by exactly two triangles with opposite orientation.
bool isClosedSurface(const TriangleSurface& surface);

// Volume enclosed by a closed, outward-oriented surface: Σ a·(b×c)/6 (divergence theorem) (m³).
double enclosedVolume(const TriangleSurface& surface);

// The boundary faces of a tet mesh as a surface over the mesh's rest vertices (unused vertices kept).
TriangleSurface boundarySurface(const TetMesh& mesh);

}  // namespace cleave
