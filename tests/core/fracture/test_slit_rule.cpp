// The slit rule kept between topology calls and redone only in the components a crack touched
// (classifyFacePairs with the raw pair cache) equals the rule over every pair after every crack: the same
// pair lists in the same order, the same component of every piece, the same decision on every open pair,
// and fragments that are exactly those components.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "body/body_internals.h"
#include "bunny_mesh.h"
#include "cleave/body.h"
#include "dumbbell_pull_setup.h"
#include "fracture/fracture_topology_util.h"
#include "gmsh_torus.h"
#include "struck_box.h"

using namespace cleave;
using namespace cleave::fracture_detail;

namespace {

template <class T>
std::vector<T> asVector(const PageArray<T>& a) {
  return std::vector<T>(a.begin(), a.end());
}

// After the body's last topology pass: the rule over every pair, from the inputs that pass ended with
// (it ends when no orphan is re-anchored, so the final anchors re-anchor none), into a fresh cache.
void expectAsFromScratch(const Body& body, const std::string& where) {
  const BodyState& s = BodyInternals::state(body);
  const FractureGeometry& g = s.fracture.geometry;
  const RawPairCache& kept = g.topologyCache.raw;
  const size_t np = g.pieces.size();
  std::vector<int> anchor = g.anchor;
  std::vector<std::uint8_t> hasParticle;
  piecesHoldingParticles(g, hasParticle);
  FacePairs pairs;
  TopologyScratch scratch;
  RawPairCache fresh;
  classifyFacePairs(4 * np, g.faceNeighbour, g.faceTag, s.memberships, &s.group, hasParticle, anchor, pairs, scratch,
                    &fresh);
  ASSERT_EQ(anchor, g.anchor) << where;
  const FacePairs& got = g.scratch.pairs;
  ASSERT_EQ(asVector(got.glued), asVector(pairs.glued)) << where;
  ASSERT_EQ(asVector(got.open), asVector(pairs.open)) << where;
  ASSERT_EQ(asVector(got.openApart), asVector(pairs.openApart)) << where;
  ASSERT_EQ(asVector(kept.lowerKind), asVector(fresh.lowerKind)) << where;  // raw kinds and decisions
  ASSERT_EQ(asVector(kept.component), asVector(fresh.component)) << where;
  // Components by a union-find of their own over the closed pairs (not the pass's code).
  Dsu joined(np);
  for (const auto& [a, b] : pairs.glued) joined.unite(static_cast<int>(a / 4), static_cast<int>(b / 4));
  int roots = 0;
  for (size_t p = 0; p < np; ++p) {
    const int r = joined.find(static_cast<int>(p));
    ASSERT_EQ(kept.component[p], r) << where << ", piece " << p;
    ASSERT_EQ(g.pieceFragment[p], g.pieceFragment[r]) << where << ", piece " << p;  // a fragment holds its component
    if (r != static_cast<int>(p)) continue;
    ++roots;
    ASSERT_EQ(kept.rootHasParticle[p], fresh.rootHasParticle[p]) << where << ", piece " << p;
  }
  ASSERT_EQ(g.fragmentCount, roots) << where;  // and no two components share a fragment
}

struct Counts {
  int checked = 0;
  long around = 0, all = 0, regionPieces = 0;
};

// Steps `body` and checks after every step that split clusters.
void checkThroughRun(const std::string& name, Body& body, int steps, Counts& c) {
  for (int k = 0; k < steps; ++k) {
    body.step(1.0 / 60);
    if (body.lastStepStats().clustersSplit == 0) continue;
    ASSERT_NO_FATAL_FAILURE(expectAsFromScratch(body, name + ", step " + std::to_string(k)));
    ++c.checked;
  }
  const RawPairCache& raw = BodyInternals::state(body).fracture.geometry.topologyCache.raw;
  c.around += raw.slitRoundsAround;
  c.all += raw.slitRoundsAll;
  c.regionPieces += raw.slitRegionPieces;
  const size_t pieces = BodyInternals::state(body).fracture.geometry.pieces.size();
  std::printf("[ slit     ] %s: %d cracking steps checked, %zu pieces at the end; %ld rounds redid the rule "
              "around a region (%ld pieces each on average), %ld over every pair\n",
              name.c_str(), c.checked, pieces, raw.slitRoundsAround,
              raw.slitRoundsAround > 0 ? raw.slitRegionPieces / raw.slitRoundsAround : 0L, raw.slitRoundsAll);
}

// A body held at its top 15 % and pulled at its bottom 15 % at 0.5 m/s (the dumbbell pull's settings).
Body pulledBody(const TetMesh& mesh, int rings, int iterations) {
  auto asset = cookBody(mesh, CookSettings{.density = 1000, .rings = rings}).value();
  Body body = Body::create(asset, demo::dumbbellPullSettings(iterations)).value();
  double lo = 1e300, hi = -1e300;
  for (const Vec3& p : mesh.rest) lo = std::min(lo, p.y()), hi = std::max(hi, p.y());
  const double band = 0.15 * (hi - lo);
  for (int i = 0; i < body.particleCount(); ++i) {
    if (mesh.rest[i].y() > hi - band) body.pin(i);
    else if (mesh.rest[i].y() < lo + band) body.pin(i, Vec3(0, -demo::kPullSpeed, 0));
  }
  return body;
}

}  // namespace

// A lattice box struck at one face: many fragments, most cracks in small ones.
TEST(SlitRule, KeptRuleEqualsTheRuleOverEveryPairInAStruckBox) {
  Body body = test::struckBox();
  Counts c;
  ASSERT_NO_FATAL_FAILURE(checkThroughRun("struck box 1 ring", body, 60, c));
  EXPECT_GE(c.checked, 5);
  EXPECT_GT(c.around, 0) << "no round redid the rule around a region";
}

// Pulls of a Gmsh torus made at test time and of the bunny at 1 and 2 rings.
TEST(SlitRule, KeptRuleEqualsTheRuleOverEveryPairInPulls) {
  const Result<TetMesh> torus = test::gmshTorus();
  ASSERT_TRUE(torus) << torus.error();
  struct Case {
    std::string name;
    TetMesh mesh;
    int rings, iterations;
  };
  const TetMesh bunny = tetrahedralisedBunny(0.48, 900).value();
  for (const Case& k : {Case{"gmsh torus 1 ring 5 it", torus.value(), 1, 5}, Case{"bunny 1 ring 5 it", bunny, 1, 5},
                        Case{"bunny 2 rings 30 it", bunny, 2, 30}}) {
    Body body = pulledBody(k.mesh, k.rings, k.iterations);
    Counts c;
    ASSERT_NO_FATAL_FAILURE(checkThroughRun(k.name, body, 90, c));
    EXPECT_GE(c.checked, 1) << k.name;
    EXPECT_GT(c.around, 0) << k.name << ": no round redid the rule around a region";
  }
}
