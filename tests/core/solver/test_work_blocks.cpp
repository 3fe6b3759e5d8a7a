// Work blocks: the step's loops in ranges of about equal work, the cluster pass's lined up with the
// goal pass's so that a thread's clusters are mostly those of its own particles, before and after splits.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "body/body_internals.h"
#include "cleave/body.h"
#include "cleave/body_asset.h"
#include "cleave/mesh_generators.h"
#include "dumbbell_pull_setup.h"
#include "solver/work_blocks.h"

using namespace cleave;

namespace {

// Prefix sums of `weights`.
std::vector<int> prefixOf(const std::vector<int>& weights) {
  std::vector<int> offsets{0};
  for (int w : weights) offsets.push_back(offsets.back() + w);
  return offsets;
}

// Memberships whose cluster is in the first `clusterEnd` clusters and whose particle is not in the
// first `particleEnd` particles, or the other way round: a membership a thread reads from the other's half.
long crossHalf(const Clusters& clusters, int clusterEnd, int particleEnd) {
  long cross = 0;
  for (int c = 0; c < clusters.count(); ++c)
    for (int k = clusters.memberOffsets[c]; k < clusters.memberOffsets[c + 1]; ++k)
      cross += (c < clusterEnd) != (clusters.members[k] < particleEnd);
  return cross;
}

}  // namespace

TEST(WorkBlocks, StartsCoverTheRangeAscendingAlignedAndEvenlyWeighted) {
  std::mt19937 rng(7);
  for (int count : {1, 2, 7, 16, 100, 2489})
    for (int blocks : {1, 2, 3, 4, 20, 80})
      for (int align : {1, 8, 16}) {
        std::vector<int> weights(count);
        for (int& w : weights) w = static_cast<int>(rng() % 30);
        const std::vector<int> offsets = prefixOf(weights);
        const std::vector<int> start = equalWeightStarts(offsets, blocks, align);
        ASSERT_EQ(start.size(), static_cast<size_t>(blocks) + 1);
        EXPECT_EQ(start.front(), 0);
        EXPECT_EQ(start.back(), count);
        const long total = offsets.back();
        for (int k = 1; k < blocks; ++k) {
          EXPECT_LE(start[k - 1], start[k]);
          EXPECT_EQ(start[k] % align, 0) << "start " << k << " of " << blocks;
          // The prefix at a start falls short of its share by less than the weights of one alignment step
          // and of the index the rounding skipped (at most align + 1 indices of weight < 30).
          const long share = total * k / blocks;
          EXPECT_LE(offsets[start[k]], share + 29) << "count " << count << " blocks " << blocks << " align " << align;
          EXPECT_GE(offsets[start[k]], share - 29L * (align + 1)) << "count " << count << " blocks " << blocks << " align " << align;
        }
      }
}

TEST(WorkBlocks, EmptyAndWeightlessRangesGiveEmptyBlocksNotAFault) {
  EXPECT_EQ(equalWeightStarts({}, 3, 8), (std::vector<int>{0, 0, 0, 0}));
  EXPECT_EQ(equalWeightStarts({0}, 3, 8), (std::vector<int>{0, 0, 0, 0}));
  EXPECT_EQ(equalWeightStarts({0, 0, 0, 0}, 2, 1), (std::vector<int>{0, 0, 3}));
}

// The paper dumbbell (1 ring, particles in slabs) pulled apart: at every step, before and after its
// clusters split, the two threads' halves of the cluster pass read no more memberships of the other
// thread's particles than halves by index would, and under 1 % of them.
TEST(WorkBlocks, ClusterBlocksStayLinedUpWithTheParticlesThroughSplits) {
  auto asset = cookBody(makePaperDumbbell().value(),
                        CookSettings{.density = 1000, .rings = 1, .particleOrder = ParticleOrder::Slabs})
                   .value();
  Body body = Body::create(asset, demo::dumbbellPullSettings(10)).value();
  demo::pinDumbbellPull(body);
  int split = 0;
  long worseByIndex = 0;
  for (int k = 0; k < 20; ++k) {
    body.step(1.0 / 60);
    split += body.lastStepStats().clustersSplit;
    const BodyState& s = BodyInternals::state(body);
    const WorkBlocks& w = s.workBlocks;
    const int n = body.particleCount(), nc = s.clusters->count();
    ASSERT_EQ(w.particleStart.back(), n);
    ASSERT_EQ(w.clusterStart.back(), nc);
    ASSERT_EQ(w.clusterBlocks() % w.particleBlocks(), 0);
    ASSERT_EQ(w.particleBlocks() % 2, 0);
    const long total = static_cast<long>(s.clusters->members.size());
    const long byBlocks = crossHalf(*s.clusters, w.clusterStart[w.clusterBlocks() / 2], w.particleStart[w.particleBlocks() / 2]);
    const long byIndex = crossHalf(*s.clusters, nc / 2, n / 2);
    // Before the first split the clusters are the particles' own, in their order, and the blocks cut both
    // at the particles' weight midpoint (rounded to kRotationBatch), a slab of the bar other than index n/2's,
    // which on a symmetric mesh may cross a few more memberships: then they must cross no more than that cut.
    const int cut = w.particleStart[w.particleBlocks() / 2];
    EXPECT_LE(byBlocks, split == 0 ? std::max(byIndex, crossHalf(*s.clusters, cut, cut)) : byIndex) << "step " << k;
    EXPECT_LT(byBlocks, total / 100) << "step " << k;
    worseByIndex = std::max(worseByIndex, byIndex - byBlocks);
  }
  EXPECT_GT(split, 20);                 // the bar cracked: the table was rebuilt with children
  // After the splits, halves by index cross the particle halves much more (the test can tell the two apart).
  EXPECT_GT(worseByIndex, 300) << worseByIndex;
}

