// The bound on pieces per tet (FractureSettings::maxPiecesPerTet): where a mesh tet already holds that
// many pieces, a crack divides only pieces with particles on both sides of its plane and runs through the
// others' fracture nodes. Cracks crossing one region again and again then stop multiplying its pieces,
// while volume, closed fragment surfaces, anchors and the incremental topology (against the from-scratch
// reference) hold as without the bound; and breaking bodies keep separating with far fewer pieces.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>

#include "body/body_internals.h"
#include "bunny_mesh.h"
#include "cleave/body.h"
#include "cleave/body_asset.h"
#include "cleave/mesh_generators.h"
#include "cleave/mesh_io.h"
#include "cleave/surface_mesh.h"
#include "cleave/tet_mesh.h"
#include "cleave/tetrahedralize.h"
#include "dumbbell_pull_setup.h"
#include "fracture/fracture_geometry.h"
#include "tetgen_box.h"
#include "topology_reference.h"

using namespace cleave;

namespace {

constexpr int kBound = 12;  // the bound docs/performance.md measured (maxPiecesPerTet; off by default)

// Every particle its own cluster: every crack face opens.
ParticleMemberships apart(int n) {
  ParticleMemberships m;
  m.offsets.resize(n + 1);
  m.membership.resize(n);
  m.cluster.resize(n);
  for (int i = 0; i <= n; ++i) m.offsets[i] = i;
  for (int i = 0; i < n; ++i) m.membership[i] = m.cluster[i] = i;
  return m;
}

// The bunny, 0.5 m tall, about 600 vertices.
TetMesh smallBunny() { return tetrahedralisedBunny(0.5, 600).value(); }

struct Cracked {
  FractureGeometry g;
  int divided = 0, keptWhole = 0;
  size_t piecesAtHalf = 0;
  int mostPiecesInATet = 0;
  std::vector<int> sides;  // per particle: its pattern of sides of every plane, numbered (a particle group)
  std::vector<int> sidesAtHalf;  // the same for the first half of the planes
};

// Distinct values numbered in ascending order.
std::vector<int> numbered(const std::vector<std::uint64_t>& values) {
  std::vector<std::uint64_t> distinct = values;
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  std::vector<int> ids;
  for (std::uint64_t x : values) ids.push_back(static_cast<int>(std::lower_bound(distinct.begin(), distinct.end(), x) - distinct.begin()));
  return ids;
}

// `cracks` random planes through points near the mesh's centre (within 15 % of its size), each dividing
// the tets whose centroid lies within 30 % of the size of its point, with the body's snap and reuse
// distances; `bound` pieces per tet (0: none).
Cracked crack(const TetMesh& mesh, int cracks, int bound, unsigned seed) {
  Cracked r;
  r.g.initialise(mesh.rest, mesh.tets, mesh.boundaryFaces);
  Vec3 lo = mesh.rest[0], hi = lo;
  for (const Vec3& x : mesh.rest) lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
  const Vec3 centre = (lo + hi) / 2;
  const double size = (hi - lo).maxCoeff(), edge = meanEdgeLength(mesh);
  std::vector<int> all(mesh.vertexCount());
  for (int i = 0; i < mesh.vertexCount(); ++i) all[i] = i;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<std::uint64_t> pattern;
  const double snap = 1e-7 * edge;
  for (int c = 0; c < cracks; ++c) {
    const Vec3 point = centre + 0.15 * size * Vec3(u(rng), u(rng), u(rng));
    Vec3 normal(u(rng), u(rng), u(rng));
    if (normal.norm() < 1e-3) normal = Vec3(1, 0, 0);
    normal.normalize();
    std::vector<int> seeds;
    for (int t = 0; t < mesh.tetCount(); ++t) {
      Vec3 m = Vec3::Zero();
      for (int k : mesh.tets[t]) m += mesh.rest[k] / 4;
      if ((m - point).norm() < 0.3 * size) seeds.push_back(t);
    }
    std::vector<int> kept;
    r.divided += r.g.cutByPlane(point, normal, seeds, all, mesh.rest, snap, kFractureNodeReuse * edge, bound, &kept);
    r.keptWhole += static_cast<int>(kept.size());
    if (c + 1 == cracks / 2) r.piecesAtHalf = r.g.pieces.size();
    pattern.resize(mesh.vertexCount(), 0);
    for (int i = 0; i < mesh.vertexCount(); ++i) pattern[i] = 2 * pattern[i] + ((mesh.rest[i] - point).dot(normal) > -snap ? 1 : 0);
    if (c + 1 == cracks / 2) r.sidesAtHalf = numbered(pattern);
  }
  r.sides = numbered(pattern);
  for (const auto& p : r.g.originPieces) r.mostPiecesInATet = std::max(r.mostPiecesInATet, static_cast<int>(p.size()));
  return r;
}

}  // namespace

