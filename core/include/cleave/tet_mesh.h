// TetMesh: a validated tetrahedral mesh in rest space (positions in m), with its derived topology.
#pragma once

#include <string>
#include <vector>

#include "cleave/result.h"
#include "cleave/types.h"

namespace cleave {

struct TetMesh {
  std::vector<Vec3> rest;   // #V rest positions (m)
  std::vector<Tet> tets;    // #T tets, each positively oriented (signed volume > 0)
  std::vector<Edge> edges;  // #E unique edges, sorted lexicographically, first < second
  // Vertex adjacency over edges as CSR: neighbours of v are
  // neighbors[neighborOffsets[v] .. neighborOffsets[v+1]), ascending.
  std::vector<int> neighborOffsets;  // #V+1
  std::vector<int> neighbors;        // 2·#E
  // Tets around each vertex as CSR, ascending tet index.
  std::vector<int> vertexTetOffsets;  // #V+1
  std::vector<int> vertexTets;        // 4·#T
  std::vector<Tri> boundaryFaces;     // faces used by exactly one tet, outward oriented, sorted

  int vertexCount() const { return static_cast<int>(rest.size()); }
  int tetCount() const { return static_cast<int>(tets.size()); }
};

// What validation changed or noticed while building a mesh.
struct MeshReport {
  int flippedTets = 0;         // negatively oriented tets that were re-ordered
  int droppedVertices = 0;     // vertices referenced by no tet, removed (indices compacted)
  double minRelativeVolume = 0;  // min over tets of 6V / (longest edge)³ after flipping (dimensionless)
};

struct MeshBuildOptions {
  // A tet whose 6·|V| / (longest edge)³ (dimensionless) is below this is degenerate and rejected.
  double degenerateTolerance = 1e-10;
  // Vertices used by no tet are removed (true) or are an error (false).
  bool dropUnusedVertices = true;
};

// Validates vertices and tets and builds the derived topology. `source` names the input in errors
// ("box.ele", "generator box"). Rejects: non-finite coordinates, indices out of range, repeated
// indices in a tet, degenerate tets (named by index), empty input. Flips negatively oriented tets.
Result<TetMesh> buildTetMesh(std::vector<Vec3> vertices, std::vector<Tet> tets, const std::string& source,
                             const MeshBuildOptions& options = {}, MeshReport* report = nullptr);

// Signed volume of tet (a, b, c, d): ((b−a)×(c−a))·(d−a) / 6 (m³).
double signedTetVolume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

// Sum of the tets' rest volumes (m³).
double totalRestVolume(const TetMesh& mesh);

// Mean rest length of the mesh's edges (m); 1 for a mesh without edges.
double meanEdgeLength(const TetMesh& mesh);

// True when every boundary edge is shared by exactly two boundary faces with opposite orientation.
bool isClosedManifold(const std::vector<Tri>& faces);

}  // namespace cleave
