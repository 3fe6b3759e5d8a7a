// Extremes matrix, core cells: the solver and fracture at the ends of every parameter range the
// settings allow, on small meshes so the whole matrix stays within CI time.
//
// Every cell runs a scene and checks, at every step or at the end:
//  - finite: positions, velocities, surface positions and normals (bitwise test, cleave::isFinite);
//  - energy: kinetic energy ≤ input energy + tolerance, where input = initial kinetic energy + the work
//    gravity did (M g · Δcentre of mass, exact for uniform gravity; pins have zero velocity, so do no
//    work). Tolerance: kEnergyTolerance × (input scale) plus a floor of M·(1e-7 L/s)² for bodies at rest;
//  - mass exact: Σ particle masses = the asset's total = density × rest volume (1e-12), and the
//    clusters' partition of unity still adds up to it after any split (1e-12);
//  - accounting: every particle in at least one cluster with weights summing to 1, group ids dense,
//    pieces' rest volumes summing to the mesh volume (1e-10), piece origins/anchors in range;
//  - surfaces: every fragment of Body::surface() a closed 2-manifold (cleave::isClosedManifold on its
//    own triangles), triangle/vertex fragment ids consistent, no fragment spanning two particle groups,
//    every particle group owning at least one fragment (a group with several is printed as [note]).
//
// Cells (the names are the test names; figures measured in Release on the 2-core CI machine):
//   TimeStep/{1e-5, 1e-4, 1e-3, 1/60, 1/15 s} × {cantilever, free spin, fracturing}
//   Iterations/{1, 2, 10, 100, 500}, Stiffness/{0, 1e-3, 0.5, 1}, Rings/{1..6}
//   Scale/{1e-3, 1e-2, 1, 1e2, 1e3 m} × {cantilever, fracturing}, Gravity/{0, 1, 9.81, 100 m/s²}
//   Mesh/{sliver tet, near-degenerate tet (6V/l³ ≈ 1e-9), single tet}, AllPinned, Shatter (surfaces
//   off: 7×3×3 box; surfaces on: 3×2×2 box).
//
// Documented limits (docs/limits.md; only what is listed here is skipped, with GTEST_SKIP and the
// reason; CLEAVE_RUN_LIMITS=1 runs them anyway):
//   (L1, L2, L3, L4 and the core half of L5 are fixed; their cells and Quarantine tests assert
//   unconditionally.)
// Figures (Release, this machine): 73 core cells + 6 quarantine tests, all pass; about 10 s CPU.
#include <gtest/gtest.h>

#include "param_name.h"

#include <cfenv>
#include <cmath>
#include <limits>
#include <ostream>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "body/body_internals.h"
#include "cleave/body.h"
#include "cleave/thread_pool.h"
#include "cleave/mesh_generators.h"
#include "cleave/tet_mesh.h"