// The same 60 cracks through the middle of a box, a lattice sphere and a tetrahedralised bunny, with and
// without the bound: with it, the second 30 cracks add fewer pieces than the first 30 (the region
// saturates), the pieces are far fewer, and the geometry is sound: positive pieces summing to the mesh's
// volume, every piece holding particles anchored to one of them, closed 2-manifold fragments (particles
// grouped by their sides of every plane) and the incremental topology equal to the from-scratch one.
TEST(PieceBound, CracksThroughOneRegionStopMultiplyingItsPieces) {
  struct Case {
    const char* name;
    TetMesh mesh;
  };
  const std::vector<Case> cases = {
      {"box", makeBox(Vec3(1, 1, 1), Eigen::Vector3i(6, 6, 6)).value()},
      {"sphere", makeSphere(0.5, 0.15).value()},
      {"bunny", smallBunny()},
  };
  constexpr int kCracks = 60;
  for (const Case& c : cases) {
    const Cracked unbounded = crack(c.mesh, kCracks, 0, 7);
    Cracked bounded = crack(c.mesh, kCracks, kBound, 7);
    const FractureGeometry& g = bounded.g;
    std::printf("[ bound    ] %s (%d tets), %d cracks: %zu pieces (%zu after %d), at most %d in a tet, %d kept whole; "
                "unbounded %zu (%zu), at most %d in a tet\n",
                c.name, c.mesh.tetCount(), kCracks, g.pieces.size(), bounded.piecesAtHalf, kCracks / 2,
                bounded.mostPiecesInATet, bounded.keptWhole, unbounded.g.pieces.size(), unbounded.piecesAtHalf,
                unbounded.mostPiecesInATet);
    EXPECT_EQ(unbounded.keptWhole, 0) << c.name;
    EXPECT_GT(bounded.keptWhole, 0) << c.name;
    EXPECT_LT(g.pieces.size() - bounded.piecesAtHalf, bounded.piecesAtHalf) << c.name << ": the region did not saturate";
    EXPECT_LT(3 * g.pieces.size(), unbounded.g.pieces.size()) << c.name;
    EXPECT_LT(3 * bounded.mostPiecesInATet, unbounded.mostPiecesInATet) << c.name;

    const double volume0 = totalRestVolume(c.mesh);
    double volume = 0;
    for (int p = 0; p < static_cast<int>(g.pieces.size()); ++p) {
      const double v = g.pieceRestVolume(p);
      ASSERT_GT(v, 0) << c.name << " piece " << p;
      volume += v;
      bool holds = false, anchoredToOwn = false;
      for (int n : g.pieces[p])
        if (n < g.particleCount) holds = true, anchoredToOwn |= n == g.anchor[p];
      EXPECT_TRUE(!holds || anchoredToOwn) << c.name << " piece " << p;
    }
    EXPECT_NEAR(volume, volume0, 1e-10 * volume0) << c.name;
    const ParticleMemberships m = apart(c.mesh.vertexCount());
    FractureGeometry reference = g;
    rebuildTopologyFromScratch(reference, m, c.mesh.rest, &bounded.sides);  // grouped by sides of every plane
    bounded.g.rebuildTopology(m, c.mesh.rest, &bounded.sides);
    EXPECT_EQ(g.surfaceTriangles, reference.surfaceTriangles) << c.name;
    EXPECT_EQ(g.pieceFragment, reference.pieceFragment) << c.name;
    EXPECT_EQ(g.cornerVertex, reference.cornerVertex) << c.name;
    EXPECT_EQ(g.anchor, reference.anchor) << c.name;
    EXPECT_GT(g.fragmentCount, 1) << c.name;
    std::vector<std::vector<Tri>> perFragment(g.fragmentCount);
    for (size_t t = 0; t < g.surfaceTriangles.size(); ++t) perFragment[g.surfaceFragment[t]].push_back(g.surfaceTriangles[t]);
    for (int f = 0; f < g.fragmentCount; ++f) EXPECT_TRUE(isClosedManifold(perFragment[f])) << c.name << " fragment " << f;
    EXPECT_TRUE(std::count(g.surfaceKind.begin(), g.surfaceKind.end(), SurfaceFaceKind::Fracture) > 0) << c.name;
  }
}

