// Fracture geometry under many cracks: volume is conserved, every fragment surface is closed and
// 2-manifold, every fracture vertex has a parent, nothing is NaN.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>

#include "body/body_internals.h"
#include "bunny_mesh.h"
#include "cleave/body.h"
#include "cleave/body_asset.h"
#include "cleave/clusters.h"
#include "cleave/mesh_generators.h"
#include "cleave/mesh_io.h"
#include "cleave/surface_mesh.h"
#include "cleave/tet_mesh.h"
#include "cleave/tetrahedralize.h"
#include "fracture/fracture_geometry.h"
#include "fracture/fracture_step.h"
#include "topology_reference.h"

using namespace cleave;

namespace {

// Memberships where every particle is its own cluster (every crack face opens), or all share one.
ParticleMemberships memberships(int n, bool shared) {
  ParticleMemberships m;
  m.offsets.resize(n + 1);
  m.membership.resize(n);
  m.cluster.resize(n);
  for (int i = 0; i <= n; ++i) m.offsets[i] = i;
  for (int i = 0; i < n; ++i) {
    m.membership[i] = i;
    m.cluster[i] = shared ? 0 : i;
  }
  return m;
}

void expectSound(const FractureGeometry& g, const TetMesh& mesh, double volume0, const char* when) {
  double volume = 0;
  for (int p = 0; p < static_cast<int>(g.pieces.size()); ++p) {
    const double v = g.pieceRestVolume(p);
    ASSERT_TRUE(std::isfinite(v));
    EXPECT_GT(v, 0) << when;
    volume += v;
  }
  EXPECT_NEAR(volume, volume0, 1e-10 * volume0) << when;
  std::vector<std::vector<Tri>> perFragment(g.fragmentCount);
  for (size_t t = 0; t < g.surfaceTriangles.size(); ++t) perFragment[g.surfaceFragment[t]].push_back(g.surfaceTriangles[t]);
  for (int f = 0; f < g.fragmentCount; ++f) EXPECT_TRUE(isClosedManifold(perFragment[f])) << when << " fragment " << f;
  // A piece holding particles follows one of them, so no later crack can leave it with another group.
  for (int p = 0; p < static_cast<int>(g.pieces.size()); ++p) {
    bool holds = false, anchoredToOwn = false;
    for (int n : g.pieces[p])
      if (n < g.particleCount) holds = true, anchoredToOwn |= n == g.anchor[p];
    EXPECT_TRUE(!holds || anchoredToOwn) << when << " piece " << p << " follows particle " << g.anchor[p];
  }
  for (size_t v = 0; v < g.vertexNode.size(); ++v) {
    ASSERT_GE(g.vertexParent[v], 0) << "orphaned fracture vertex " << v;
    ASSERT_LT(g.vertexParent[v], mesh.vertexCount());
    ASSERT_TRUE(isFinite(g.vertexOffset[v]));
  }
}

// Rebuilds g's topology and checks the fragment-id law against the ids the pieces had before (cutByPlane
// gives a new piece its parent's id): ids are 0 .. count − 1, each used; unless two earlier fragments
// merged, each earlier fragment's id stays on the fragment holding its lowest piece (so a fragment a
// crack did not touch keeps its id). Returns whether the second part applied (no merge).
bool rebuildKeepingFragmentIds(FractureGeometry& g, const ParticleMemberships& m, const std::vector<Vec3>& rest,
                               const std::vector<int>* groups, int crack) {
  std::vector<int> before = g.pieceFragment;
  const int beforeCount = g.fragmentCount;
  g.rebuildTopology(m, rest, groups);
  const int np = static_cast<int>(g.pieces.size());
  before.resize(np, -1);
  std::vector<int> used(g.fragmentCount, 0);
  for (int f : g.pieceFragment) {
    EXPECT_TRUE(f >= 0 && f < g.fragmentCount) << "after crack " << crack;
    if (f >= 0 && f < g.fragmentCount) used[f] = 1;
  }
  EXPECT_EQ(std::count(used.begin(), used.end(), 1), g.fragmentCount) << "unused fragment ids after crack " << crack;
  std::vector<int> earlierOf(g.fragmentCount, -1);  // the earlier id of each fragment's pieces, −2 if mixed
  for (int p = 0; p < np; ++p) {
    if (before[p] < 0 || before[p] >= beforeCount) continue;
    int& e = earlierOf[g.pieceFragment[p]];
    if (e == -1) e = before[p];
    else if (e != before[p]) e = -2;
  }
  if (std::count(earlierOf.begin(), earlierOf.end(), -2) > 0) return false;
  std::vector<int> lowest(beforeCount, -1);
  for (int p = np - 1; p >= 0; --p)
    if (before[p] >= 0 && before[p] < beforeCount) lowest[before[p]] = p;
  for (int k = 0; k < beforeCount; ++k)
    if (lowest[k] >= 0) {
      EXPECT_EQ(g.pieceFragment[lowest[k]], k) << "fragment " << k << " renumbered after crack " << crack;
    }
  return true;
}

}  // namespace