namespace cleave {
namespace {

// Shape matching is a projection scheme: it removes energy (non-rigid motion) but its rounding can add a
// little; fracture re-targets goals. 1 % of the input energy is the stated bound.
constexpr double kEnergyTolerance = 0.01;

enum class Setup {
  Cantilever,  // one end pinned, gravity, a non-rigid kick on the free particles
  Free,        // nothing pinned: spin + translation + shear, gravity
  Explode,     // radial + random velocity field, re-agitated every step (fracture cells)
  AllPinned,   // every particle pinned, kicked and under gravity: nothing may move
};

enum class MeshKind { Bar, SmallBox, Sliver, NearDegenerate, SingleTet };

struct Cell {
  std::string name;
  MeshKind mesh = MeshKind::Bar;
  Setup setup = Setup::Cantilever;
  double scale = 1;  // m: the body's size
  int rings = 1;
  BodySettings settings = {};
  double dt = 1.0 / 60;
  int steps = 120;
  double kick = 1;           // initial speeds, in body lengths per second
  double agitation = 0;      // random velocity added to every particle each step (Explode), body lengths/s
  bool shatter = false;      // ends with every cluster broken (a product of a split) or too small to test
  const char* limit = nullptr;  // a documented limit (docs/limits.md): skipped with this reason
};

// Sliver: a flat tet whose four corners lie near a square (height ±h), capped above and below by two
// tets each, so the body is closed and the sliver is interior. h = 1e-3: 6V/l³ ≈ 1e-3; h = 1e-9:
// ≈ 1e-9, just above buildTetMesh's rejection threshold (1e-10).
Result<TetMesh> sliverBody(double h, double scale) {
  std::vector<Vec3> v = {{0, 0, h}, {1, 0, -h}, {1, 1, h}, {0, 1, -h}, {0.5, 0.5, 1}, {0.5, 0.5, -1}};
  for (Vec3& p : v) p *= scale;
  // Edge 0-2 is on top, 1-3 below: top faces (0,1,2), (0,2,3); bottom faces (0,1,3), (1,2,3).
  std::vector<Tet> t = {{0, 1, 2, 3}, {0, 1, 2, 4}, {0, 2, 3, 4}, {0, 1, 3, 5}, {1, 2, 3, 5}};
  return buildTetMesh(std::move(v), std::move(t), "sliver body");
}

Result<TetMesh> makeMesh(MeshKind kind, double scale) {
  switch (kind) {
    case MeshKind::Bar:  // 7×3×3 = 63 particles, 144 tets
      return makeBox(Vec3(1, 0.25, 0.25) * scale, Eigen::Vector3i(6, 2, 2));
    case MeshKind::SmallBox:  // 4×3×3 = 36 particles, 72 tets
      return makeBox(Vec3(0.5, 0.25, 0.25) * scale, Eigen::Vector3i(3, 2, 2));
    case MeshKind::Sliver:
      return sliverBody(1e-3, scale);
    case MeshKind::NearDegenerate:
      return sliverBody(1e-9, scale);
    case MeshKind::SingleTet:
      return buildTetMesh({Vec3(0, 0, 0), Vec3(scale, 0, 0), Vec3(0, scale, 0), Vec3(0, 0, scale)}, {Tet{0, 1, 2, 3}},
                          "single tet");
  }
  return Error{"unknown mesh"};
}

struct EnergyBudget {
  double ke0 = 0;
  Vec3 com0 = Vec3::Zero();
  double floor = 0;  // J
};

double gravityWork(const Body& b, const EnergyBudget& e) {
  return b.totalMass() * b.settings().gravity.dot(b.centreOfMass() - e.com0);
}

void checkFinite(const Body& b, const std::string& where) {
  for (int i = 0; i < b.particleCount(); ++i) {
    ASSERT_TRUE(isFinite(b.positions()[i])) << where << ": position of particle " << i;
    ASSERT_TRUE(isFinite(b.velocities()[i])) << where << ": velocity of particle " << i;
  }
}

void checkEnergy(const Body& b, const EnergyBudget& e, const std::string& where) {
  const double work = gravityWork(b, e);
  const double input = e.ke0 + work;
  const double tolerance = kEnergyTolerance * (e.ke0 + std::abs(work)) + e.floor;
  ASSERT_LE(b.kineticEnergy(), input + tolerance)
      << where << ": KE " << b.kineticEnergy() << " J, initial KE " << e.ke0 << " J, gravity work " << work << " J";
}

void checkMassAndAccounting(const Body& b) {
  const int n = b.particleCount();
  double sum = 0;
  for (double m : b.masses()) sum += m;
  EXPECT_NEAR(sum, b.totalMass(), 1e-12 * b.totalMass());
  EXPECT_NEAR(b.totalMass(), b.asset().density * totalRestVolume(b.asset().mesh), 1e-12 * b.totalMass());

  const Clusters& c = b.clusters();
  ASSERT_EQ(c.memberOffsets.size(), static_cast<size_t>(c.count() + 1));
  ASSERT_EQ(c.members.size(), c.weights.size());
  std::vector<double> weightSum(n, 0.0);
  double clusterMass = 0;
  for (size_t k = 0; k < c.members.size(); ++k) {
    ASSERT_TRUE(c.members[k] >= 0 && c.members[k] < n) << "cluster member " << k;
    weightSum[c.members[k]] += c.weights[k];
    clusterMass += c.weights[k] * b.masses()[c.members[k]];
  }
  for (int i = 0; i < n; ++i) ASSERT_NEAR(weightSum[i], 1.0, 1e-12) << "weights of particle " << i;
  EXPECT_NEAR(clusterMass, b.totalMass(), 1e-12 * b.totalMass());

  int groups = 0;
  const std::vector<int> id = b.particleGroupIds(&groups);
  ASSERT_EQ(id.size(), static_cast<size_t>(n));
  std::vector<int> groupSize(groups, 0);
  for (int g : id) {
    ASSERT_TRUE(g >= 0 && g < groups);
    ++groupSize[g];
  }
  for (int g = 0; g < groups; ++g) EXPECT_GT(groupSize[g], 0) << "empty particle group " << g;

  const FractureGeometry& geo = BodyInternals::state(b).fracture.geometry;
  if (!geo.pieces.empty()) {
    double volume = 0;
    for (int p = 0; p < static_cast<int>(geo.pieces.size()); ++p) {
      volume += geo.pieceRestVolume(p);
      ASSERT_TRUE(geo.origin[p] >= 0 && geo.origin[p] < b.asset().mesh.tetCount()) << "piece " << p;
      ASSERT_TRUE(geo.anchor[p] >= 0 && geo.anchor[p] < n) << "piece " << p;
    }
    const double rest = totalRestVolume(b.asset().mesh);
    EXPECT_NEAR(volume, rest, 1e-10 * rest);
  }
}

void checkSurface(const Body& b) {
  const BodySurface& s = b.surface();
  const int nv = static_cast<int>(s.positions.size());
  ASSERT_EQ(s.normals.size(), s.positions.size());
  ASSERT_EQ(s.triangleFragment.size(), s.triangles.size());
  ASSERT_EQ(s.faceKind.size(), s.triangles.size());
  for (int v = 0; v < nv; ++v) {
    ASSERT_TRUE(isFinite(s.positions[v])) << "surface vertex " << v;
    ASSERT_TRUE(isFinite(s.normals[v])) << "surface normal " << v;
  }
  ASSERT_GE(s.fragmentCount, 1);
  std::vector<std::vector<Tri>> perFragment(s.fragmentCount);
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    const int f = s.triangleFragment[t];
    ASSERT_TRUE(f >= 0 && f < s.fragmentCount) << "triangle " << t;
    for (int v : s.triangles[t]) {
      ASSERT_TRUE(v >= 0 && v < nv) << "triangle " << t;
      ASSERT_EQ(s.vertexFragment[v], f) << "vertex " << v << " of triangle " << t;
    }
    perFragment[f].push_back(s.triangles[t]);
  }
  for (int f = 0; f < s.fragmentCount; ++f) {
    EXPECT_FALSE(perFragment[f].empty()) << "fragment " << f << " has no triangles";
    EXPECT_TRUE(isClosedManifold(perFragment[f]))
        << "fragment " << f << " (" << perFragment[f].size() << " triangles) is not closed";
  }
  // Fragments and particle groups: every fragment's pieces follow particles of one group only (a
  // fragment never spans two groups that move apart).
  int groups = 0;
  const std::vector<int> groupOf = b.particleGroupIds(&groups);
  const FractureGeometry& geo = BodyInternals::state(b).fracture.geometry;
  ASSERT_EQ(geo.pieceFragment.size(), geo.pieces.size());
  std::vector<int> fragmentGroup(s.fragmentCount, -1);
  std::vector<int> groupFragments(groups, 0);
  for (size_t p = 0; p < geo.pieces.size(); ++p) {
    const int f = geo.pieceFragment[p], g = groupOf[geo.anchor[p]];
    ASSERT_TRUE(f >= 0 && f < s.fragmentCount) << "piece " << p;
    if (fragmentGroup[f] < 0) {
      fragmentGroup[f] = g;
      ++groupFragments[g];
    }
    EXPECT_EQ(fragmentGroup[f], g) << "fragment " << f << " spans particle groups " << fragmentGroup[f] << " and " << g;
  }
  // Every particle group owns pieces, so has a surface (was limit L1: a group holding no tet's first
  // corner owned none). A group may show several fragments: shells of its pieces that touch only along
  // edges or at nodes, or only through other groups' pieces.
  if (geo.pieces.empty()) {  // unbroken: the mesh's own surface (buildUncutSurface), one group
    EXPECT_EQ(groups, 1);
    return;
  }
  // Two pieces of one group sharing a face are in one fragment: a group's fragments meet only at nodes
  // or edges, where one surface would not be a 2-manifold.
  for (size_t p = 0; p < geo.pieces.size(); ++p)
    for (int f = 0; f < 4; ++f) {
      const int q = geo.faceNeighbour[p][f] / 4;
      if (geo.faceNeighbour[p][f] >= 0 && groupOf[geo.anchor[p]] == groupOf[geo.anchor[q]]) {
        EXPECT_EQ(geo.pieceFragment[p], geo.pieceFragment[q]) << "pieces " << p << " and " << q << " of group "
                                                              << groupOf[geo.anchor[p]] << " share a face";
      }
    }
  int splitGroups = 0;
  for (int g = 0; g < groups; ++g) {
    EXPECT_GT(groupFragments[g], 0) << "particle group " << g << " owns no piece (no surface)";
    splitGroups += groupFragments[g] > 1;
  }
  if (s.fragmentCount != groups)
    std::printf("[note] %d fragments, %d particle groups: %d groups have several fragments\n", s.fragmentCount, groups,
                splitGroups);
}

Vec3 kickVelocity(const Vec3& r, const Cell& cell) {
  // In body lengths per second, so every scale sees the same dimensionless motion.
  const Vec3 u = r / cell.scale;
  const double k = cell.kick * cell.scale;
  switch (cell.setup) {
    case Setup::Explode:
      return 4 * k * u;
    default:
      return k * (Vec3(0.3, 0.1, -0.2) + Vec3(0.5, 1.0, 0.2).cross(u) + Vec3(0.8 * u.y(), 0, 0.4 * u.x()));
  }
}

struct CellResult {
  int steps = 0;
  int groups = 1;
  int fragments = 1;
  double keFinalOverInput = 0;
  bool shattered = false;
  int events = 0;  // clusters broken over the run
};

CellResult runCell(const Cell& cell) {
  CellResult out;
  auto mesh = makeMesh(cell.mesh, cell.scale);
  EXPECT_TRUE(mesh.ok()) << mesh.error();
  if (!mesh) return out;
  auto asset = cookBody(std::move(mesh).value(), CookSettings{.density = 1000, .rings = cell.rings});
  EXPECT_TRUE(asset.ok()) << asset.error();
  if (!asset) return out;
  auto created = Body::create(asset.value(), cell.settings);
  EXPECT_TRUE(created.ok()) << created.error();
  if (!created) return out;
  Body body = std::move(created).value();

  const int n = body.particleCount();
  const auto x0 = std::vector<Vec3>(body.positions().begin(), body.positions().end());
  Vec3 lo = x0[0], hi = x0[0];
  for (const Vec3& x : x0) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  const Vec3 centre = body.centreOfMass();
  for (int i = 0; i < n; ++i) {
    const bool pinned = cell.setup == Setup::AllPinned || (cell.setup == Setup::Cantilever && x0[i].x() <= lo.x());
    body.setVelocity(i, kickVelocity(x0[i] - centre, cell));
    if (pinned) body.pin(i);
  }
  EnergyBudget energy;
  // A pinned particle's velocity is its prescribed one (zero): it carries no input energy.
  for (int i = 0; i < n; ++i)
    if (!body.isPinned(i)) energy.ke0 += 0.5 * body.masses()[i] * body.velocities()[i].squaredNorm();
  energy.com0 = body.centreOfMass();
  energy.floor = body.totalMass() * std::pow(1e-7 * cell.scale, 2);

  std::uint64_t seed = 0x9E3779B97F4A7C15ull;
  auto uniform = [&seed]() {  // deterministic, platform-independent (splitmix64)
    seed += 0x9E3779B97F4A7C15ull;
    std::uint64_t z = seed;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53 * 2 - 1;
  };
  for (int k = 0; k < cell.steps; ++k) {
    if (cell.agitation > 0) {
      // The kick's energy is input: ½m(|v+Δv|² − |v|²), counted exactly.
      for (int i = 0; i < n; ++i) {
        if (body.isPinned(i)) continue;
        // Scaled by 1/(dt·60 Hz): the same random displacement per step at every time step, so small
        // steps stretch clusters as much as large ones (breaking at dt = 1e-5 takes ~300 L/s).
        const Vec3 dv = cell.agitation * cell.scale / (cell.dt * 60) * Vec3(uniform(), uniform(), uniform());
        const Vec3 v = body.velocities()[i];
        energy.ke0 += 0.5 * body.masses()[i] * ((v + dv).squaredNorm() - v.squaredNorm());
        body.addVelocity(i, dv);
      }
    }
    body.step(cell.dt);
    ++out.steps;
    out.events += static_cast<int>(body.fractureEvents().size());
    EXPECT_FALSE(body.isFrozen()) << cell.name << ": frozen at step " << k;
    checkFinite(body, cell.name + " step " + std::to_string(k));
    checkEnergy(body, energy, cell.name + " step " + std::to_string(k));
    if (cell.settings.fracture.enabled && cell.settings.fracture.surfaces) {
      checkSurface(body);  // small meshes only: find the first step a fragment opens
      if (::testing::Test::HasFailure()) {
        std::printf("[first failure] %s at step %d\n", cell.name.c_str(), k);
        return out;
      }
    }
    if (::testing::Test::HasFatalFailure() || body.isFrozen()) return out;
    if (cell.shatter) {
      // Shattered: every cluster is the product of a split (seed −1) or too small to be tested.
      bool unbroken = false;
      for (int c = 0; c < body.clusters().count() && !unbroken; ++c)
        unbroken = body.clusters().seeds[c] >= 0 && body.clusters().size(c) >= cell.settings.fracture.minClusterSize;
      out.shattered = !unbroken;
    }
  }
  if (cell.setup == Setup::AllPinned) {
    for (int i = 0; i < n; ++i) EXPECT_EQ(body.positions()[i], x0[i]) << "pinned particle " << i << " moved";
    EXPECT_EQ(body.kineticEnergy(), 0.0);
  }
  if (cell.shatter) {
    EXPECT_TRUE(out.shattered) << "clusters left unbroken after " << out.steps << " steps";
  }
  checkMassAndAccounting(body);
  checkSurface(body);
  (void)body.particleGroupIds(&out.groups);
  out.fragments = body.surface().fragmentCount;
  const double input = energy.ke0 + gravityWork(body, energy);
  out.keFinalOverInput = input > 0 ? body.kineticEnergy() / input : 0;
  return out;
}

void PrintTo(const Cell& c, std::ostream* os) { *os << c.name; }

class Extremes : public ::testing::TestWithParam<Cell> {};

TEST_P(Extremes, Holds) {
  const Cell& cell = GetParam();
  if (cell.limit && !std::getenv("CLEAVE_RUN_LIMITS")) GTEST_SKIP() << "documented limit (docs/limits.md): " << cell.limit;
  const CellResult r = runCell(cell);
  std::printf("[cell] %-28s steps %5d breaks %4d groups %3d fragments %3d KE/input %.3g\n", cell.name.c_str(), r.steps,
              r.events, r.groups, r.fragments, r.keFinalOverInput);
  // A fracture cell that never breaks would test nothing of fracture (gripped bodies excepted).
  if (cell.settings.fracture.enabled && cell.setup != Setup::AllPinned) {
    EXPECT_GT(r.events, 0) << "no cluster broke";
  }
}

BodySettings fracturing(bool surfaces, double toughness = 0.02) {
  BodySettings s;
  s.fracture.enabled = true;
  s.fracture.surfaces = surfaces;
  s.fracture.toughness = toughness;
  s.fracture.deformationLimit = std::max(toughness, 0.3);
  return s;
}

// A fracture cell: the Explode setup, agitated every step so clusters keep stretching.
Cell fractureCell(Cell c, bool surfaces = false) {
  c.setup = Setup::Explode;
  c.settings = fracturing(surfaces);
  c.settings.iterations = 2;  // soft, so clusters keep a residual stretch to break on
  c.settings.stiffness = 0.5;
  c.agitation = 5;
  return c;
}

std::vector<Cell> timeStepCells() {
  std::vector<Cell> cells;
  for (double dt : {1e-5, 1e-4, 1e-3, 1.0 / 60, 1.0 / 15}) {
    // About 0.2 s of simulated time, at most 2,000 steps (the 1e-5 cell covers 0.02 s; it must also
    // run under ASan in CI time).
    const int steps = std::max(20, std::min(2000, static_cast<int>(std::lround(0.2 / dt))));
    Cell c{.name = "dt_" + test::paramLabel(dt) + "_cantilever", .dt = dt, .steps = steps};
    cells.push_back(c);
    c.name = "dt_" + test::paramLabel(dt) + "_free";
    c.setup = Setup::Free;
    cells.push_back(c);
    c.name = "dt_" + test::paramLabel(dt) + "_fracture";
    c.steps = std::min(steps, 400);
    cells.push_back(fractureCell(c));
  }
  return cells;
}

std::vector<Cell> solverCells() {
  std::vector<Cell> cells;
  for (int it : {1, 2, 10, 100, 500}) {
    Cell c{.name = "iterations_" + std::to_string(it), .steps = it >= 100 ? 40 : 120};
    c.settings.iterations = it;
    cells.push_back(c);
  }
  for (double a : {0.0, 1e-3, 0.5, 1.0}) {
    Cell c{.name = "stiffness_" + test::paramLabel(a)};
    c.settings.stiffness = a;
    cells.push_back(c);
  }
  for (int rings = 1; rings <= 6; ++rings) {
    Cell c{.name = "rings_" + std::to_string(rings), .rings = rings};
    cells.push_back(c);
    c.name = "rings_" + std::to_string(rings) + "_fracture";
    c.steps = 60;
    cells.push_back(fractureCell(c));
  }
  for (double g : {0.0, 1.0, 9.81, 100.0}) {
    Cell c{.name = "gravity_" + test::paramLabel(g)};
    c.settings.gravity = Vec3(0, -g, 0);
    cells.push_back(c);
    c.name = "gravity_" + test::paramLabel(g) + "_free";
    c.setup = Setup::Free;
    cells.push_back(c);
  }
  return cells;
}

std::vector<Cell> scaleCells() {
  std::vector<Cell> cells;
  for (double L : {1e-3, 1e-2, 1.0, 1e2, 1e3}) {
    Cell c{.name = "scale_" + test::paramLabel(L) + "_cantilever", .scale = L};
    cells.push_back(c);
    c.name = "scale_" + test::paramLabel(L) + "_free";
    c.setup = Setup::Free;
    cells.push_back(c);
    c.name = "scale_" + test::paramLabel(L) + "_fracture";
    c.steps = 60;
    cells.push_back(fractureCell(c));
  }
  return cells;
}

std::vector<Cell> shapeCells() {
  std::vector<Cell> cells;
  for (MeshKind m : {MeshKind::Sliver, MeshKind::NearDegenerate, MeshKind::SingleTet}) {
    const std::string base = m == MeshKind::Sliver ? "sliver" : m == MeshKind::NearDegenerate ? "near_degenerate" : "single_tet";
    Cell c{.name = base + "_free", .mesh = m, .setup = Setup::Free};
    cells.push_back(c);
    c.name = base + "_cantilever";
    c.setup = Setup::Cantilever;
    cells.push_back(c);
    c.name = base + "_fracture";
    c.steps = 30;
    cells.push_back(fractureCell(c, true));
  }
  Cell pinned{.name = "all_pinned", .setup = Setup::AllPinned, .kick = 5};
  pinned.settings.gravity = Vec3(0, -100, 0);
  cells.push_back(pinned);
  pinned.name = "all_pinned_fracture";
  pinned.settings = fracturing(false, 1e-6);
  cells.push_back(pinned);
  return cells;
}

// Shattered: tiny toughness, a body flying apart, run until no cluster is left that could break.
std::vector<Cell> shatterCells() {
  std::vector<Cell> cells;
  Cell c = fractureCell(Cell{.name = "shatter_bar", .steps = 600, .shatter = true});
  c.settings.fracture.toughness = 1e-3;
  c.settings.fracture.deformationLimit = 1e-3;  // every cluster past toughness breaks, not only the most stretched
  c.settings.fracture.maxSplitsPerStep = 1000;
  cells.push_back(c);
  c.name = "shatter_small_box_surfaces";
  c.mesh = MeshKind::SmallBox;
  c.settings.fracture.surfaces = true;
  c.steps = 120;  // was limit L2 (a fragment surface stopped being closed at step 27); holds at cd9ee54 and later
  cells.push_back(c);
  // The same scene's first 20 steps without the shatter agitation: crack surfaces on, every step checked.
  c.name = "fracture_small_box_surfaces";
  c.shatter = false;
  c.steps = 20;
  cells.push_back(c);
  return cells;
}

std::string cellName(const ::testing::TestParamInfo<Cell>& info) { return info.param.name; }

// Floating-point traps off for one test: quarantine is for hosts that run without traps, where a
// non-finite value propagates silently instead of stopping the program.
struct TrapsOff {
  int saved = fegetexcept();
  TrapsOff() { fedisableexcept(FE_ALL_EXCEPT); }
  ~TrapsOff() {
    feclearexcept(FE_ALL_EXCEPT);
    feenableexcept(saved);
  }
};

Body quarantineBody() {
  auto mesh = makeMesh(MeshKind::Bar, 1.0);
  auto asset = cookBody(std::move(mesh).value(), CookSettings{.density = 1000, .rings = 1}).value();
  Body b = Body::create(asset, BodySettings{}).value();
  for (int k = 0; k < 5; ++k) b.step(1.0 / 60);
  return b;
}

// Body::step checks the state against kMaxCoordinate/kMaxSpeed/kMaxForce before any arithmetic and
// freezes the body at rest: positions untouched (bit-identical), velocities and forces zero.
void expectQuarantined(Body& b, const std::vector<Vec3>& before, std::int64_t stepsBefore) {
  EXPECT_TRUE(b.isFrozen());
  EXPECT_EQ(b.stepCount(), stepsBefore) << "the bad step must not run";
  for (int i = 0; i < b.particleCount(); ++i) {
    ASSERT_TRUE(isFinite(b.positions()[i])) << "particle " << i;
    EXPECT_EQ(b.positions()[i], before[i]) << "particle " << i << " moved in the refused step";
    EXPECT_EQ(b.velocities()[i], Vec3::Zero()) << "particle " << i << ": a frozen body is at rest";
  }
  EXPECT_EQ(b.kineticEnergy(), 0.0);
  EXPECT_EQ(b.linearMomentum(), Vec3::Zero());
  // Frozen stays frozen: later steps are refused by name, the surface stays finite.
  const Result<void> again = b.step(1.0 / 60);
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.error().find("frozen"), std::string::npos) << again.error();
  EXPECT_EQ(b.stepCount(), stepsBefore);
  for (int i = 0; i < b.particleCount(); ++i) EXPECT_EQ(b.positions()[i], before[i]) << "particle " << i;
  for (const Vec3& x : b.surface().positions) EXPECT_TRUE(isFinite(x));
}

