// Built-in tetrahedraliser: a BCC lattice clipped to a closed triangle surface, boundary snapped onto it.
//
// The lattice is body-centred cubic (cube corners plus cube centres, 12 tets per cube, all congruent). A tet
// is kept when the mean signed distance of its corners is negative; the largest face-connected piece is kept,
// internal voids are filled and every non-manifold boundary vertex gets its whole lattice star added, so the
// boundary is a closed 2-manifold. Boundary vertices are then moved onto the surface in steps that are only
// accepted while every incident tet keeps 6V/l_max³ >= minSnapQuality, so no tet is ever inverted.
//
// Units: positions are taken as they are in the surface (the library reads them as m). The bundled
// demos/assets/bunny.obj is about 10 units across; scale it (e.g. by 0.01 for a 10 cm bunny) before or
// after meshing. Mesh at load time, not per frame (each bisection step runs a whole lattice selection).
// Sharp edges and corners of the input are rounded off (snapping goes to the closest point, not to features).
#pragma once

#include "cleave/result.h"
#include "cleave/surface_mesh.h"
#include "cleave/tet_mesh.h"

namespace cleave {

// The most vertices tetrahedralizeSurface makes, asked for by count or implied by cellSize (a larger mesh
// takes minutes and gigabytes to build); beyond it the call fails at once, saying what was asked.
inline constexpr int kMaxTetrahedralizeVertices = 1'000'000;

struct TetrahedralizeOptions {
  int targetVertexCount = 5000;  // used when cellSize is 0: the cell size is bisected to hit this count (8..kMax...)
  double cellSize = 0;           // BCC cube edge (m); > 0 overrides targetVertexCount (≈ 2 vertices per cellSize³)
  double countTolerance = 0.03;  // relative vertex-count error at which the bisection stops (dimensionless)
  // 6V/l_max³ floor while snapping (dimensionless; regular tet 0.71, BCC tet 0.5). A higher floor gives a larger
  // minimum dihedral angle but leaves more boundary vertices short of the surface.
  double minSnapQuality = 0.1;
};

// What a lattice mesher did (filled by tetrahedralizeSurface and the implicit-shape generators).
struct LatticeMeshReport {
  double cellSize = 0;         // BCC cube edge used (m)
  int evaluations = 0;         // lattice selections run (bisection steps + 1)
  int selectedTets = 0;        // tets kept by the inside test, before repair
  int repairTets = 0;          // tets added to fill voids and make the boundary manifold
  int droppedTets = 0;         // tets of smaller disconnected pieces, removed
  int boundaryVertices = 0;    // vertices on the boundary
  int snappedVertices = 0;     // boundary vertices moved all the way onto the surface
  double maxSurfaceGap = 0;    // largest remaining distance of a boundary vertex from the surface (m)
  double meanSurfaceGap = 0;   // mean distance of the boundary vertices from the surface (m)
  double minRelativeVolume = 0;  // min over tets of 6V/l_max³ (dimensionless)
  double minDihedralDegrees = 0;  // min over tets of the dihedral angles (degrees)
};

// Tetrahedralises a closed, outward-oriented surface (rejects an open or non-manifold one, naming an edge).
Result<TetMesh> tetrahedralizeSurface(const TriangleSurface& surface, const TetrahedralizeOptions& options = {},
                                      LatticeMeshReport* report = nullptr);

}  // namespace cleave