// The blocks run top down (Body::step) are the ones ending less than `reach` indices below the end of
// a thread's segment under ThreadPoolTaskSystem's split, in every segment but the last, and no others;
// one thread has no segment end.
TEST(WorkBlocks, NearASegmentEndAreTheBlocksJustBelowEachThreadsEnd) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const int blocks = 1 + static_cast<int>(rng() % 90);
    std::vector<int> starts{0};
    for (int k = 0; k < blocks; ++k) starts.push_back(starts.back() + static_cast<int>(rng() % 60));
    const int reach = 1 + static_cast<int>(rng() % 200);
    for (int threads : {1, 2, 3, 4, 8}) {
      const int segments = std::min(threads, blocks);
      int flagged = 0;
      for (int w = 0; w < segments; ++w) {
        const int first = w * blocks / segments, end = (w + 1) * blocks / segments;
        for (int k = first; k < end; ++k) {
          const bool expected = w + 1 < segments && starts[static_cast<size_t>(k) + 1] > starts[static_cast<size_t>(end)] - reach;
          flagged += nearASegmentEnd(starts, k, threads, reach);
          EXPECT_EQ(nearASegmentEnd(starts, k, threads, reach), expected)
              << "trial " << trial << " threads " << threads << " block " << k << " of " << blocks;
        }
      }
      if (threads == 1) {
        EXPECT_EQ(flagged, 0);
      }
    }
  }
}

// On real bodies' blocks split between two threads (the dumbbell, a lattice box; before and after the
// dumbbell's splits), the top-down blocks are the first thread's last ones in both loops: the page of
// Vec3s below the boundary, and no block more.
TEST(WorkBlocks, TopDownBlocksHoldAPageBelowTheBoundaryOfRealBodies) {
  constexpr int reach = 4096 / static_cast<int>(sizeof(Vec3));
  auto dumbbell = cookBody(makePaperDumbbell().value(),
                           CookSettings{.density = 1000, .rings = 1, .particleOrder = ParticleOrder::Slabs})
                      .value();
  auto box = cookBody(makeBox(Vec3(0.6, 0.3, 0.3), Eigen::Vector3i(24, 12, 12)).value(), CookSettings{.density = 1000, .rings = 2})
                 .value();
  Body pulled = Body::create(dumbbell, demo::dumbbellPullSettings(10)).value();
  demo::pinDumbbellPull(pulled);
  std::vector<Body> bodies;
  bodies.push_back(Body::create(box, BodySettings{}).value());
  bodies.push_back(pulled);
  for (int k = 0; k < 12; ++k) pulled.step(1.0 / 60);
  ASSERT_GT(pulled.clusters().count(), bodies[1].clusters().count());  // it split
  bodies.push_back(std::move(pulled));
  for (const Body& body : bodies) {
    const WorkBlocks& w = BodyInternals::state(body).workBlocks;
    for (const std::vector<int>* starts : {&w.particleStart, &w.clusterStart}) {
      const int count = static_cast<int>(starts->size()) - 1, half = count / 2;
      ASSERT_GE(count, 4);
      const int boundary = (*starts)[static_cast<size_t>(half)];
      int covered = 0, longest = 0;
      for (int k = 0; k < count; ++k) {
        longest = std::max(longest, (*starts)[static_cast<size_t>(k) + 1] - (*starts)[static_cast<size_t>(k)]);
        const bool topDown = nearASegmentEnd(*starts, k, 2, reach);
        EXPECT_EQ(topDown, k < half && (*starts)[static_cast<size_t>(k) + 1] > boundary - reach) << "block " << k;
        if (topDown) covered += (*starts)[static_cast<size_t>(k) + 1] - (*starts)[static_cast<size_t>(k)];
      }
      EXPECT_GE(covered, std::min(reach, boundary));
      EXPECT_LT(covered, reach + longest);  // no more than the blocks that reach into the page
    }
  }
}
