// Particle numbering at cook time (CookSettings::particleOrder): slabs across the body's longest axis.
#pragma once

#include <vector>

#include "cleave/result.h"
#include "cleave/tet_mesh.h"

namespace cleave {

// order[k] = the vertex that becomes vertex k: vertices sorted by (slab along the longest axis of the
// rest bounding box, row along the middle axis, coordinate along the shortest axis, input index), slabs
// and rows one mean edge length wide. The leading part of the order is then a slab of the body, so the
// contiguous index ranges threads take are compact pieces of it.
std::vector<int> slabOrder(const TetMesh& mesh);

// The mesh with vertex order[k] as vertex k (order a permutation of the vertices); tets keep their
// corners' order and are sorted by their lowest new corner (ties: input order), so a tet sits near its
// vertices in memory. The topology is rebuilt (buildTetMesh).
Result<TetMesh> renumberVertices(TetMesh mesh, const std::vector<int>& order);

}  // namespace cleave
