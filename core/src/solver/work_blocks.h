// WorkBlocks: the step's loops in blocks of about equal work, the particles' and the clusters' lined up.
//
// The solver's two loops per iteration cost about a membership each: the cluster pass sums its members,
// the goal pass averages each particle's clusters. Blocks of equal membership counts balance the task
// system's threads, and when cluster block m·k starts where particle block k does (by the running
// count of memberships), a thread's clusters are mostly those of its own particles: a 1-ring table,
// cluster c seeded at particle c, has the same prefix of memberships on both sides, and a split puts
// its two children where their parent was, so the count still lines them up. Blocks by cluster index
// would not: a crack's extra clusters shift every later cluster index, and with them the cluster
// pass's blocks off the particles' ones, so a thread's clusters would largely hold another thread's
// particles.
#pragma once

#include <vector>

#include "cleave/clusters.h"

namespace cleave {

struct WorkBlocks {
  std::vector<int> particleStart;  // P + 1 ascending, first 0, last #V: block k is [start[k], start[k+1])
  std::vector<int> clusterStart;   // m·P + 1 ascending, first 0, last #C
  int particleBlocks() const { return static_cast<int>(particleStart.size()) - 1; }
  int clusterBlocks() const { return static_cast<int>(clusterStart.size()) - 1; }
};

// Starts of `blocks` ranges over [0, count) whose weights (offsets[i+1] − offsets[i], offsets a prefix
// sum of count + 1 entries) are about equal: start k is the first index whose prefix reaches k/blocks
// of the total, rounded down to a multiple of `align` (ranges may be empty; starts ascend).
std::vector<int> equalWeightStarts(const std::vector<int>& offsets, int blocks, int align);

// Blocks for a body's table: ~particleGrain particles a particle block (their count a multiple of 4,
// so 2 and 4 threads split both loops at the same block), ~clusterGrain clusters a cluster block (a
// whole number m ≥ 1 of them a particle block); every start on a multiple of kRotationBatch.
WorkBlocks makeWorkBlocks(const Clusters& clusters, const ParticleMemberships& memberships, int particleGrain,
                          int clusterGrain);

// Whether block k (of the blocks `starts` delimits) ends less than `reach` indices below the end of a
// thread's segment other than the last, when `threads` threads split the blocks into contiguous segments
// as ThreadPoolTaskSystem does: thread w's are blocks [w·B/S, (w+1)·B/S), S = min(threads, B).
bool nearASegmentEnd(const std::vector<int>& starts, int k, int threads, int reach);

}  // namespace cleave
