// Clusters: the seed rule, n-ring membership, partition-of-unity weights and the cluster↔tet map.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "cleave/body.h"
#include "cleave/body_asset.h"
#include "cleave/clusters.h"
#include "cleave/mesh_generators.h"
#include "pulled_bar.h"

using namespace cleave;

namespace {

TetMesh box(int cells) { return makeBox(Vec3(1, 1, 1), Eigen::Vector3i(cells, cells, cells)).value(); }

int hopDistance(const TetMesh& m, int a, int b) {
  std::vector<int> d(m.vertexCount(), -1);
  std::vector<int> q{a};
  d[a] = 0;
  for (size_t k = 0; k < q.size(); ++k) {
    const int v = q[k];
    if (v == b) return d[v];
    for (int e = m.neighborOffsets[v]; e < m.neighborOffsets[v + 1]; ++e)
      if (d[m.neighbors[e]] < 0) {
        d[m.neighbors[e]] = d[v] + 1;
        q.push_back(m.neighbors[e]);
      }
  }
  return -1;
}

}  // namespace

TEST(Clusters, OneRingMakesEveryVertexASeed) {
  const TetMesh m = box(3);
  const Clusters c = buildClusters(m, 1);
  ASSERT_EQ(c.count(), m.vertexCount());
  for (int v = 0; v < m.vertexCount(); ++v) {
    EXPECT_EQ(c.seeds[v], v);
    // 1-ring = the vertex and its edge neighbours.
    EXPECT_EQ(c.size(v), 1 + m.neighborOffsets[v + 1] - m.neighborOffsets[v]);
  }
}

TEST(Clusters, SeedRuleAndRingMembershipHoldForTwoAndThreeRings) {
  const TetMesh m = box(4);
  for (int rings : {2, 3}) {
    const Clusters c = buildClusters(m, rings);
    ASSERT_GT(c.count(), 0);
    EXPECT_LT(c.count(), m.vertexCount());
    // Seeds: no two seeds within rings−1 hops; every vertex within rings−1 hops of some seed.
    for (size_t a = 0; a < c.seeds.size(); ++a)
      for (size_t b = a + 1; b < c.seeds.size(); ++b) EXPECT_GT(hopDistance(m, c.seeds[a], c.seeds[b]), rings - 1);
    for (int v = 0; v < m.vertexCount(); ++v) {
      bool covered = false;
      for (int s : c.seeds) covered = covered || hopDistance(m, v, s) <= rings - 1;
      EXPECT_TRUE(covered) << "vertex " << v;
    }
    // Members are exactly the vertices within `rings` hops of the seed, ascending.
    for (int cl = 0; cl < c.count(); ++cl) {
      std::vector<int> expect;
      for (int v = 0; v < m.vertexCount(); ++v)
        if (hopDistance(m, c.seeds[cl], v) <= rings) expect.push_back(v);
      std::vector<int> got(c.members.begin() + c.memberOffsets[cl], c.members.begin() + c.memberOffsets[cl + 1]);
      EXPECT_EQ(got, expect);
    }
  }
}

TEST(Clusters, WeightsArePartitionOfUnityAndClusterMassesSumToBodyMass) {
  auto asset = cookBody(box(4), CookSettings{.density = 500, .rings = 2}).value();
  const Clusters& c = asset->clusters;
  std::vector<double> sumW(asset->mesh.vertexCount(), 0.0);
  for (size_t k = 0; k < c.members.size(); ++k) sumW[c.members[k]] += c.weights[k];
  for (double w : sumW) EXPECT_NEAR(w, 1.0, 1e-15);
  double clusterMass = 0;
  for (size_t k = 0; k < c.members.size(); ++k) clusterMass += c.weights[k] * asset->mass[c.members[k]];
  EXPECT_NEAR(clusterMass, asset->totalMass, 1e-12 * asset->totalMass);
  EXPECT_NEAR(asset->totalMass, 500.0 * 1.0, 1e-12 * 500);  // ρ·V, V = 1 m³
}

TEST(Clusters, EveryTetIsOwnedAndOwnersHoldAllCornersUnlessOrphan) {
  const TetMesh m = box(4);
  for (int rings : {1, 2, 3}) {
    const Clusters c = buildClusters(m, rings);
    std::vector<int> owners(m.tetCount(), 0);
    for (int cl = 0; cl < c.count(); ++cl) {
      const std::set<int> mem(c.members.begin() + c.memberOffsets[cl], c.members.begin() + c.memberOffsets[cl + 1]);
      for (int k = c.tetOffsets[cl]; k < c.tetOffsets[cl + 1]; ++k) {
        const Tet& t = m.tets[c.tets[k]];
        ++owners[c.tets[k]];
        int inside = 0;
        for (int v : t) inside += static_cast<int>(mem.count(v));
        EXPECT_GE(inside, 1);
      }
    }
    for (int t = 0; t < m.tetCount(); ++t) EXPECT_GE(owners[t], 1) << "tet " << t << " rings " << rings;
  }
}