// The rule itself: once every tet a crack crosses holds the bound, the crack divides exactly the pieces
// with particle corners strictly on both sides of its plane (each such cut is the first of a mesh edge),
// and the pieces it keeps whole without particles follow a particle on the side they stay on.
TEST(PieceBound, ASaturatedRegionDividesOnlyPiecesWithParticlesOnBothSides) {
  const TetMesh mesh = makeBox(Vec3(1, 1, 1), Eigen::Vector3i(4, 4, 4)).value();
  Cracked r = crack(mesh, 80, kBound, 11);
  FractureGeometry& g = r.g;
  const double edge = meanEdgeLength(mesh), snap = 1e-7 * edge;
  std::vector<int> all(mesh.vertexCount());
  for (int i = 0; i < mesh.vertexCount(); ++i) all[i] = i;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  int checked = 0, particleFree = 0;
  for (int c = 0; c < 40; ++c) {
    const Vec3 point = 0.1 * Vec3(u(rng), u(rng), u(rng));
    Vec3 normal(u(rng), u(rng), u(rng));
    normal.normalize();
    std::vector<int> seeds;  // the saturated tets near the point
    for (int t = 0; t < mesh.tetCount(); ++t) {
      Vec3 m = Vec3::Zero();
      for (int k : mesh.tets[t]) m += mesh.rest[k] / 4;
      if ((m - point).norm() < 0.25 && static_cast<int>(g.originPieces[t].size()) >= kBound) seeds.push_back(t);
    }
    int bothSides = 0;
    for (int t : seeds)
      for (int p : g.originPieces[t]) {
        bool pos = false, neg = false;
        for (int n : g.pieces[p])
          if (n < g.particleCount) {
            const double d = (mesh.rest[n] - point).dot(normal);
            (d > -snap ? pos : neg) = true;
          }
        bothSides += pos && neg;
      }
    std::vector<int> kept;
    EXPECT_EQ(g.cutByPlane(point, normal, seeds, all, mesh.rest, snap, kFractureNodeReuse * edge, kBound, &kept), bothSides)
        << "crack " << c;
    checked += !kept.empty();
    // A kept piece without particles stays on the side of its node farthest from the plane (the nearer
    // side is put on it) and follows a particle on that side, as a divided piece would. (Checked where no
    // piece kept before it in the same cut, listed in that order, shares a node: those put nodes on it.)
    std::vector<int> touched;
    for (int p : kept) {
      const bool shares = std::any_of(g.pieces[p].begin(), g.pieces[p].end(),
                                      [&](int n) { return std::find(touched.begin(), touched.end(), n) != touched.end(); });
      touched.insert(touched.end(), g.pieces[p].begin(), g.pieces[p].end());
      if (shares || std::any_of(g.pieces[p].begin(), g.pieces[p].end(), [&](int n) { return n < g.particleCount; })) continue;
      double farthest = 0;
      for (int n : g.pieces[p]) {
        const double d = (g.nodeRest[n] - point).dot(normal);
        if (std::abs(d) > std::abs(farthest)) farthest = d;
      }
      const double anchorSide = (mesh.rest[g.anchor[p]] - point).dot(normal) > -snap ? 1 : -1;
      EXPECT_GT(anchorSide * farthest, 0) << "crack " << c << ", piece " << p;
      ++particleFree;
    }
  }
  EXPECT_GT(checked, 20);
  EXPECT_GT(particleFree, 20);
}

