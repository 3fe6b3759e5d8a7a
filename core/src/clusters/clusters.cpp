#include "cleave/clusters.h"

#include <algorithm>

#include "clusters_seeded.h"

namespace cleave {

namespace {

// Breadth-first edge hops from `start`, up to `maxHops`; appends reached vertices to `out` (unsorted).
void collectWithinHops(const TetMesh& mesh, int start, int maxHops, std::vector<int>& stamp, int mark,
                       std::vector<int>& out) {
  out.clear();
  out.push_back(start);
  stamp[start] = mark;
  size_t frontBegin = 0;
  for (int hop = 0; hop < maxHops; ++hop) {
    const size_t frontEnd = out.size();
    for (size_t k = frontBegin; k < frontEnd; ++k) {
      const int v = out[k];
      for (int e = mesh.neighborOffsets[v]; e < mesh.neighborOffsets[v + 1]; ++e) {
        const int w = mesh.neighbors[e];
        if (stamp[w] != mark) {
          stamp[w] = mark;
          out.push_back(w);
        }
      }
    }
    frontBegin = frontEnd;
  }
}

}  // namespace

Clusters buildClusters(const TetMesh& mesh, int rings) { return buildClustersWalkingSeeds(mesh, rings, nullptr); }

Clusters buildClustersWalkingSeeds(const TetMesh& mesh, int rings, const std::vector<int>* seedWalk) {
  rings = std::max(rings, 1);
  const int n = mesh.vertexCount();
  Clusters c;
  c.memberOffsets.push_back(0);
  std::vector<int> covered(n, 0);  // 1 when a seed lies within rings−1 hops
  std::vector<int> stamp(n, -1);
  std::vector<int> reach;
  int mark = 0;
  for (int k = 0; k < n; ++k) {
    const int v = seedWalk ? (*seedWalk)[k] : k;
    if (covered[v]) continue;
    c.seeds.push_back(v);
    collectWithinHops(mesh, v, rings - 1, stamp, mark++, reach);
    for (int w : reach) covered[w] = 1;
  }
  std::sort(c.seeds.begin(), c.seeds.end());  // already ascending when walking in index order
  for (int v : c.seeds) {
    collectWithinHops(mesh, v, rings, stamp, mark++, reach);
    std::sort(reach.begin(), reach.end());
    c.members.insert(c.members.end(), reach.begin(), reach.end());
    c.memberOffsets.push_back(static_cast<int>(c.members.size()));
  }
  assignPartitionOfUnityWeights(c, n);

  // Cluster↔tet map: tets whose four corners are members, plus orphans to the first cluster touching them.
  const int nc = c.count();
  const ParticleMemberships pm = transposeMemberships(c, n);
  std::vector<std::vector<int>> owned(nc);
  std::vector<int> counts;
  for (int t = 0; t < mesh.tetCount(); ++t) {
    const Tet& tet = mesh.tets[t];
    // A cluster holds the whole tet iff it appears in all four corners' membership lists.
    bool any = false;
    for (int e = pm.offsets[tet[0]]; e < pm.offsets[tet[0] + 1]; ++e) {
      const int cl = pm.cluster[e];
      bool all = true;
      for (int k = 1; k < 4 && all; ++k) {
        const auto b = pm.cluster.begin() + pm.offsets[tet[k]];
        const auto en = pm.cluster.begin() + pm.offsets[tet[k] + 1];
        all = std::binary_search(b, en, cl);
      }
      if (all) {
        owned[cl].push_back(t);
        any = true;
      }
    }
    if (!any) {
      int first = nc;
      for (int v : tet)
        if (pm.offsets[v + 1] > pm.offsets[v]) first = std::min(first, pm.cluster[pm.offsets[v]]);
      if (first < nc) owned[first].push_back(t);
    }
  }
  // Exact sizes: the asset keeps these for its lifetime (grown by insertion, members would hold up to
  // twice their size).
  c.members.shrink_to_fit();
  c.memberOffsets.shrink_to_fit();
  c.seeds.shrink_to_fit();
  size_t ownedTotal = 0;
  for (const auto& o : owned) ownedTotal += o.size();
  c.tets.reserve(ownedTotal);
  c.tetOffsets.reserve(nc + 1);
  c.tetOffsets.push_back(0);
  for (int cl = 0; cl < nc; ++cl) {
    c.tets.insert(c.tets.end(), owned[cl].begin(), owned[cl].end());
    c.tetOffsets.push_back(static_cast<int>(c.tets.size()));
  }
  return c;
}

void assignPartitionOfUnityWeights(Clusters& clusters, int particleCount) {
  std::vector<int> holders(particleCount, 0);
  for (int p : clusters.members) ++holders[p];
  clusters.weights.resize(clusters.members.size());
  for (size_t k = 0; k < clusters.members.size(); ++k) clusters.weights[k] = 1.0 / holders[clusters.members[k]];
}

ParticleMemberships transposeMemberships(const Clusters& clusters, int particleCount) {
  ParticleMemberships pm;
  transposeMemberships(clusters, particleCount, pm);
  return pm;
}

void transposeMemberships(const Clusters& clusters, int particleCount, ParticleMemberships& pm) {
  pm.offsets.assign(particleCount + 1, 0);
  for (int p : clusters.members) ++pm.offsets[p + 1];
  for (int i = 0; i < particleCount; ++i) pm.offsets[i + 1] += pm.offsets[i];
  pm.membership.resize(clusters.members.size());
  pm.cluster.resize(clusters.members.size());
  std::vector<int> cursor(pm.offsets.begin(), pm.offsets.end() - 1);
  for (int cl = 0; cl < clusters.count(); ++cl)  // ascending cluster order per particle
    for (int k = clusters.memberOffsets[cl]; k < clusters.memberOffsets[cl + 1]; ++k) {
      const int slot = cursor[clusters.members[k]]++;
      pm.membership[slot] = k;
      pm.cluster[slot] = cl;
    }
}

std::vector<int> particleGroups(const Clusters& clusters, int particleCount, int* groupCount) {
  std::vector<int> parent(particleCount);
  for (int i = 0; i < particleCount; ++i) parent[i] = i;
  auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (int c = 0; c < clusters.count(); ++c) {
    const int k0 = clusters.memberOffsets[c];
    for (int k = k0 + 1; k < clusters.memberOffsets[c + 1]; ++k) {
      const int a = find(clusters.members[k0]), b = find(clusters.members[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);  // the root is the lowest index
    }
  }
  std::vector<int> group(particleCount, -1);
  int next = 0;
  for (int i = 0; i < particleCount; ++i) {
    const int r = find(i);
    if (group[r] < 0) group[r] = next++;
    group[i] = group[r];
  }
  if (groupCount) *groupCount = next;
  return group;
}

}  // namespace cleave
