// The surface of an uncut body from the mesh alone (buildUncutSurface) is the one the piece geometry
// gives (FractureGeometry::initialise + rebuildTopology), field for field and bit for bit, on
// manifold meshes, several components and tets meeting only at a vertex or an edge; and a body that
// builds its piece geometry only at the first crack moves and cracks exactly as one that built it at
// the start.
#include <gtest/gtest.h>

#include <cstring>

#include "body/body_internals.h"
#include "pulled_bar.h"
#include "cleave/body.h"
#include "cleave/clusters.h"
#include "cleave/mesh_generators.h"
#include "fracture/fracture_geometry.h"
#include "fracture/fracture_step.h"
#include "fracture/uncut_surface.h"

using namespace cleave;

namespace {

bool sameBits(const Vec3& a, const Vec3& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0; }

// The geometry's surface fields as ensureGeometry derives them for the uncut mesh.
FractureGeometry reference(const TetMesh& mesh) {
  const Clusters c = buildClusters(mesh, 1);
  const ParticleMemberships m = transposeMemberships(c, mesh.vertexCount());
  const std::vector<int> groups = particleGroups(c, mesh.vertexCount());
  FractureGeometry g;
  g.initialise(mesh.rest, mesh.tets, mesh.boundaryFaces);
  g.rebuildTopology(m, mesh.rest, &groups);
  return g;
}

void expectSameSurface(const TetMesh& mesh, const char* what) {
  const FractureGeometry ref = reference(mesh);
  FractureGeometry g;
  buildUncutSurface(mesh, g);
  EXPECT_EQ(g.particleCount, ref.particleCount) << what;
  EXPECT_EQ(g.vertexNode, ref.vertexNode) << what;
  EXPECT_EQ(g.vertexParent, ref.vertexParent) << what;
  ASSERT_EQ(g.vertexOffset.size(), ref.vertexOffset.size()) << what;
  for (size_t v = 0; v < g.vertexOffset.size(); ++v) ASSERT_TRUE(sameBits(g.vertexOffset[v], ref.vertexOffset[v])) << what;
  EXPECT_EQ(g.surfaceTriangles, ref.surfaceTriangles) << what;
  EXPECT_EQ(g.surfaceKind, ref.surfaceKind) << what;
  EXPECT_EQ(g.surfaceFragment, ref.surfaceFragment) << what;
  EXPECT_EQ(g.fragmentCount, ref.fragmentCount) << what;
  EXPECT_TRUE(g.pieces.empty() && g.nodeRest.empty() && g.cornerVertex.empty()) << what << ": no piece geometry";
}

// Tets from explicit corners (each tet given positively or negatively; buildTetMesh orients them).
TetMesh meshOf(std::vector<Vec3> v, std::vector<Tet> t) { return buildTetMesh(std::move(v), std::move(t), "test").value(); }

}  // namespace

TEST(UncutSurface, MatchesThePieceGeometryOnLatticeMeshes) {
  expectSameSurface(makeBox(Vec3(1, 2, 1), Eigen::Vector3i(2, 3, 2)).value(), "box 2x3x2");
  expectSameSurface(makeBox(Vec3(2, 1, 1), Eigen::Vector3i(8, 4, 4)).value(), "box 8x4x4");
  expectSameSurface(makeSphere(0.5, 0.12).value(), "sphere");
  expectSameSurface(makePaperDumbbell().value(), "paper dumbbell");
}

TEST(UncutSurface, MatchesThePieceGeometryOnSeveralComponentsAndNonManifoldJoints) {
  const Vec3 o(0, 0, 0), x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
  // Two tets far apart (two fragments, numbered by their lowest tet).
  expectSameSurface(meshOf({o, x, y, z, o + Vec3(5, 0, 0), x + Vec3(5, 0, 0), y + Vec3(5, 0, 0), z + Vec3(5, 0, 0)},
                           {{4, 5, 6, 7}, {0, 1, 2, 3}}),
                    "two separate tets");
  // Two tets meeting at one vertex (a bow tie: that node has two fans, so two surface vertices).
  expectSameSurface(meshOf({o, x, y, z, -x, -y, -z}, {{0, 1, 2, 3}, {0, 4, 5, 6}}), "tets sharing a vertex");
  // Two tets meeting along an edge only.
  expectSameSurface(meshOf({o, x, y, z, Vec3(-1, -1, 0), Vec3(0, -1, -1)}, {{0, 3, 1, 2}, {0, 3, 4, 5}}),
                    "tets sharing an edge");
  // A fan of tets around a shared edge, closed through faces, next to a tet hanging at one vertex.
  expectSameSurface(meshOf({o, z, x, y, -x, Vec3(2, 2, 2), Vec3(3, 2, 2), Vec3(2, 3, 2)},
                           {{0, 1, 2, 3}, {0, 1, 3, 4}, {3, 5, 6, 7}}),
                    "face-joined pair and a vertex-joined tet");
}