TEST(FractureGeometry, TwoHundredRandomCracksConserveVolumeAndKeepSurfacesClosed) {
  const TetMesh mesh = makeBox(Vec3(1, 1, 1), Eigen::Vector3i(5, 5, 5)).value();
  const double volume0 = totalRestVolume(mesh);
  FractureGeometry g;
  g.initialise(mesh.rest, mesh.tets, mesh.boundaryFaces);
  std::vector<int> all(mesh.vertexCount());
  for (int i = 0; i < mesh.vertexCount(); ++i) all[i] = i;
  const ParticleMemberships apart = memberships(mesh.vertexCount(), false);
  const ParticleMemberships together = memberships(mesh.vertexCount(), true);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.45, 0.45), n(-1, 1);
  int divided = 0;
  int idChecks = 0;  // rebuilds without merges, where earlier fragments must keep their ids
  for (int crack = 1; crack <= 200; ++crack) {
    const Vec3 point(u(rng), u(rng), u(rng));
    Vec3 normal(n(rng), n(rng), n(rng));
    if (normal.norm() < 1e-3) normal = Vec3(1, 0, 0);
    normal.normalize();
    std::vector<int> seeds;  // a local patch: the tets near the point
    for (int t = 0; t < mesh.tetCount(); ++t) {
      Vec3 c = Vec3::Zero();
      for (int k : mesh.tets[t]) c += mesh.rest[k] / 4;
      if ((c - point).norm() < 0.12) seeds.push_back(t);
    }
    divided += g.cutByPlane(point, normal, seeds, all, mesh.rest, 1e-9);
    // Surfaces after every fourth crack, as in fracture steps: the cached state is re-derived only
    // around the pieces these cracks divided and the faces whose classification changed, and equals
    // the reference.
    if (crack % 4 == 0) {
      std::vector<int> byPlane(mesh.vertexCount());
      for (int i = 0; i < mesh.vertexCount(); ++i) byPlane[i] = (mesh.rest[i] - point).dot(normal) > 0 ? 1 : 0;
      const ParticleMemberships& stepMemberships = crack % 12 == 0 ? together : apart;
      const std::vector<int>* stepGroups = crack % 8 == 0 ? &byPlane : nullptr;
      FractureGeometry reference;
      if (crack % 20 == 0) {
        reference = g;
        rebuildTopologyFromScratch(reference, stepMemberships, mesh.rest, stepGroups);
      }
      idChecks += rebuildKeepingFragmentIds(g, stepMemberships, mesh.rest, stepGroups, crack);
      if (crack % 20 == 0) {
        ASSERT_EQ(g.surfaceTriangles, reference.surfaceTriangles) << "after crack " << crack;
        ASSERT_EQ(g.surfaceFragment, reference.surfaceFragment) << "after crack " << crack;
        ASSERT_EQ(g.pieceFragment, reference.pieceFragment) << "after crack " << crack;
        ASSERT_EQ(g.cornerVertex, reference.cornerVertex) << "after crack " << crack;
        ASSERT_EQ(g.vertexParent, reference.vertexParent) << "after crack " << crack;
        ASSERT_EQ(g.anchor, reference.anchor) << "after crack " << crack;
      }
    }
    if (crack % 40 == 0) {
      // The face adjacency kept up to date crack by crack equals one derived from scratch, and so do
      // the surfaces built on it, bit for bit.
      FractureGeometry scratch = g;
      scratch.rebuildAdjacency(mesh.tetCount());
      ASSERT_EQ(g.faceNeighbour, scratch.faceNeighbour) << "after crack " << crack;
      ASSERT_EQ(g.nodePieces, scratch.nodePieces);
      std::vector<int> side(mesh.vertexCount());
      for (int i = 0; i < mesh.vertexCount(); ++i) side[i] = (mesh.rest[i] - point).dot(normal) > 0 ? 1 : 0;
      // rebuildTopology (cached state and pinch rounds re-derived only around what changed) gives what
      // the reference (everything re-derived over the whole body) gives, from the cached state of the
      // last crack and from none (adjacency rebuilt), for fragments following particle groups, for
      // every crack face open and for every crack face shared.
      struct Case {
        const ParticleMemberships* m;
        const std::vector<int>* groups;
      };
      for (const Case& c : {Case{&apart, &side}, Case{&apart, nullptr}, Case{&together, &side}}) {
        FractureGeometry incremental = g;
        FractureGeometry reference = scratch;
        incremental.rebuildTopology(*c.m, mesh.rest, c.groups);
        rebuildTopologyFromScratch(reference, *c.m, mesh.rest, c.groups);
        FractureGeometry cold = scratch;  // no cached state
        cold.rebuildTopology(*c.m, mesh.rest, c.groups);
        EXPECT_EQ(cold.surfaceTriangles, reference.surfaceTriangles) << "after crack " << crack;
        EXPECT_EQ(cold.cornerVertex, reference.cornerVertex);
        EXPECT_EQ(cold.pieceFragment, reference.pieceFragment);
        EXPECT_EQ(incremental.surfaceTriangles, reference.surfaceTriangles) << "after crack " << crack;
        EXPECT_EQ(incremental.surfaceKind, reference.surfaceKind);
        EXPECT_EQ(incremental.surfaceFragment, reference.surfaceFragment);
        EXPECT_EQ(incremental.pieceFragment, reference.pieceFragment);
        EXPECT_EQ(incremental.fragmentCount, reference.fragmentCount);
        EXPECT_EQ(incremental.cornerVertex, reference.cornerVertex);
        EXPECT_EQ(incremental.vertexNode, reference.vertexNode);
        EXPECT_EQ(incremental.vertexParent, reference.vertexParent);
        EXPECT_EQ(incremental.anchor, reference.anchor);
        ASSERT_EQ(incremental.vertexOffset.size(), reference.vertexOffset.size());
        for (size_t v = 0; v < incremental.vertexOffset.size(); ++v)
          ASSERT_EQ(incremental.vertexOffset[v], reference.vertexOffset[v]);
      }
      idChecks += rebuildKeepingFragmentIds(g, together, mesh.rest, nullptr, crack);
      EXPECT_EQ(g.fragmentCount, 1);
      expectSound(g, mesh, volume0, "glued");
      idChecks += rebuildKeepingFragmentIds(g, apart, mesh.rest, nullptr, crack);
      expectSound(g, mesh, volume0, "open");
      EXPECT_TRUE(std::count(g.surfaceKind.begin(), g.surfaceKind.end(), SurfaceFaceKind::Fracture) > 0);
    }
  }
  EXPECT_GT(divided, 200);  // later cracks re-cut pieces of earlier ones
  EXPECT_GT(idChecks, 25);  // 35 of the 150 rebuilds (the others merge fragments)
  std::printf("[ pieces   ] %zu pieces, %d nodes, %d fragments after 200 cracks (%d divisions); fragment ids kept in %d "
              "rebuilds without merges\n", g.pieces.size(), g.nodeCount(), g.fragmentCount, divided, idChecks);
}

