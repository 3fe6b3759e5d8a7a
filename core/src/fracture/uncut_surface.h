// The surface of a body no crack has cut, derived from the mesh alone, without the piece geometry.
//
// Until the first crack a body's fracture geometry would be the mesh itself (one piece per tet, every
// shared face closed), and FractureGeometry::initialise + rebuildTopology would spend several hundred
// bytes per particle (face records, per-node and per-tet piece lists, corner slots) to find what the
// mesh already says: one surface vertex per fan of tets around a node joined through faces, the
// boundary faces as triangles, the face-connected components as fragments. This computes the same
// fields bit for bit in memory proportional to the particles and the boundary, so the piece geometry
// is built only when a crack first needs it.
#pragma once

#include "cleave/tet_mesh.h"
#include "fracture_geometry.h"

namespace cleave {

// Fills the surface fields of `g` (particleCount, vertexNode, vertexParent, vertexOffset,
// surfaceTriangles, surfaceKind, surfaceFragment, fragmentCount) as rebuildTopology gives them for
// the uncut mesh; leaves the piece fields (nodeRest, pieces, cornerVertex, pieceFragment, ...) empty.
void buildUncutSurface(const TetMesh& mesh, FractureGeometry& g);

}  // namespace cleave
