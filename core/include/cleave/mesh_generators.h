// Tet mesh generators: a regular box, and lattice-meshed sphere, capsule and dumbbell (positions in m).
//
// The box is exact: a grid of cubes, each split into 6 tets around a main diagonal (Freudenthal/Kuhn
// split), mirrored from cube to cube so neighbouring faces match and the grid is mirror-symmetric about
// every plane of corners (its masses and clusters lean no way). The curved shapes are
// meshed from their exact signed-distance functions by the BCC lattice mesher of tetrahedralize.h
// (cellSize = BCC cube edge, ≈ 2 vertices per cellSize³ of volume). Every result is built by buildTetMesh:
// all tets positive, boundary closed and manifold, deterministic.
#pragma once

#include "cleave/result.h"
#include "cleave/tet_mesh.h"
#include "cleave/tetrahedralize.h"
#include "cleave/types.h"

namespace cleave {

// Box of the given size (m) centred at the origin with cells.x × cells.y × cells.z cubes (6 tets each).
Result<TetMesh> makeBox(const Vec3& size, const Eigen::Vector3i& cells);

// Box with max(1, round(size/cellSize)) cells per axis.
Result<TetMesh> makeBox(const Vec3& size, double cellSize);

// Sphere of the given radius (m) centred at the origin.
Result<TetMesh> makeSphere(double radius, double cellSize, LatticeMeshReport* report = nullptr);

// Capsule along Y centred at the origin: a cylinder of cylinderLength (m, between the hemisphere centres)
// capped by hemispheres of the given radius. Total length cylinderLength + 2·radius.
Result<TetMesh> makeCapsule(double radius, double cylinderLength, double cellSize,
                            LatticeMeshReport* report = nullptr);

// Two balls joined by a cylindrical bar along Y, centred at the origin. Ball centres sit at
// y = ±(barLength/2 + ballRadius), so the bar's free length between the balls (on the axis) is barLength and
// the total length is barLength + 4·ballRadius. The bar runs centre to centre, hidden inside the balls.
struct DumbbellShape {
  double ballRadius = 0.1;   // m
  double barRadius = 0.035;  // m, < ballRadius
  double barLength = 0.2;    // m, gap between the two balls along the axis
};

Result<TetMesh> makeDumbbell(const DumbbellShape& shape, double cellSize, LatticeMeshReport* report = nullptr);

// Analytic volume of a dumbbell (m³): two balls + bar − the two bar/ball overlaps.
double dumbbellVolume(const DumbbellShape& shape);

// Cell size of the paper dumbbell: with DumbbellShape{} it gives 2,489 vertices, as in the paper.
inline constexpr double kPaperDumbbellCellSize = 0.0215;

// The dumbbell every scene uses: makeDumbbell(DumbbellShape{}, kPaperDumbbellCellSize).
Result<TetMesh> makePaperDumbbell(LatticeMeshReport* report = nullptr);

}  // namespace cleave