TEST(FractureGeometry, UncutBodySurfaceIsTheMeshBoundary) {
  const TetMesh mesh = makeBox(Vec3(1, 2, 1), Eigen::Vector3i(2, 3, 2)).value();
  FractureGeometry g;
  g.initialise(mesh.rest, mesh.tets, mesh.boundaryFaces);
  g.rebuildTopology(memberships(mesh.vertexCount(), false), mesh.rest);
  EXPECT_EQ(g.fragmentCount, 1);
  EXPECT_EQ(g.surfaceTriangles.size(), mesh.boundaryFaces.size());
  EXPECT_EQ(g.vertexNode.size(), static_cast<size_t>(mesh.vertexCount()));
  for (auto k : g.surfaceKind) EXPECT_EQ(k, SurfaceFaceKind::Exterior);
}

// Fragment ids are stable: when a crack splits one fragment, the others keep their ids and the new part
// takes the next id — even where numbering by lowest piece would give the new part a lower id than an
// untouched fragment (checked below, so the test can tell the two rules apart).
TEST(FractureGeometry, FragmentIdsStayWithTheFragmentsACrackDoesNotTouch) {
  const TetMesh mesh = makeBox(Vec3(1, 1, 1), Eigen::Vector3i(4, 4, 4)).value();
  const int n = mesh.vertexCount();
  FractureGeometry g;
  g.initialise(mesh.rest, mesh.tets, mesh.boundaryFaces);
  std::vector<int> all(n), tets(mesh.tetCount());
  for (int i = 0; i < n; ++i) all[i] = i;
  for (int t = 0; t < mesh.tetCount(); ++t) tets[t] = t;
  const ParticleMemberships apart = memberships(n, false);
  g.rebuildTopology(apart, mesh.rest);
  ASSERT_EQ(g.fragmentCount, 1);
  // A crack through the box at z = 0.125, the two sides in two particle groups (planes off the lattice
  // nodes, so every piece's particle corners lie on one side): two fragments. Through the cells' middle:
  // at other heights the second cut leaves pieces without particle corners whose anchor is across the
  // first crack (with either split of makeBox's cubes), which this test of the ids does not look at.
  g.cutByPlane(Vec3(0, 0, 0.125), Vec3(0, 0, 1), tets, all, mesh.rest, 1e-9);
  std::vector<int> groups(n);
  for (int i = 0; i < n; ++i) groups[i] = mesh.rest[i].z() > 0.125 ? 1 : 0;
  g.rebuildTopology(apart, mesh.rest, &groups);
  ASSERT_EQ(g.fragmentCount, 2);
  // A second crack, at x = 0.1, through the side holding piece 0 only: its particles with x > 0.1
  // become a third group.
  const int splitGroup = groups[g.anchor[0]];
  const int split = g.pieceFragment[0];
  const int untouched = 1 - split;
  g.cutByPlane(Vec3(0.1, 0, 0), Vec3(1, 0, 0), tets, all, mesh.rest, 1e-9);
  const std::vector<int> before = g.pieceFragment;  // new pieces carry their parent's id
  ASSERT_EQ(before.size(), g.pieces.size());
  for (int i = 0; i < n; ++i)
    if (groups[i] == splitGroup && mesh.rest[i].x() > 0.1) groups[i] = 2;
  g.rebuildTopology(apart, mesh.rest, &groups);
  ASSERT_EQ(g.fragmentCount, 3);
  int lowestUntouched = -1, lowestNewPart = -1;
  for (int p = 0; p < static_cast<int>(g.pieces.size()); ++p) {
    if (before[p] == untouched) {
      EXPECT_EQ(g.pieceFragment[p], untouched) << "piece " << p << " of the untouched fragment was renumbered";
      if (lowestUntouched < 0) lowestUntouched = p;
    } else if (g.pieceFragment[p] != split) {
      EXPECT_EQ(g.pieceFragment[p], 2) << "piece " << p;
      if (lowestNewPart < 0) lowestNewPart = p;
    }
  }
  EXPECT_EQ(g.pieceFragment[0], split);
  // The case that tells stable ids from numbering by lowest piece.
  EXPECT_LT(lowestNewPart, lowestUntouched);
  expectSound(g, mesh, 1.0, "three groups");
  // One group again (the cracks stay slits): one fragment, id 0.
  g.rebuildTopology(apart, mesh.rest);
  EXPECT_EQ(g.fragmentCount, 1);
  for (int f : g.pieceFragment) ASSERT_EQ(f, 0);
}

