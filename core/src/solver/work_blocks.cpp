#include "work_blocks.h"

#include <algorithm>
#include <cmath>

#include "rotation_batch.h"

namespace cleave {

std::vector<int> equalWeightStarts(const std::vector<int>& offsets, int blocks, int align) {
  std::vector<int> start(static_cast<size_t>(blocks) + 1, 0);
  if (offsets.size() < 2) return start;
  const int count = static_cast<int>(offsets.size()) - 1;
  const long total = offsets.back() - offsets.front();
  for (int k = 1; k < blocks; ++k) {
    const long target = offsets.front() + total * k / blocks;
    int i = static_cast<int>(std::lower_bound(offsets.begin(), offsets.end() - 1, target) - offsets.begin());
    i -= i % align;
    start[k] = std::max(start[k - 1], std::min(i, count));
  }
  start[blocks] = count;
  return start;
}

WorkBlocks makeWorkBlocks(const Clusters& clusters, const ParticleMemberships& memberships, int particleGrain,
                          int clusterGrain) {
  const int n = static_cast<int>(memberships.offsets.size()) - 1, nc = clusters.count();
  int p = std::max(1, (n + particleGrain - 1) / particleGrain);
  if (p > 2) p = (p + 3) / 4 * 4;
  const int m = std::max(1, static_cast<int>(std::lround(static_cast<double>(nc) / (static_cast<double>(clusterGrain) * p))));
  WorkBlocks w;
  // The same alignment on both sides: a 1-ring table's two prefixes are the same array before any split,
  // so its starts are the same indices.
  w.particleStart = equalWeightStarts(memberships.offsets, p, kRotationBatch);
  w.clusterStart = equalWeightStarts(clusters.memberOffsets, m * p, kRotationBatch);
  // The reach of each block in the other pass: the blocks of its memberships' other ends.
  std::vector<int> particleBlock(static_cast<size_t>(n)), clusterBlock(static_cast<size_t>(nc));
  for (int k = 0; k < w.particleBlocks(); ++k)
    for (int i = w.particleStart[k]; i < w.particleStart[k + 1]; ++i) particleBlock[i] = k;
  for (int k = 0; k < w.clusterBlocks(); ++k)
    for (int c = w.clusterStart[k]; c < w.clusterStart[k + 1]; ++c) clusterBlock[c] = k;
  auto widen = [](std::vector<int>& reach, int k, int other) {
    if (reach[2 * k] >= reach[2 * k + 1]) {
      reach[2 * k] = other;
      reach[2 * k + 1] = other + 1;
    } else {
      reach[2 * k] = std::min(reach[2 * k], other);
      reach[2 * k + 1] = std::max(reach[2 * k + 1], other + 1);
    }
  };
  w.particleReach.assign(2 * static_cast<size_t>(w.particleBlocks()), 0);
  w.clusterReach.assign(2 * static_cast<size_t>(w.clusterBlocks()), 0);
  for (int c = 0; c < nc; ++c)
    for (int e = clusters.memberOffsets[c]; e < clusters.memberOffsets[c + 1]; ++e) {
      const int i = clusters.members[e];
      widen(w.particleReach, particleBlock[i], clusterBlock[c]);
      widen(w.clusterReach, clusterBlock[c], particleBlock[i]);
    }
  return w;
}

}  // namespace cleave
