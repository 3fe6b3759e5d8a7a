// Clusters: n-ring particle clusters of a tet mesh, their membership weights and the cluster↔tet map.
#pragma once

#include <vector>

#include "cleave/tet_mesh.h"

namespace cleave {

// Membership is stored as offset/index/weight arrays (CSR), one row per cluster:
//   members[memberOffsets[c] .. memberOffsets[c+1]) are the particles of cluster c, ascending.
// Mass sharing is a partition of unity (Jones et al. 2016): a particle held by N clusters has weight
// w = 1/N in each, so Σ_c w·m = m and the clusters' masses add up to the body's mass exactly.
struct Clusters {
  std::vector<int> memberOffsets;  // #C+1
  std::vector<int> members;        // particle index per membership
  std::vector<double> weights;     // w_ic per membership (dimensionless, Σ_c w_ic = 1)
  std::vector<int> seeds;          // #C seed particle of each cluster (-1 for a cluster made by a split)
  // Tets owned by each cluster (CSR, ascending): the tets fracture surfaces are cut from.
  std::vector<int> tetOffsets;  // #C+1
  std::vector<int> tets;

  int count() const { return static_cast<int>(seeds.size()); }
  int size(int c) const { return memberOffsets[c + 1] - memberOffsets[c]; }
};

// Particle → membership map (the transpose of Clusters' membership rows), for per-particle gathers in
// a fixed order: memberships of particle i are entries [offsets[i], offsets[i+1]) of `membership`,
// each an index into Clusters::members, ordered by ascending cluster.
struct ParticleMemberships {
  std::vector<int> offsets;     // #V+1
  std::vector<int> membership;  // index into Clusters::members
  std::vector<int> cluster;     // cluster of each entry
};

// Builds n-ring clusters (rings ≥ 1). Seeds: walk vertices in index order; a vertex becomes a seed
// unless an existing seed lies within rings−1 edge hops. Each seed's cluster is its rings-hop
// neighbourhood. A tet is owned by every cluster holding all four corners; a tet no cluster holds whole
// is owned by the lowest-index cluster holding any of its corners, so no tet is orphaned.
Clusters buildClusters(const TetMesh& mesh, int rings);

// Recomputes weights as 1 / (number of clusters holding the particle).
void assignPartitionOfUnityWeights(Clusters& clusters, int particleCount);

ParticleMemberships transposeMemberships(const Clusters& clusters, int particleCount);
// The same into `out`, reusing its storage.
void transposeMemberships(const Clusters& clusters, int particleCount, ParticleMemberships& out);

// Groups of particles that move together: connected components of "shares a cluster". Returns a
// group id per particle, numbered 0.. in order of each group's lowest particle index.
std::vector<int> particleGroups(const Clusters& clusters, int particleCount, int* groupCount = nullptr);

}  // namespace cleave