TEST(FractureGeometry, AThroughCutMakesTwoFragmentsWithFractureFaces) {
  const TetMesh mesh = makeBox(Vec3(1, 1, 1), Eigen::Vector3i(4, 4, 4)).value();
  FractureGeometry g;
  g.initialise(mesh.rest, mesh.tets, mesh.boundaryFaces);
  std::vector<int> all(mesh.vertexCount()), tets(mesh.tetCount());
  for (int i = 0; i < mesh.vertexCount(); ++i) all[i] = i;
  for (int t = 0; t < mesh.tetCount(); ++t) tets[t] = t;
  const Vec3 point(0.03, 0, 0), normal = Vec3(1, 0.2, 0.1).normalized();
  g.cutByPlane(point, normal, tets, all, mesh.rest, 1e-9);
  // Within one group a crack is only a slit: still one fragment.
  g.rebuildTopology(memberships(mesh.vertexCount(), false), mesh.rest);
  EXPECT_EQ(g.fragmentCount, 1);
  expectSound(g, mesh, 1.0, "slit");
  // The particles on the two sides in two groups (as cluster splitting leaves them): two fragments.
  std::vector<int> side(mesh.vertexCount());
  for (int i = 0; i < mesh.vertexCount(); ++i) side[i] = (mesh.rest[i] - point).dot(normal) > 0 ? 1 : 0;
  g.rebuildTopology(memberships(mesh.vertexCount(), false), mesh.rest, &side);
  EXPECT_EQ(g.fragmentCount, 2);
  double fractureArea[2] = {0, 0};
  for (size_t t = 0; t < g.surfaceTriangles.size(); ++t)
    if (g.surfaceKind[t] == SurfaceFaceKind::Fracture) {
      const Tri& tr = g.surfaceTriangles[t];
      const Vec3 a = g.nodeRest[g.vertexNode[tr[0]]], b = g.nodeRest[g.vertexNode[tr[1]]], c = g.nodeRest[g.vertexNode[tr[2]]];
      fractureArea[g.surfaceFragment[t]] += 0.5 * (b - a).cross(c - a).norm();
    }
  // Both sides show the whole cross-section of the box (≥ 1 m², tilted plane).
  EXPECT_GT(fractureArea[0], 1.0);
  EXPECT_NEAR(fractureArea[0], fractureArea[1], 1e-9);
  expectSound(g, mesh, 1.0, "through cut");
}

