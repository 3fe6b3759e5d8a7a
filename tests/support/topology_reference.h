// The from-scratch reference of FractureGeometry::rebuildTopology, for tests only.
#pragma once

#include <vector>

#include "fracture/fracture_geometry.h"

namespace cleave {

// The same result as g.rebuildTopology, bit for bit, by re-deriving every surface vertex, surface face
// and surface edge of the body in every pinch round (rebuildTopology re-derives only around the faces
// each round holds closed).
void rebuildTopologyFromScratch(FractureGeometry& g, const ParticleMemberships& memberships,
                                const std::vector<Vec3>& particleRest, const std::vector<int>* particleGroup = nullptr);

}  // namespace cleave