// Breaking bodies: the 1-ring 5-iteration dumbbell pull (the shredding one), and a capsule held at its top
// 15 % and pulled at its bottom 15 % at 2 rings, end with far fewer pieces under the bound than without
// it, count the pieces kept whole and keep closed fragment surfaces (with the bound and without; the
// unbounded capsule's was open before pinched vertices were split); the dumbbell comes apart into at least two large particle groups. (Which of
// the other pulls separate changes with the bound: docs/performance.md.)
TEST(PieceBound, PullsSeparateWithFarFewerPieces) {
  struct Result {
    size_t pieces = 0;
    long keptWhole = 0;
    int majorGroups = 0;
    bool closed = true;  // every fragment surface closed and 2-manifold
  };
  auto pull = [](const TetMesh& mesh, int rings, int iterations, bool dumbbell, int bound) {
    auto asset = cookBody(mesh, CookSettings{.density = 1000, .rings = rings}).value();
    BodySettings settings = demo::dumbbellPullSettings(iterations);
    settings.fracture.maxPiecesPerTet = bound;
    Body body = Body::create(asset, settings).value();
    double lo = 1e300, hi = -1e300;
    for (const Vec3& x : mesh.rest) lo = std::min(lo, x.y()), hi = std::max(hi, x.y());
    const double band = 0.15 * (hi - lo);
    for (int i = 0; i < body.particleCount(); ++i) {
      const double y = mesh.rest[i].y();
      const int role = dumbbell ? demo::dumbbellRole(mesh.rest[i]) : (y > hi - band ? 1 : y < lo + band ? -1 : 0);
      if (role > 0) body.pin(i);
      if (role < 0) body.pin(i, Vec3(0, -demo::kPullSpeed, 0));
    }
    Result r;
    for (int k = 0; k < 90; ++k) {
      body.step(1.0 / 60);
      r.keptWhole += body.lastStepStats().piecesKeptWhole;
    }
    int groups = 0;
    const std::vector<int> group = body.particleGroupIds(&groups);
    std::vector<int> size(groups, 0);
    for (int id : group) ++size[id];
    for (int n : size) r.majorGroups += 100 * n >= body.particleCount();
    const BodySurface& s = body.surface();
    std::vector<std::vector<Tri>> perFragment(s.fragmentCount);
    for (size_t t = 0; t < s.triangles.size(); ++t) perFragment[s.triangleFragment[t]].push_back(s.triangles[t]);
    for (const auto& tris : perFragment) r.closed = r.closed && isClosedManifold(tris);
    r.pieces = BodyInternals::state(body).fracture.geometry.pieces.size();
    return r;
  };
  struct Case {
    const char* name;
    TetMesh mesh;
    int rings, iterations;
    bool dumbbell;
  };
  const std::vector<Case> cases = {
      {"dumbbell 1-ring 5 it", makePaperDumbbell().value(), 1, 5, true},
      {"capsule 2-ring 30 it", makeCapsule(0.07, 0.4, kPaperDumbbellCellSize).value(), 2, 30, false},
  };
  for (const Case& c : cases) {
    const Result bounded = pull(c.mesh, c.rings, c.iterations, c.dumbbell, kBound);
    const Result unbounded = pull(c.mesh, c.rings, c.iterations, c.dumbbell, 0);
    std::printf("[ pull     ] %s: %zu pieces, %ld kept whole, %d large groups, %s; unbounded %zu pieces, %d large groups, %s\n",
                c.name, bounded.pieces, bounded.keptWhole, bounded.majorGroups, bounded.closed ? "closed" : "NOT closed",
                unbounded.pieces, unbounded.majorGroups, unbounded.closed ? "closed" : "NOT closed");
    EXPECT_TRUE(bounded.closed) << c.name;
    EXPECT_TRUE(unbounded.closed) << c.name;
    EXPECT_GT(bounded.keptWhole, 0) << c.name;
    EXPECT_EQ(unbounded.keptWhole, 0) << c.name;
    // Fewer pieces, and a third fewer where the unbounded cracks pile them up (the shredding 1-ring
    // 5-iteration pull, 1.7x; the capsule parts in a few cracks since past-limit clusters break, 1.1x).
    EXPECT_LT(bounded.pieces, unbounded.pieces) << c.name;
    if (c.dumbbell) {
      EXPECT_LT(3 * bounded.pieces, 2 * unbounded.pieces) << c.name;
      EXPECT_GE(bounded.majorGroups, 2) << c.name;
    }
  }
}

