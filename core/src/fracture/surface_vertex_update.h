// Surface vertices re-derived only at the nodes whose slot classes or anchors changed, the rest
// renamed from the last call: the same ids, nodes, parents and offsets as numberSurfaceVertices.
#pragma once

#include <vector>

#include "fracture_topology_util.h"

namespace cleave::fracture_detail {

// Where the last call's numbering is kept (g.topologyCache: vertexHead, numberedAnchor,
// numberedPieces, vertexCount) and `nodes` (ascending, distinct) lists every node whose slot classes
// may differ from that call's, renumbers g's surface vertices as numberSurfaceVertices would: ids by
// first slot, each vertex following its particle corner, else the nearest anchor of its pieces.
// Nodes of pieces whose anchor changed are added here. Then records the numbering for the next call.
void updateSurfaceVertices(FractureGeometry& g, Dsu& slots, const std::vector<Vec3>& particleRest,
                           const std::vector<int>& nodes);

// Records a full numbering (numberSurfaceVertices just ran) for updateSurfaceVertices' next call.
void recordSurfaceVertices(FractureGeometry& g);

}  // namespace cleave::fracture_detail