// A value no setter accepts, written straight into the state (as memory corruption or a bug would):
// finite but beyond kMaxSpeed, so it would overflow shape matching; the body must freeze instead.
TEST(Quarantine, HugeVelocityInStateFreezesTheBody) {
  Body b = quarantineBody();
  const std::vector<Vec3> before(b.positions().begin(), b.positions().end());
  const std::int64_t steps = b.stepCount();
  BodyInternals::state(b).v[7] = Vec3(1e300, -1e300, 1e300);
  TrapsOff off;
  const Result<void> r = b.step(1.0 / 60);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("body frozen"), std::string::npos) << r.error();
  expectQuarantined(b, before, steps);
}

TEST(Quarantine, HugeCoordinateInStateFreezesTheBody) {
  Body b = quarantineBody();
  const std::vector<Vec3> before(b.positions().begin(), b.positions().end());
  const std::int64_t steps = b.stepCount();
  BodyInternals::state(b).x[2].x() = 2 * kMaxCoordinate;
  TrapsOff off;
  b.step(1.0 / 60);
  EXPECT_TRUE(b.isFrozen());
  EXPECT_EQ(b.stepCount(), steps);
  // The one out-of-bounds particle goes back to its rest position (last resort); the others stay put.
  for (int i = 0; i < b.particleCount(); ++i) {
    ASSERT_TRUE(isFinite(b.positions()[i])) << "particle " << i;
    EXPECT_LT(b.positions()[i].norm(), kMaxCoordinate) << "particle " << i;
    if (i != 2) {
      EXPECT_EQ(b.positions()[i], before[i]) << "particle " << i;
    }
    EXPECT_EQ(b.velocities()[i], Vec3::Zero()) << "particle " << i;
  }
}

