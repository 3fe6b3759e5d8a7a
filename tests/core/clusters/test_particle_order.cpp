// Particle order at cook time: slabs renumber the same mesh and the same clusters, make each thread's
// share of the index range a compact piece of the body, and change the motion only by rounding.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "cleave/body.h"
#include "cleave/body_asset.h"
#include "cleave/mesh_generators.h"
#include "clusters/particle_order.h"

using namespace cleave;

namespace {

std::shared_ptr<const BodyAsset> cook(const TetMesh& mesh, int rings, ParticleOrder order) {
  return cookBody(mesh, CookSettings{.density = 1000, .rings = rings, .particleOrder = order}).value();
}

// Each cluster as the sorted set of its particles' input vertex numbers.
std::set<std::vector<int>> clusterSetsInInputNumbers(const BodyAsset& a) {
  std::set<std::vector<int>> sets;
  const Clusters& c = a.clusters;
  for (int k = 0; k < c.count(); ++k) {
    std::vector<int> s;
    for (int e = c.memberOffsets[k]; e < c.memberOffsets[k + 1]; ++e) s.push_back(a.sourceVertex[c.members[e]]);
    std::sort(s.begin(), s.end());
    sets.insert(s);
  }
  return sets;
}

// Fraction of memberships whose particle and cluster lie in different halves of their index ranges
// (the two threads' shares of a parallel loop).
double crossHalfFraction(const BodyAsset& a) {
  const Clusters& c = a.clusters;
  const int n = a.mesh.vertexCount(), nc = c.count();
  long cross = 0;
  for (int k = 0; k < nc; ++k)
    for (int e = c.memberOffsets[k]; e < c.memberOffsets[k + 1]; ++e) cross += (k < nc / 2) != (c.members[e] < n / 2);
  return static_cast<double>(cross) / static_cast<double>(c.members.size());
}

}  // namespace

TEST(ParticleOrder, AsGivenKeepsTheMeshAndNamesEachParticleByItsVertex) {
  const TetMesh mesh = makePaperDumbbell().value();
  const auto a = cook(mesh, 1, ParticleOrder::AsGiven);
  ASSERT_EQ(a->mesh.rest, mesh.rest);
  EXPECT_EQ(a->mesh.tets, mesh.tets);
  for (int i = 0; i < mesh.vertexCount(); ++i) ASSERT_EQ(a->sourceVertex[i], i);
}

TEST(ParticleOrder, SlabsRenumberTheSameMeshWithTheSameMasses) {
  const TetMesh mesh = makePaperDumbbell().value();
  const auto given = cook(mesh, 1, ParticleOrder::AsGiven);
  const auto slabs = cook(mesh, 1, ParticleOrder::Slabs);
  const int n = mesh.vertexCount();
  ASSERT_EQ(slabs->mesh.vertexCount(), n);
  ASSERT_EQ(slabs->mesh.tetCount(), mesh.tetCount());
  std::vector<int> seen(n, 0);
  for (int i = 0; i < n; ++i) {
    const int v = slabs->sourceVertex[i];
    ASSERT_TRUE(v >= 0 && v < n);
    ++seen[v];
    ASSERT_EQ(slabs->mesh.rest[i], mesh.rest[v]);  // the same point, exactly
    // The same lumped mass up to the order its tets are summed in.
    EXPECT_NEAR(slabs->mass[i], given->mass[v], 1e-14 * given->mass[v]);
  }
  EXPECT_EQ(*std::min_element(seen.begin(), seen.end()), 1);  // a permutation
  EXPECT_EQ(*std::max_element(seen.begin(), seen.end()), 1);
  EXPECT_NEAR(slabs->totalMass, given->totalMass, 1e-12 * given->totalMass);
  // The same tets, each with its corners in the same order (so the same orientation), and the same
  // boundary.
  std::set<Tet> input(mesh.tets.begin(), mesh.tets.end()), back;
  for (Tet t : slabs->mesh.tets) {
    for (int& v : t) v = slabs->sourceVertex[v];
    back.insert(t);
  }
  EXPECT_EQ(back, input);
  std::set<std::array<int, 3>> boundary, boundaryBack;
  auto canonical = [](Tri f) {  // rotated so the lowest corner leads; orientation kept
    std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());
    return f;
  };
  for (const Tri& f : mesh.boundaryFaces) boundary.insert(canonical(f));
  for (Tri f : slabs->mesh.boundaryFaces) {
    for (int& v : f) v = slabs->sourceVertex[v];
    boundaryBack.insert(canonical(f));
  }
  EXPECT_EQ(boundaryBack, boundary);
  EXPECT_NEAR(totalRestVolume(slabs->mesh), totalRestVolume(mesh), 1e-12 * totalRestVolume(mesh));
}