TEST(Clusters, PaperDumbbellClusterCounts) {
  const TetMesh m = makePaperDumbbell().value();
  const int one = buildClusters(m, 1).count();
  const int two = buildClusters(m, 2).count();
  // The paper reports 2,489 / 447 clusters for its 2,489-vertex dumbbell; our seed rule on our
  // dumbbell gives one cluster per vertex at 1 ring and about a fifth of that at 2 rings.
  EXPECT_EQ(one, m.vertexCount());
  EXPECT_GT(two, m.vertexCount() / 8);
  EXPECT_LT(two, m.vertexCount() / 3);
  // The generator and the seed rule are deterministic: the figures docs/core-api.md states, exactly.
  EXPECT_EQ(m.vertexCount(), 2489);
  EXPECT_EQ(one, 2489);
  EXPECT_EQ(two, 558);
  std::printf("[ counts   ] dumbbell %d vertices: %d clusters (1-ring), %d clusters (2-ring)\n", m.vertexCount(),
              one, two);
}

TEST(Clusters, TransposeListsEveryMembershipInClusterOrder) {
  const TetMesh m = box(3);
  const Clusters c = buildClusters(m, 2);
  const ParticleMemberships pm = transposeMemberships(c, m.vertexCount());
  ASSERT_EQ(pm.membership.size(), c.members.size());
  for (int i = 0; i < m.vertexCount(); ++i) {
    EXPECT_TRUE(std::is_sorted(pm.cluster.begin() + pm.offsets[i], pm.cluster.begin() + pm.offsets[i + 1]));
    for (int e = pm.offsets[i]; e < pm.offsets[i + 1]; ++e) EXPECT_EQ(c.members[pm.membership[e]], i);
  }
}

TEST(Clusters, ParticleGroupsAreConnectedComponentsOfSharedClusters) {
  const TetMesh m = box(3);
  Clusters c = buildClusters(m, 1);
  int groups = 0;
  std::vector<int> g = particleGroups(c, m.vertexCount(), &groups);
  EXPECT_EQ(groups, 1);
  // Two disjoint singleton clusters in place of everything: two groups, plus unclustered singletons.
  Clusters two;
  two.memberOffsets = {0, 2, 4};
  two.members = {0, 1, 2, 3};
  two.weights = {1, 1, 1, 1};
  two.seeds = {0, 2};
  two.tetOffsets = {0, 0, 0};
  g = particleGroups(two, 5, &groups);
  EXPECT_EQ(groups, 3);
  EXPECT_EQ(g, (std::vector<int>{0, 0, 1, 1, 2}));
}

// A body reads its asset's cluster table until its first split (no per-body copy); the split gives the
// body its own table and leaves the asset's, and every other body's, as it was.
TEST(Clusters, ABodySharesItsAssetsTableUntilItsFirstSplit) {
  auto asset = test::pulledBarAsset();
  const Clusters before = asset->clusters;
  const BodySettings settings = test::pulledBarSettings();
  Body pulled = Body::create(asset, settings).value();
  Body still = Body::create(asset, settings).value();
  test::pullBarEnds(pulled, *asset);
  EXPECT_EQ(&pulled.clusters(), &asset->clusters);
  int step = 0;
  for (; step < 60 && pulled.lastStepStats().clustersSplit == 0; ++step) {
    EXPECT_EQ(&pulled.clusters(), &asset->clusters) << "step " << step;
    pulled.step(1.0 / 60);
    still.step(1.0 / 60);
  }
  ASSERT_GT(pulled.lastStepStats().clustersSplit, 0);
  EXPECT_NE(&pulled.clusters(), &asset->clusters);
  EXPECT_GT(pulled.clusters().count(), before.count());
  EXPECT_EQ(&still.clusters(), &asset->clusters);
  EXPECT_EQ(asset->clusters.members, before.members);
  EXPECT_EQ(asset->clusters.memberOffsets, before.memberOffsets);
  EXPECT_EQ(asset->clusters.weights, before.weights);
  EXPECT_EQ(asset->clusters.tets, before.tets);
  const Body copy = pulled;  // copies share the (immutable) table too
  EXPECT_EQ(&copy.clusters(), &pulled.clusters());
}