// §5.1 snaps a crack to pass exactly through an existing fracture-surface vertex. Such a vertex is
// reused (it lies on the new plane), never cut around: otherwise every snapped crack adds nodes a
// snap distance away from it and slivers of zero volume whose orientation is rounding noise, and
// the fragment surfaces (particles grouped by side of every plane) stop being 2-manifold.
TEST(FractureGeometry, CracksSnappedThroughFractureVerticesReuseThem) {
  const TetMesh mesh = makeBox(Vec3(1, 1, 1), Eigen::Vector3i(4, 4, 4)).value();
  const double volume0 = totalRestVolume(mesh);
  FractureGeometry g;
  g.initialise(mesh.rest, mesh.tets, mesh.boundaryFaces);
  std::vector<int> all(mesh.vertexCount()), tets(mesh.tetCount());
  for (int i = 0; i < mesh.vertexCount(); ++i) all[i] = i;
  for (int t = 0; t < mesh.tetCount(); ++t) tets[t] = t;
  const double snap = 1e-7 * 0.25;  // as the body uses: 1e-7 × mean edge length
  std::vector<int> side(mesh.vertexCount(), 0);  // particle group: side pattern against every plane
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> n(-1, 1);
  Vec3 point(0.01, 0.02, -0.03);
  // The same cracks on a copy whose surface is rebuilt after each: cracks through reused nodes retag
  // faces of pieces they do not divide, and the cached pass must see those too (against a cold one).
  FractureGeometry warm = g;
  const ParticleMemberships open = memberships(mesh.vertexCount(), false);
  for (int crack = 0; crack < 12; ++crack) {
    Vec3 normal(n(rng), n(rng), n(rng));
    normal.normalize();
    g.cutByPlane(point, normal, tets, all, mesh.rest, snap, kFractureNodeReuse * 0.25);
    warm.cutByPlane(point, normal, tets, all, mesh.rest, snap, kFractureNodeReuse * 0.25);
    for (int i = 0; i < mesh.vertexCount(); ++i) side[i] = 2 * side[i] + ((mesh.rest[i] - point).dot(normal) > -snap ? 1 : 0);
    FractureGeometry cold = warm;  // a copy does not take the topology cache
    ASSERT_FALSE(cold.topologyCache.valid) << "crack " << crack;
    ASSERT_TRUE(cold.topologyCache.closed.empty()) << "crack " << crack;
    warm.rebuildTopology(open, mesh.rest);
    cold.rebuildTopology(open, mesh.rest);
    ASSERT_EQ(warm.surfaceTriangles, cold.surfaceTriangles) << "crack " << crack;
    ASSERT_EQ(warm.surfaceKind, cold.surfaceKind) << "crack " << crack;
    ASSERT_EQ(warm.pieceFragment, cold.pieceFragment) << "crack " << crack;
    ASSERT_EQ(warm.anchor, cold.anchor) << "crack " << crack;
    // The next crack passes through the fracture vertex nearest a random point, as §5.1 snaps it.
    const Vec3 target(0.4 * n(rng), 0.4 * n(rng), 0.4 * n(rng));
    int next = -1;
    for (int p = 0; p < static_cast<int>(g.pieces.size()); ++p)
      for (int f = 0; f < 4; ++f)
        if (g.faceTag[p][f] == kFaceFracture)
          for (int c : kTetFace[f])
            if (next < 0 || (g.nodeRest[g.pieces[p][c]] - target).norm() < (g.nodeRest[next] - target).norm()) next = g.pieces[p][c];
    ASSERT_GE(next, g.particleCount);
    point = g.nodeRest[next];
  }
  for (int a = g.particleCount; a < g.nodeCount(); ++a)
    for (int b = a + 1; b < g.nodeCount(); ++b)
      ASSERT_GT((g.nodeRest[a] - g.nodeRest[b]).norm(), 10 * snap) << "near-coincident nodes " << a << ", " << b;
  g.rebuildTopology(memberships(mesh.vertexCount(), false), mesh.rest, &side);
  EXPECT_GT(g.fragmentCount, 12);
  expectSound(g, mesh, volume0, "snapped cracks, grouped by side");
}