TEST(ParticleOrder, SlabsKeepTheClustersAsParticleSets) {
  const TetMesh mesh = makePaperDumbbell().value();
  for (int rings : {1, 2, 3}) {
    const auto given = cook(mesh, rings, ParticleOrder::AsGiven);
    const auto slabs = cook(mesh, rings, ParticleOrder::Slabs);
    EXPECT_EQ(slabs->clusters.count(), given->clusters.count()) << rings << " rings";
    EXPECT_EQ(clusterSetsInInputNumbers(*slabs), clusterSetsInInputNumbers(*given)) << rings << " rings";
    // Seeds ascend, every tet has an owner, and every particle is held with weights summing to 1.
    const Clusters& c = slabs->clusters;
    EXPECT_TRUE(std::is_sorted(c.seeds.begin(), c.seeds.end()));
    std::vector<int> owners(mesh.tetCount(), 0);
    for (int t : c.tets) ++owners[t];
    EXPECT_GT(*std::min_element(owners.begin(), owners.end()), 0) << rings << " rings";
    std::vector<double> weightSum(mesh.vertexCount(), 0);
    for (size_t e = 0; e < c.members.size(); ++e) weightSum[c.members[e]] += c.weights[e];
    for (double w : weightSum) ASSERT_NEAR(w, 1.0, 1e-12);
  }
}

TEST(ParticleOrder, SlabsRunAcrossTheLongestAxisSoIndexHalvesAreCompact) {
  const TetMesh mesh = makePaperDumbbell().value();  // its axis (the longest extent) is y
  const auto slabs = cook(mesh, 1, ParticleOrder::Slabs);
  double edge = 0;
  for (const Edge& e : mesh.edges) edge += (mesh.rest[e[0]] - mesh.rest[e[1]]).norm();
  edge /= static_cast<double>(mesh.edges.size());
  // y never goes back by more than one slab (one mean edge) along the index range.
  double highest = -1e300;
  for (const Vec3& p : slabs->mesh.rest) {
    EXPECT_GT(p.y(), highest - edge - 1e-12);
    highest = std::max(highest, p.y());
  }
  // So the two halves of the index range share only the memberships around one cross-section of the
  // bar (the given lattice order runs along z, and its halves meet over the whole length).
  const double slabCross = crossHalfFraction(*slabs);
  const double givenCross = crossHalfFraction(*cook(mesh, 1, ParticleOrder::AsGiven));
  std::printf("[ order    ] memberships across the index halves: slabs %.2f %%, as given %.2f %%\n", 100 * slabCross,
              100 * givenCross);
  EXPECT_LT(slabCross, 0.01);
  EXPECT_LT(slabCross, givenCross);
}

// The numbering is not physics: with the same clusters, a body cooked in slabs moves as the body
// cooked as given, up to the rounding of sums taken in another order.
TEST(ParticleOrder, ABodyInSlabsMovesAsTheBodyAsGiven) {
  const TetMesh mesh = makePaperDumbbell().value();
  for (int rings : {1, 2}) {
    const auto given = cook(mesh, rings, ParticleOrder::AsGiven);
    const auto slabs = cook(mesh, rings, ParticleOrder::Slabs);
    BodySettings settings;
    settings.iterations = 10;
    settings.rotationMethod = RotationMethod::WarmQuaternion;
    Body a = Body::create(given, settings).value();
    Body b = Body::create(slabs, settings).value();
    for (int i = 0; i < a.particleCount(); ++i)
      if (given->mesh.rest[i].y() > 0.27) a.pin(i);
    for (int i = 0; i < b.particleCount(); ++i)
      if (slabs->mesh.rest[i].y() > 0.27) b.pin(i);
    for (int k = 0; k < 60; ++k) {
      a.step(1.0 / 60);
      b.step(1.0 / 60);
    }
    double worst = 0, sag = 0;
    for (int i = 0; i < b.particleCount(); ++i) {
      const int v = slabs->sourceVertex[i];
      worst = std::max(worst, (b.positions()[i] - a.positions()[v]).norm());
      sag = std::max(sag, (a.positions()[v] - given->mesh.rest[v]).norm());
    }
    std::printf("[ order    ] %d rings: sagged up to %.3g m; slabs against as given: %.3g m apart at most\n", rings, sag, worst);
    EXPECT_GT(sag, 1e-3) << rings << " rings";  // it did move (hanging under gravity)
    EXPECT_LT(worst, 1e-9) << rings << " rings";
    EXPECT_LT(worst, 2e-14) << rings << " rings";  // the figure docs/testing.md and core-api.md state (1.4e-14 m measured)
  }
}

TEST(ParticleOrder, BadOrdersAreErrorsThatNameThem) {
  const TetMesh mesh = makePaperDumbbell().value();
  const auto bad = cookBody(mesh, CookSettings{.particleOrder = static_cast<ParticleOrder>(7)});
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("particleOrder"), std::string::npos) << bad.error();
  std::vector<int> order(mesh.vertexCount());
  for (int i = 0; i < mesh.vertexCount(); ++i) order[i] = i;
  order[5] = 4;  // 4 twice, 5 never
  const auto notPermutation = renumberVertices(mesh, order);
  ASSERT_FALSE(notPermutation);
  EXPECT_NE(notPermutation.error().find("permutation"), std::string::npos) << notPermutation.error();
  order.pop_back();
  EXPECT_FALSE(renumberVertices(mesh, order));
}
