// Mesh generators: validity (positive tets, closed manifold boundary), volume, resolution scaling, determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "cleave/mesh_generators.h"
#include "cleave/surface_mesh.h"
#include "mesh_checks.h"

using namespace cleave;

namespace {

bool identical(const TetMesh& a, const TetMesh& b) {
  return a.rest == b.rest && a.tets == b.tets && a.boundaryFaces == b.boundaryFaces;
}

void print(const char* name, const TetMesh& m, double analytic, const LatticeMeshReport& r) {
  std::printf("%s: %d vertices, %d tets, volume %.6g (analytic %.6g, %+.2f%%), snapped %d/%d, "
              "gap max %.3g mean %.3g, repair %d, min 6V/l^3 %.3f, min dihedral %.1f deg\n",
              name, m.vertexCount(), m.tetCount(), totalRestVolume(m), analytic,
              100.0 * (totalRestVolume(m) / analytic - 1.0), r.snappedVertices, r.boundaryVertices, r.maxSurfaceGap,
              r.meanSurfaceGap, r.repairTets, r.minRelativeVolume, r.minDihedralDegrees);
  EXPECT_GT(r.minRelativeVolume, 0.099);
  EXPECT_GT(r.minDihedralDegrees, 5.0);
}

}  // namespace

TEST(MakeBox, ExactVolumeAndTopology) {
  const Vec3 size(0.3, 0.2, 0.1);
  Result<TetMesh> m = makeBox(size, Eigen::Vector3i(3, 2, 1));
  ASSERT_TRUE(m) << m.error();
  EXPECT_EQ(m->vertexCount(), 4 * 3 * 2);
  EXPECT_EQ(m->tetCount(), 6 * 3 * 2 * 1);
  expectValid(*m);
  EXPECT_NEAR(totalRestVolume(*m), 0.3 * 0.2 * 0.1, 1e-12);
  EXPECT_EQ(m->boundaryFaces.size(), 2u * 2 * (3 * 2 + 3 * 1 + 2 * 1));  // 2 triangles per boundary square
  Eigen::AlignedBox3d box;
  for (const Vec3& p : m->rest) box.extend(p);
  EXPECT_NEAR((box.min() + 0.5 * size).norm(), 0, 1e-15);
  EXPECT_NEAR((box.max() - 0.5 * size).norm(), 0, 1e-15);
}

TEST(MakeBox, CellSizeChoosesCells) {
  Result<TetMesh> m = makeBox(Vec3(1.0, 0.5, 0.25), 0.25);
  ASSERT_TRUE(m) << m.error();
  EXPECT_EQ(m->vertexCount(), 5 * 3 * 2);
  expectValid(*m);
  EXPECT_NEAR(totalRestVolume(*m), 0.125, 1e-12);
  Result<TetMesh> coarse = makeBox(Vec3(1, 1, 1), 10.0);  // at least one cell per axis
  ASSERT_TRUE(coarse);
  EXPECT_EQ(coarse->vertexCount(), 8);
}

TEST(MakeBox, RejectsBadInput) {
  EXPECT_FALSE(makeBox(Vec3(1, 0, 1), Eigen::Vector3i(1, 1, 1)));
  EXPECT_FALSE(makeBox(Vec3(1, 1, 1), Eigen::Vector3i(1, 0, 1)));
  EXPECT_FALSE(makeBox(Vec3(1, 1, 1), -1.0));
  EXPECT_FALSE(makeBox(Vec3(1, NAN, 1), 0.1));
}

TEST(MakeSphere, ValidCloseToAnalyticVolume) {
  LatticeMeshReport r;
  Result<TetMesh> m = makeSphere(0.5, 0.1, &r);
  ASSERT_TRUE(m) << m.error();
  expectValid(*m);
  const double analytic = 4.0 / 3.0 * M_PI * 0.125;
  print("sphere r=0.5 h=0.1", *m, analytic, r);
  EXPECT_NEAR(totalRestVolume(*m) / analytic, 1.0, 0.03);
  // Boundary vertices lie on (or near) the sphere.
  for (const Tri& f : m->boundaryFaces)
    for (int v : f) EXPECT_NEAR(m->rest[v].norm(), 0.5, 0.1);
}

TEST(MakeSphere, VertexCountScalesWithResolution) {
  Result<TetMesh> coarse = makeSphere(1.0, 0.4);
  Result<TetMesh> fine = makeSphere(1.0, 0.2);
  ASSERT_TRUE(coarse && fine);
  expectValid(*coarse);
  expectValid(*fine);
  const double ratio = static_cast<double>(fine->vertexCount()) / coarse->vertexCount();
  std::printf("sphere r=1: h=0.4 -> %d vertices, h=0.2 -> %d (ratio %.2f)\n", coarse->vertexCount(),
              fine->vertexCount(), ratio);
  EXPECT_GT(ratio, 4.0);
  EXPECT_LT(ratio, 10.0);
}