// 60 random cracks through one region, unbounded, leave pinches on faces between particle groups (an edge
// carrying four faces of one fragment, pieces of another group wedged between its two sheets); the
// topology splits the vertices there per sheet. Every fragment of a box, a lattice sphere, the bunny and a
// tetgen box is then a closed 2-manifold enclosing exactly the volume of its pieces, nothing is left
// pinched, and the incremental topology equals the from-scratch one. Groups by the sides of every plane,
// and of the first 30 with every particle its own cluster or 1- and 2-ring clusters (which crack faces
// inside a group open).
TEST(PieceBound, UnboundedCracksLeaveEveryFragmentClosed) {
  auto tetgen = test::tetgenBox(Vec3(1, 0.8, 0.9), 0.004, "pinch");
  ASSERT_TRUE(tetgen) << tetgen.error();
  const std::vector<std::pair<const char*, TetMesh>> cases = {
      {"box", makeBox(Vec3(1, 1, 1), Eigen::Vector3i(6, 6, 6)).value()},
      {"sphere", makeSphere(0.5, 0.15).value()},
      {"bunny", smallBunny()},
      {"tetgen box", *tetgen},
  };
  int split = 0;
  for (const auto& [name, mesh] : cases) {
    const Cracked cracked = crack(mesh, 60, 0, 7);
    // Particles grouped by their sides of every plane (every crack face lies between groups), then of
    // the first 30 only (the later cracks' faces inside a group open as its clusters say).
    for (int variant = 0; variant < 4; ++variant) {
      const int rings = variant == 0 ? 0 : variant - 1;
      const std::vector<int>& groups = variant == 0 ? cracked.sides : cracked.sidesAtHalf;
      const std::string label = std::string(name) + (variant == 0 ? ", every plane" : ", 30 planes") +
                                (rings == 0 ? ", apart" : rings == 1 ? ", 1 ring" : ", 2 rings");
      const ParticleMemberships m = rings == 0 ? apart(mesh.vertexCount())
                                               : transposeMemberships(buildClusters(mesh, rings), mesh.vertexCount());
      FractureGeometry g = cracked.g;
      FractureGeometry reference = g;
      g.rebuildTopology(m, mesh.rest, &groups);
      rebuildTopologyFromScratch(reference, m, mesh.rest, &groups);
      EXPECT_EQ(g.surfaceTriangles, reference.surfaceTriangles) << label;
      EXPECT_EQ(g.vertexNode, reference.vertexNode) << label;
      EXPECT_EQ(g.vertexParent, reference.vertexParent) << label;
      EXPECT_EQ(g.pieceFragment, reference.pieceFragment) << label;
      EXPECT_EQ(g.pinchVerticesSplit, reference.pinchVerticesSplit) << label;
      EXPECT_EQ(g.pinchedFacesLeft, 0) << label;
      std::vector<std::vector<Tri>> perFragment(g.fragmentCount);
      for (size_t t = 0; t < g.surfaceTriangles.size(); ++t) perFragment[g.surfaceFragment[t]].push_back(g.surfaceTriangles[t]);
      std::vector<double> pieceVolume(g.fragmentCount, 0);
      double volume = 0;
      for (int p = 0; p < static_cast<int>(g.pieces.size()); ++p) {
        pieceVolume[g.pieceFragment[p]] += g.pieceRestVolume(p);
        volume += g.pieceRestVolume(p);
      }
      const double volume0 = totalRestVolume(mesh);
      EXPECT_NEAR(volume, volume0, 1e-10 * volume0) << label;
      int open = 0;
      for (int f = 0; f < g.fragmentCount; ++f) {
        const bool closed = isClosedManifold(perFragment[f]);
        open += !closed;
        EXPECT_TRUE(closed) << label << " fragment " << f;
        std::vector<Vec3> x(g.vertexNode.size());
        for (size_t v = 0; v < x.size(); ++v) x[v] = g.nodeRest[g.vertexNode[v]];
        const double enclosed = enclosedVolume(TriangleSurface{x, perFragment[f]});
        EXPECT_NEAR(enclosed, pieceVolume[f], 1e-9 * volume0) << label << " fragment " << f;
      }
      split += g.pinchVerticesSplit;
      std::printf("[ pinches  ] %s, 60 cracks: %zu pieces, %d fragments, %d vertices split, %d open, %d pinched faces left\n",
                  label.c_str(), g.pieces.size(), g.fragmentCount, g.pinchVerticesSplit, open, g.pinchedFacesLeft);
    }
  }
  EXPECT_GT(split, 0) << "no case reaches a pinch between groups";
}