// docs/limits.md L1 (fixed): an uncut tet follows one particle, its first corner at initialise, so a
// particle group holding no first corner owned no piece and had no surface (10 groups, 5 fragments
// after 25 breaks at dt = 1e-5 with surfaces off). Here every particle that is no tet's first corner
// is a group of its own: each must own pieces, every piece follows one of its own particle corners,
// a piece holding corners of several groups follows the group with most of them unless it is the
// only piece its group owns, and the incremental pass equals the reference bit for bit.
TEST(FractureGeometry, EveryParticleGroupOwnsPieces) {
  const TetMesh mesh = makeBox(Vec3(1, 0.5, 0.5), Eigen::Vector3i(4, 2, 2)).value();
  const int n = mesh.vertexCount();
  std::vector<std::uint8_t> first(n, 0);
  for (const Tet& t : mesh.tets) first[t[0]] = 1;
  std::vector<int> group(n, 0);
  int groups = 1;
  for (int i = 0; i < n; ++i)
    if (!first[i]) group[i] = groups++;
  ASSERT_GT(groups, 2) << "the box must have particles that are no tet's first corner";
  FractureGeometry g;
  g.initialise(mesh.rest, mesh.tets, mesh.boundaryFaces);
  FractureGeometry reference = g;
  const ParticleMemberships m = memberships(n, false);
  g.rebuildTopology(m, mesh.rest, &group);
  rebuildTopologyFromScratch(reference, m, mesh.rest, &group);
  EXPECT_EQ(g.anchor, reference.anchor);
  EXPECT_EQ(g.surfaceTriangles, reference.surfaceTriangles);
  EXPECT_EQ(g.pieceFragment, reference.pieceFragment);
  EXPECT_EQ(g.vertexParent, reference.vertexParent);
  expectSound(g, mesh, totalRestVolume(mesh), "groups without first corners");
  std::vector<int> owned(groups, 0), fragmentGroup(g.fragmentCount, -1);
  for (int p = 0; p < static_cast<int>(g.pieces.size()); ++p) {
    const int a = group[g.anchor[p]];
    ++owned[a];
    if (fragmentGroup[g.pieceFragment[p]] < 0) fragmentGroup[g.pieceFragment[p]] = a;
    EXPECT_EQ(fragmentGroup[g.pieceFragment[p]], a) << "fragment " << g.pieceFragment[p] << " spans two groups";
  }
  for (int k = 0; k < groups; ++k) EXPECT_GT(owned[k], 0) << "particle group " << k << " owns no piece";
  for (int p = 0; p < static_cast<int>(g.pieces.size()); ++p) {
    const int a = group[g.anchor[p]];
    if (owned[a] < 2) continue;  // a group's only piece may be one it holds fewer corners of
    auto corners = [&](int k) { return static_cast<int>(std::count_if(g.pieces[p].begin(), g.pieces[p].end(), [&](int c) { return group[c] == k; })); };
    for (int c : g.pieces[p]) EXPECT_GE(corners(a), corners(group[c])) << "piece " << p;
  }
  // Each group's surface is its pieces' faces toward other groups: every group has surface triangles.
  std::vector<int> trianglesOf(groups, 0);
  for (size_t t = 0; t < g.surfaceTriangles.size(); ++t) ++trianglesOf[fragmentGroup[g.surfaceFragment[t]]];
  for (int k = 0; k < groups; ++k) EXPECT_GT(trianglesOf[k], 0) << "particle group " << k << " has no surface";
}