TEST(Quarantine, NaNVelocityInStateFreezesTheBody) {
  Body b = quarantineBody();
  const std::vector<Vec3> before(b.positions().begin(), b.positions().end());
  const std::int64_t steps = b.stepCount();
  BodyInternals::state(b).v[3].y() = std::numeric_limits<double>::quiet_NaN();
  TrapsOff off;
  b.step(1.0 / 60);
  expectQuarantined(b, before, steps);
}

// A state within bounds whose passes go non-finite (here a cluster's rest centre, as memory corruption
// would leave it) is caught after the last pass, on one thread and on a pool: the step is refused whole.
// The bar is one particle block (it steps alone); the box (729 particles) and the sphere have several, so
// on the pool the bad cluster is the caller's (first) or a worker's (last).
TEST(Quarantine, NaNFromThePassesFreezesTheBodyOnAnyThreadCount) {
  ThreadPoolTaskSystem pool(2);
  std::vector<TetMesh> meshes;
  meshes.push_back(makeMesh(MeshKind::Bar, 1.0).value());
  meshes.push_back(makeBox(Vec3(0.8, 0.8, 0.8), Eigen::Vector3i(8, 8, 8)).value());
  meshes.push_back(makeSphere(0.5, 0.1).value());
  for (const TetMesh& mesh : meshes) {
    auto asset = cookBody(TetMesh(mesh), CookSettings{.density = 1000, .rings = 1}).value();
    for (TaskSystem* tasks : {static_cast<TaskSystem*>(&serialTaskSystem()), static_cast<TaskSystem*>(&pool)})
      for (const bool lastCluster : {false, true}) {
        Body b = Body::create(asset, BodySettings{}).value();
        for (int k = 0; k < 3; ++k) b.step(1.0 / 60, *tasks);
        const std::vector<Vec3> before(b.positions().begin(), b.positions().end());
        const std::int64_t steps = b.stepCount();
        const int c = lastCluster ? b.clusters().count() - 1 : 1;
        BodyInternals::state(b).clusterRest.centre[c].x() = std::numeric_limits<double>::quiet_NaN();
        BodySettings one;
        one.iterations = 1;  // the NaN reaches only the cluster's members, not every block
        ASSERT_TRUE(b.setSettings(one));
        TrapsOff off;
        b.step(1.0 / 60, *tasks);
        SCOPED_TRACE(std::to_string(b.particleCount()) + " particles, cluster " + std::to_string(c) + ", " +
                     std::to_string(tasks->workerCount()) + " threads");
        expectQuarantined(b, before, steps);
      }
  }
}

