// The topology pass of real breaking runs equals the from-scratch reference step by step, bit for bit,
// including the steps where faces between groups pinch the surface and its vertices are split per sheet
// (before that split, these steps cycled through adoption passes up to a cap), and leaves every fragment
// closed.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "body/body_internals.h"
#include "bunny_mesh.h"
#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "dumbbell_pull_setup.h"
#include "fracture/fracture_topology_util.h"
#include "gmsh_torus.h"
#include "struck_box.h"
#include "topology_reference.h"

using namespace cleave;

namespace {

struct RunCounts {
  int compared = 0;        // cracking steps compared with the reference
  int split = 0;           // of them, steps that split vertices at pinches
  long verticesSplit = 0;  // vertices split over the run
  size_t pieces = 0;
};

// Steps `body` for `steps` steps of 1/60 s. Before each step a copy is made that runs the from-scratch
// reference instead of the incremental pass; after a step that split clusters, the two must agree on
// every topology output and on the whole state, and nothing may be left pinched. The reference is slow
// (every round over every face), so it is run on every step that splits vertices at a pinch and on every
// `every`-th other cracking step, at most `budget` times.
void compareThroughRun(const char* name, Body& body, int steps, int every, int budget, RunCounts& r) {
  int cracking = 0;
  for (int k = 0; k < steps; ++k) {
    Body fresh = body;
    BodyInternals::state(fresh).fracture.geometry.topologyPassOverride = &rebuildTopologyFromScratch;
    body.step(1.0 / 60);
    const FractureGeometry& a = BodyInternals::state(body).fracture.geometry;
    if (body.lastStepStats().clustersSplit == 0) continue;
    ASSERT_EQ(a.pinchedFacesLeft, 0) << name << ", step " << k;
    const bool split = a.pinchVerticesSplit > 0;
    r.verticesSplit += a.pinchVerticesSplit;
    if (!(split || cracking++ % every == 0) || r.compared >= budget) continue;
    fresh.step(1.0 / 60);
    ++r.compared;
    r.split += split;
    const FractureGeometry& b = BodyInternals::state(fresh).fracture.geometry;
    ASSERT_EQ(a.surfaceTriangles, b.surfaceTriangles) << name << ", step " << k;
    ASSERT_EQ(a.surfaceKind, b.surfaceKind) << name << ", step " << k;
    ASSERT_EQ(a.surfaceFragment, b.surfaceFragment) << name << ", step " << k;
    ASSERT_EQ(a.pieceFragment, b.pieceFragment) << name << ", step " << k;
    ASSERT_EQ(a.fragmentCount, b.fragmentCount) << name << ", step " << k;
    ASSERT_EQ(a.cornerVertex, b.cornerVertex) << name << ", step " << k;
    ASSERT_EQ(a.vertexNode, b.vertexNode) << name << ", step " << k;
    ASSERT_EQ(a.vertexParent, b.vertexParent) << name << ", step " << k;
    ASSERT_EQ(a.vertexOffset, b.vertexOffset) << name << ", step " << k;
    ASSERT_EQ(a.anchor, b.anchor) << name << ", step " << k;
    ASSERT_EQ(a.splitCorners, b.splitCorners) << name << ", step " << k;
    ASSERT_EQ(body.stateHash(), fresh.stateHash()) << name << ", step " << k;
  }
  r.pieces = BodyInternals::state(body).fracture.geometry.pieces.size();
  std::printf("[ compared ] %s: %d cracking steps (%d splitting pinched vertices), %ld vertices split, %zu pieces\n",
              name, r.compared, r.split, r.verticesSplit, r.pieces);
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

// The paper dumbbell's 1-ring 5-iteration pull: from about its 50th step faces between groups pinch the
// surface in most cracking steps (their adoption passes used to cycle with period 2).
TEST(TopologyPasses, DumbbellPullEqualsTheReferenceThroughPinchSplits) {
  auto asset = cookBody(makePaperDumbbell().value(), CookSettings{.density = 1000, .rings = 1}).value();
  Body body = Body::create(asset, demo::dumbbellPullSettings(5)).value();
  demo::pinDumbbellPull(body);
  RunCounts r;
  ASSERT_NO_FATAL_FAILURE(compareThroughRun("dumbbell 1 ring 5 it", body, 75, 4, 14, r));
  EXPECT_GE(r.compared, 8);
  EXPECT_GE(r.split, 3) << "the run no longer splits vertices at pinches";
}

// A shatter like the bench's (a 1-ring box struck hard at one face), smaller (struck_box.h).
TEST(TopologyPasses, StruckBoxEqualsTheReference) {
  Body body = test::struckBox();
  RunCounts r;
  ASSERT_NO_FATAL_FAILURE(compareThroughRun("struck box 1 ring", body, 60, 2, 30, r));
  EXPECT_GE(r.compared, 5);
}

TEST(TopologyPasses, BunnyAndTorusPullsEqualTheReference) {
  long split = 0;
  {
    Body body = pulledBody(tetrahedralisedBunny(0.48, 900).value(), 1, 5);
    RunCounts r;
    ASSERT_NO_FATAL_FAILURE(compareThroughRun("bunny 1 ring 5 it", body, 90, 2, 30, r));
    EXPECT_GE(r.compared, 5);
    split += r.verticesSplit;
  }
  {
    Body body = pulledBody(tetrahedralisedBunny(0.48, 900).value(), 2, 30);
    RunCounts r;
    ASSERT_NO_FATAL_FAILURE(compareThroughRun("bunny 2 rings 30 it", body, 90, 2, 30, r));
    EXPECT_GE(r.compared, 1);
    split += r.verticesSplit;
  }
  const Result<TetMesh> torus = test::gmshTorus();
  ASSERT_TRUE(torus) << torus.error();
  {
    Body body = pulledBody(torus.value(), 1, 5);
    const std::string name = "gmsh torus 1 ring 5 it";
    RunCounts r;
    ASSERT_NO_FATAL_FAILURE(compareThroughRun(name.c_str(), body, 90, 2, 30, r));
    EXPECT_GE(r.compared, 5) << name;
    split += r.verticesSplit;
  }
  std::printf("[ split    ] %ld vertices split at pinches over the bunny and torus pulls\n", split);
}
