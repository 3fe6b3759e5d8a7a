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
  return w;
}

bool nearASegmentEnd(const std::vector<int>& starts, int k, int threads, int reach) {
  const long blocks = static_cast<long>(starts.size()) - 1;
  const long segments = std::min<long>(threads, blocks);
  for (long w = 1; w < segments; ++w) {
    const long first = (w - 1) * blocks / segments, end = w * blocks / segments;  // the segment before end
    if (k >= first && k < end) return starts[static_cast<size_t>(k) + 1] > starts[static_cast<size_t>(end)] - reach;
  }
  return false;
}

}  // namespace cleave