TEST(Quarantine, InfiniteForceInStateFreezesTheBody) {
  Body b = quarantineBody();
  const std::vector<Vec3> before(b.positions().begin(), b.positions().end());
  const std::int64_t steps = b.stepCount();
  BodyInternals::state(b).force[0] = Vec3(0, std::numeric_limits<double>::infinity(), 0);
  TrapsOff off;
  b.step(1.0 / 60);
  expectQuarantined(b, before, steps);
}

// The public path rejects the same values before they reach the state (no quarantine needed).
TEST(Quarantine, SettersRejectWhatWouldPoisonTheState) {
  Body b = quarantineBody();
  const Vec3 v = b.velocities()[7];
  b.setVelocity(7, Vec3(1e300, 0, 0));
  b.addVelocity(7, Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0));
  b.addForce(7, Vec3(0, std::numeric_limits<double>::infinity(), 0));
  EXPECT_EQ(b.velocities()[7], v);
  b.step(1.0 / 60);
  EXPECT_FALSE(b.isFrozen());
}

// A subnormal time step would overflow (p − x)/dt in the velocity update; step() refuses every dt
// outside [kMinTimeStep, kMaxTimeStep] (and non-finite ones) with an error naming it: nothing moves,
// the body does not freeze.
TEST(Quarantine, TimeStepsOutOfRangeAreRefusedByName) {
  Body b = quarantineBody();
  const std::vector<Vec3> x(b.positions().begin(), b.positions().end());
  const std::vector<Vec3> v(b.velocities().begin(), b.velocities().end());
  const std::int64_t steps = b.stepCount();
  TrapsOff off;
  for (double dt : {1e-320, kMinTimeStep / 2, 0.0, -1.0 / 60, 2 * kMaxTimeStep, std::numeric_limits<double>::infinity(),
                    std::numeric_limits<double>::quiet_NaN()}) {
    const Result<void> r = b.step(dt);
    ASSERT_FALSE(r.ok()) << "dt = " << dt;
    EXPECT_NE(r.error().find("time step"), std::string::npos) << r.error();
    EXPECT_NE(r.error().find("not taken"), std::string::npos) << r.error();
    EXPECT_EQ(b.stepCount(), steps) << "dt = " << dt;
    EXPECT_FALSE(b.isFrozen()) << "dt = " << dt;
    for (int i = 0; i < b.particleCount(); ++i) {
      ASSERT_EQ(b.positions()[i], x[i]) << "dt = " << dt << ", particle " << i;
      ASSERT_EQ(b.velocities()[i], v[i]) << "dt = " << dt << ", particle " << i;
    }
  }
  // The ends of the range are steps.
  EXPECT_TRUE(b.step(kMinTimeStep).ok());
  EXPECT_TRUE(b.step(kMaxTimeStep).ok());
  EXPECT_EQ(b.stepCount(), steps + 2);
  EXPECT_FALSE(b.isFrozen());
  for (const Vec3& vi : b.velocities()) EXPECT_TRUE(isFinite(vi));
}

