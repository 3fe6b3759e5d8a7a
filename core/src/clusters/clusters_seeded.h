// buildClusters with the seeds walked in a given order (cookBody's particle orders): the clusters of
// a renumbered mesh can then be the same particle sets as those of the mesh it was renumbered from.
#pragma once

#include <vector>

#include "cleave/clusters.h"

namespace cleave {

// As buildClusters, but seeds are picked walking the vertices in the order of `seedWalk` (a
// permutation of the vertices; nullptr: index order), and clusters are numbered by ascending seed.
Clusters buildClustersWalkingSeeds(const TetMesh& mesh, int rings, const std::vector<int>* seedWalk);

}  // namespace cleave