namespace {

// The bunny, 0.5 m tall, about 600 vertices: an irregular mesh beside the generated ones.
Result<TetMesh> smallBunny() { return tetrahedralisedBunny(0.5, 600); }

}  // namespace

// Through a real breaking run (bodies pulled apart, clusters splitting), the topology pass that reuses
// what the last call cached gives, step by step, what a pass deriving everything afresh gives (the copy
// made before the step, its cache dropped), bit for bit: on three meshes at one and two rings. The first
// cracking step builds the pieces with no cache on both sides; the later ones compare.
TEST(FractureGeometry, CachedTopologyEqualsAFreshOneThroughBreakingPulls) {
  struct Case {
    const char* name;
    TetMesh mesh;
    int rings;
    int steps = 60;
  };
  const std::vector<Case> cases = {
      {"box 1 ring", makeBox(Vec3(2, 1, 1), Eigen::Vector3i(8, 4, 4)).value(), 1},
      {"box 2 rings", makeBox(Vec3(2, 1, 1), Eigen::Vector3i(12, 6, 6)).value(), 2},
      {"capsule 1 ring", makeCapsule(0.3, 1.4, 0.15).value(), 1},
      {"capsule 2 rings", makeCapsule(0.3, 1.4, 0.15).value(), 2},
      // The 1-ring bunny shreds (200k pieces by step 60): its first 15 steps suffice.
      {"bunny 1 ring", smallBunny().value(), 1, 15},
      {"bunny 2 rings", smallBunny().value(), 2, 30},
  };
  for (const Case& c : cases) {
    auto asset = cookBody(c.mesh, CookSettings{.rings = c.rings}).value();
    BodySettings settings;
    settings.fracture.enabled = true;
    settings.fracture.toughness = 0.05;
    settings.fracture.deformationLimit = 0.2;
    settings.gravity.setZero();
    Body warm = Body::create(asset, settings).value();
    // The ends along the longest axis (the last 10 % of it) move apart at 1 m/s each.
    Vec3 lo = asset->mesh.rest[0], hi = lo;
    for (const Vec3& x : asset->mesh.rest) lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
    int axis = 0;
    (hi - lo).maxCoeff(&axis);
    const double span = hi[axis] - lo[axis];
    for (int i = 0; i < warm.particleCount(); ++i) {
      const double t = asset->mesh.rest[i][axis];
      Vec3 v = Vec3::Zero();
      v[axis] = 1;
      if (t > hi[axis] - 0.1 * span) warm.pin(i, v);
      else if (t < lo[axis] + 0.1 * span) warm.pin(i, -v);
    }
    int compared = 0;
    for (int k = 0; k < c.steps; ++k) {
      Body fresh = warm;  // a copy does not take the topology cache: it derives everything
      ASSERT_FALSE(BodyInternals::state(fresh).fracture.geometry.topologyCache.valid) << c.name << ", step " << k;
      warm.step(1.0 / 60);
      fresh.step(1.0 / 60);
      if (warm.lastStepStats().clustersSplit == 0) continue;
      ++compared;
      const FractureGeometry& a = BodyInternals::state(warm).fracture.geometry;
      const FractureGeometry& b = BodyInternals::state(fresh).fracture.geometry;
      ASSERT_EQ(a.surfaceTriangles, b.surfaceTriangles) << c.name << ", step " << k;
      ASSERT_EQ(a.surfaceKind, b.surfaceKind) << c.name << ", step " << k;
      ASSERT_EQ(a.surfaceFragment, b.surfaceFragment) << c.name << ", step " << k;
      ASSERT_EQ(a.pieceFragment, b.pieceFragment) << c.name << ", step " << k;
      ASSERT_EQ(a.fragmentCount, b.fragmentCount) << c.name << ", step " << k;
      ASSERT_EQ(a.cornerVertex, b.cornerVertex) << c.name << ", step " << k;
      ASSERT_EQ(a.vertexParent, b.vertexParent) << c.name << ", step " << k;
      ASSERT_EQ(a.anchor, b.anchor) << c.name << ", step " << k;
      ASSERT_EQ(warm.stateHash(), fresh.stateHash()) << c.name << ", step " << k;
    }
    EXPECT_GE(compared, 3) << c.name << ": too few cracking steps to compare";
    std::printf("[ compared ] %s: %d cracking steps, %zu pieces, %d fragments\n", c.name, compared,
                BodyInternals::state(warm).fracture.geometry.pieces.size(),
                BodyInternals::state(warm).fracture.geometry.fragmentCount);
  }
}