TEST(MakeSphere, Deterministic) {
  Result<TetMesh> a = makeSphere(0.3, 0.07);
  Result<TetMesh> b = makeSphere(0.3, 0.07);
  ASSERT_TRUE(a && b);
  EXPECT_TRUE(identical(*a, *b));
}

TEST(MakeSphere, RejectsBadInput) {
  EXPECT_FALSE(makeSphere(0, 0.1));
  EXPECT_FALSE(makeSphere(1, 0));
  EXPECT_FALSE(makeSphere(1, NAN));
  EXPECT_FALSE(makeSphere(1, 1e-5));  // lattice too large: refused, not allocated
}

TEST(MakeCapsule, ValidCloseToAnalyticVolume) {
  LatticeMeshReport r;
  Result<TetMesh> m = makeCapsule(0.1, 0.3, 0.025, &r);
  ASSERT_TRUE(m) << m.error();
  expectValid(*m);
  const double analytic = M_PI * 0.01 * 0.3 + 4.0 / 3.0 * M_PI * 0.001;
  print("capsule r=0.1 L=0.3 h=0.025", *m, analytic, r);
  EXPECT_NEAR(totalRestVolume(*m) / analytic, 1.0, 0.03);
  Eigen::AlignedBox3d box;
  for (const Vec3& p : m->rest) box.extend(p);
  EXPECT_NEAR(box.sizes().y(), 0.5, 0.01);  // axis along Y: 0.3 + 2·0.1
  EXPECT_NEAR(box.sizes().x(), 0.2, 0.02);  // axis along Y
  Result<TetMesh> again = makeCapsule(0.1, 0.3, 0.025);
  ASSERT_TRUE(again);
  EXPECT_TRUE(identical(*m, *again));
  Result<TetMesh> fine = makeCapsule(0.1, 0.3, 0.0125);
  ASSERT_TRUE(fine);
  expectValid(*fine);
  EXPECT_GT(fine->vertexCount(), 4 * m->vertexCount());
}

TEST(MakeDumbbell, ValidCloseToAnalyticVolume) {
  const DumbbellShape shape{0.12, 0.04, 0.25};
  LatticeMeshReport r;
  Result<TetMesh> m = makeDumbbell(shape, 0.02, &r);
  ASSERT_TRUE(m) << m.error();
  expectValid(*m);
  print("dumbbell 0.12/0.04/0.25 h=0.02", *m, dumbbellVolume(shape), r);
  EXPECT_NEAR(totalRestVolume(*m) / dumbbellVolume(shape), 1.0, 0.04);
  Result<TetMesh> coarse = makeDumbbell(shape, 0.04);
  ASSERT_TRUE(coarse);
  expectValid(*coarse);
  EXPECT_GT(m->vertexCount(), 4 * coarse->vertexCount());
}

TEST(MakeDumbbell, AnalyticVolumeLimits) {
  // A vanishing bar leaves two balls.
  const DumbbellShape thin{0.1, 1e-9, 0.2};
  EXPECT_NEAR(dumbbellVolume(thin), 2 * 4.0 / 3.0 * M_PI * 1e-3, 1e-12);
}

TEST(MakeDumbbell, RejectsBadInput) {
  EXPECT_FALSE(makeDumbbell({0.1, 0.2, 0.1}, 0.02));  // bar wider than balls
  EXPECT_FALSE(makeDumbbell({0.1, 0.05, -1}, 0.02));
  EXPECT_FALSE(makeDumbbell({0, 0.05, 0.1}, 0.02));
}

TEST(PaperDumbbell, VertexCountMatchesPaper) {
  LatticeMeshReport r;
  Result<TetMesh> m = makePaperDumbbell(&r);
  ASSERT_TRUE(m) << m.error();
  expectValid(*m);
  print("paper dumbbell", *m, dumbbellVolume(DumbbellShape{}), r);
  EXPECT_GE(m->vertexCount(), 2300);
  EXPECT_LE(m->vertexCount(), 2600);
  EXPECT_NEAR(totalRestVolume(*m) / dumbbellVolume(DumbbellShape{}), 1.0, 0.05);
  Result<TetMesh> again = makePaperDumbbell();
  ASSERT_TRUE(again);
  EXPECT_TRUE(identical(*m, *again));
}
