// Lattice mesher: BCC lattice → inside tets → manifold repair → boundary snapping, for any shape that can
// answer "closest surface point and signed distance" queries. Shared by the generators and the tetrahedraliser.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "cleave/tet_mesh.h"
#include "cleave/tetrahedralize.h"
#include "surface_distance.h"

namespace cleave {

struct ShapeQuery {
  std::function<ClosestPoint(const Vec3&)> closest;  // nearest surface point and signed distance (<0 inside)
  Eigen::AlignedBox3d bounds;                       // bounding box of the solid (m)
};

// Topology of the kept lattice tets, before snapping (vertices compacted to those used).
struct LatticeSelection {
  std::vector<Vec3> vertices;         // lattice positions (m)
  std::vector<ClosestPoint> closest;  // per vertex, the query answer at its lattice position
  std::vector<Tet> tets;              // positively oriented
  int selectedTets = 0, repairTets = 0, droppedTets = 0;
};

// Kept tets of the BCC lattice with cube edge cellSize, with a closed manifold boundary.
Result<LatticeSelection> selectLatticeTets(const ShapeQuery& shape, double cellSize, const std::string& source);

// Snaps the boundary of a selection onto the surface and builds the mesh.
Result<TetMesh> snapAndBuild(const ShapeQuery& shape, LatticeSelection selection, double minSnapQuality,
                             const std::string& source, LatticeMeshReport* report);

// selectLatticeTets + snapAndBuild at a given cell size.
Result<TetMesh> meshShape(const ShapeQuery& shape, double cellSize, double minSnapQuality, const std::string& source,
                          LatticeMeshReport* report);

// Bisects the cell size so the vertex count is within countTolerance of target (or as close as it gets).
Result<TetMesh> meshShapeToCount(const ShapeQuery& shape, double volume, int target, double countTolerance,
                                 double minSnapQuality, const std::string& source, LatticeMeshReport* report);

// Min over tets of the six dihedral angles (degrees).
double minDihedralDegrees(const std::vector<Vec3>& vertices, const std::vector<Tet>& tets);

}  // namespace cleave