INSTANTIATE_TEST_SUITE_P(TimeStep, Extremes, ::testing::ValuesIn(timeStepCells()), cellName);
INSTANTIATE_TEST_SUITE_P(Solver, Extremes, ::testing::ValuesIn(solverCells()), cellName);
INSTANTIATE_TEST_SUITE_P(Scale, Extremes, ::testing::ValuesIn(scaleCells()), cellName);
INSTANTIATE_TEST_SUITE_P(Shape, Extremes, ::testing::ValuesIn(shapeCells()), cellName);
INSTANTIATE_TEST_SUITE_P(Shatter, Extremes, ::testing::ValuesIn(shatterCells()), cellName);

// docs/testing.md: "205 cells tried, 204 hold, 1 is a documented limit" — 73 of them here, none a limit
// (the 132 others and the one limit, L6, are in tests/plugin/test_extremes_bullet.cpp).
TEST(ExtremesMatrix, CoreCellCountsAreTheDocumentedOnes) {
  std::size_t cells = 0, limits = 0;
  for (const auto& group : {timeStepCells(), solverCells(), scaleCells(), shapeCells(), shatterCells()})
    for (const Cell& c : group) {
      ++cells;
      limits += c.limit != nullptr;
    }
  EXPECT_EQ(cells, 73u);
  EXPECT_EQ(limits, 0u);
}

}  // namespace
}  // namespace cleave