TEST(UncutSurface, PieceGeometryWaitsForTheFirstCrackAndChangesNothing) {
  auto asset = test::pulledBarAsset();
  const BodySettings settings = test::pulledBarSettings();
  Body lazy = Body::create(asset, settings).value();
  test::pullBarEnds(lazy, *asset);
  Body eager = lazy;
  eager.prepareFracture();  // the piece geometry from the start, as before the lazy build
  ASSERT_FALSE(BodyInternals::state(eager).fracture.geometry.pieces.empty());
  bool cracked = false;
  for (int k = 0; k < 60; ++k) {
    lazy.step(1.0 / 60);
    eager.step(1.0 / 60);
    if (!cracked) {
      cracked = !BodyInternals::state(lazy).fracture.cracks.empty();
      EXPECT_EQ(BodyInternals::state(lazy).fracture.geometry.pieces.empty(), !cracked) << "step " << k;
    }
    for (int i = 0; i < lazy.particleCount(); ++i) ASSERT_TRUE(sameBits(lazy.positions()[i], eager.positions()[i])) << "step " << k;
    const BodySurface &a = lazy.surface(), &b = eager.surface();
    ASSERT_EQ(a.triangles, b.triangles) << "step " << k;
    ASSERT_EQ(a.faceKind, b.faceKind);
    ASSERT_EQ(a.triangleFragment, b.triangleFragment);
    ASSERT_EQ(a.vertexFragment, b.vertexFragment);
    ASSERT_EQ(a.fragmentCount, b.fragmentCount);
    ASSERT_EQ(a.positions.size(), b.positions.size());
    for (size_t v = 0; v < a.positions.size(); ++v) {
      ASSERT_TRUE(sameBits(a.positions[v], b.positions[v])) << "step " << k << " vertex " << v;
      ASSERT_TRUE(sameBits(a.normals[v], b.normals[v])) << "step " << k << " vertex " << v;
    }
  }
  EXPECT_TRUE(cracked);
  EXPECT_GT(lazy.surface().fragmentCount, 1);
  EXPECT_EQ(BodyInternals::state(lazy).fracture.geometry.pieces, BodyInternals::state(eager).fracture.geometry.pieces);
}

// prepareFracture builds nothing when there is nothing to crack: fracture off, or fracture surfaces off.
TEST(UncutSurface, PrepareFractureBuildsOnlyWhenSurfacesCanCrack) {
  auto asset = cookBody(makeBox(Vec3(1, 1, 1), Eigen::Vector3i(3, 3, 3)).value(), CookSettings{.rings = 1}).value();
  BodySettings off;
  Body a = Body::create(asset, off).value();
  a.prepareFracture();
  EXPECT_TRUE(BodyInternals::state(a).fracture.geometry.pieces.empty());
  BodySettings noSurfaces;
  noSurfaces.fracture.enabled = true;
  noSurfaces.fracture.surfaces = false;
  Body b = Body::create(asset, noSurfaces).value();
  b.prepareFracture();
  EXPECT_TRUE(BodyInternals::state(b).fracture.geometry.pieces.empty());
  BodySettings on;
  on.fracture.enabled = true;
  Body c = Body::create(asset, on).value();
  c.prepareFracture();
  EXPECT_EQ(static_cast<int>(BodyInternals::state(c).fracture.geometry.pieces.size()), asset->mesh.tetCount());
  const std::uint64_t hash = c.stateHash();
  c.prepareFracture();  // already built: unchanged
  EXPECT_EQ(c.stateHash(), hash);
}
