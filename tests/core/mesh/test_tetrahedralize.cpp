// OBJ parsing, surface utilities and the built-in tetrahedraliser (Stanford bunny, open-surface rejection).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "cleave/mesh_generators.h"
#include "cleave/surface_mesh.h"
#include "cleave/tetrahedralize.h"
#include "mesh_checks.h"

using namespace cleave;

namespace {

const char* kCube =
    "# unit cube, quads\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
    "vn 0 0 1\nvt 0 0\n"
    "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2/1 3/1 7/1 6/1\nf 3//1 4//1 8//1 7//1\nf -8 -4 -1 -5\n";

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST(ParseObj, CubeWithQuadsSlashesAndNegativeIndices) {
  Result<TriangleSurface> s = parseObj(kCube, "cube.obj");
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ(s->vertices.size(), 8u);
  EXPECT_EQ(s->triangles.size(), 12u);
  EXPECT_TRUE(isClosedSurface(*s));
  EXPECT_NEAR(enclosedVolume(*s), 1.0, 1e-15);
}

TEST(ParseObj, BadInputsNameTheLine) {
  struct Case {
    const char* text;
    const char* expect;
  };
  const Case cases[] = {
      {"v 0 0 0\nv 1 0 nan\n", "bad.obj:2:"},
      {"v 0 0 0\nv inf 0 0\n", "bad.obj:2:"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "bad.obj:4:"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", "bad.obj:4:"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n", "bad.obj:4:"},
      {"v 0 0 0\nv 1 0 0\n\nf 1 2\n", "bad.obj:4:"},
      {"v 0 0 0\nv 1 0\n", "bad.obj:2:"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", "bad.obj:4:"},
      {"v 0 0 0\nv 1e999 0 0\n", "bad.obj:2:"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2\n", "bad.obj:4:"},
  };
  for (const Case& c : cases) {
    Result<TriangleSurface> s = parseObj(c.text, "bad.obj");
    ASSERT_FALSE(s) << c.text;
    EXPECT_TRUE(contains(s.error(), c.expect)) << s.error();
    std::printf("  %s\n", s.error().c_str());
  }
  EXPECT_FALSE(parseObj("v 0 0 0\n", "empty.obj"));
}

TEST(ParseObj, LimitsAreEnforced) {
  ObjLimits limits;
  limits.maxVertices = 3;
  Result<TriangleSurface> s = parseObj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n", "big.obj", limits);
  ASSERT_FALSE(s);
  EXPECT_TRUE(contains(s.error(), "big.obj:4:")) << s.error();
  limits = {};
  limits.maxFileBytes = 10;
  EXPECT_FALSE(readObj(std::string(CLEAVE_ASSETS) + "/bunny.obj", limits));
  EXPECT_FALSE(readObj("/nonexistent/file.obj"));
}

TEST(SurfaceMesh, WriteAndReadBack) {
  Result<TriangleSurface> s = parseObj(kCube, "cube.obj");
  ASSERT_TRUE(s);
  const std::string path = (std::filesystem::temp_directory_path() / "cleave_test_cube.obj").string();
  ASSERT_TRUE(writeObj(*s, path));
  Result<TriangleSurface> back = readObj(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->vertices, s->vertices);
  EXPECT_EQ(back->triangles, s->triangles);
}

TEST(SurfaceMesh, OpenSurfaceIsNotClosed) {
  Result<TriangleSurface> s = parseObj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\n", "open.obj");
  ASSERT_TRUE(s);
  EXPECT_FALSE(isClosedSurface(*s));
  Result<TetMesh> m = tetrahedralizeSurface(*s);
  ASSERT_FALSE(m);
  EXPECT_TRUE(contains(m.error(), "not closed")) << m.error();
  std::printf("  %s\n", m.error().c_str());
}

TEST(SurfaceMesh, BoxBoundaryIsClosedWithItsVolume) {
  Result<TetMesh> box = makeBox(Vec3(1, 2, 3), Eigen::Vector3i(2, 3, 4));
  ASSERT_TRUE(box);
  const TriangleSurface s = boundarySurface(*box);
  EXPECT_TRUE(isClosedSurface(s));
  EXPECT_NEAR(enclosedVolume(s), 6.0, 1e-12);
}

TEST(Tetrahedralize, CubeSurface) {
  Result<TriangleSurface> s = parseObj(kCube, "cube.obj");
  ASSERT_TRUE(s);
  TetrahedralizeOptions options;
  options.targetVertexCount = 800;
  LatticeMeshReport r;
  Result<TetMesh> m = tetrahedralizeSurface(*s, options, &r);
  ASSERT_TRUE(m) << m.error();
  expectValid(*m);
  EXPECT_NEAR(m->vertexCount(), 800, 80);
  EXPECT_NEAR(totalRestVolume(*m), 1.0, 0.05);
}

// What the mesher would make is bounded before it starts: a target count beyond the limit, or a cell size
// implying more vertices (on the cube and on the bunny at two scales), fails at once with what was asked;
// a cell size whose lattice counts overflow 64-bit products is a message too, not a length_error.
TEST(Tetrahedralize, SizesBeyondTheLimitFailAtOnce) {
  Result<TriangleSurface> cube = parseObj(kCube, "cube.obj");
  Result<TriangleSurface> bunny = readObj(std::string(CLEAVE_ASSETS) + "/bunny.obj");
  ASSERT_TRUE(cube && bunny);
  TriangleSurface smallBunny = *bunny;
  for (Vec3& v : smallBunny.vertices) v *= 0.01;
  for (const TriangleSurface* s : {&*cube, &*bunny, &smallBunny}) {
    TetrahedralizeOptions options;
    options.targetVertexCount = kMaxTetrahedralizeVertices + 1;
    Result<TetMesh> many = tetrahedralizeSurface(*s, options);
    ASSERT_FALSE(many);
    EXPECT_NE(many.error().find("target vertex count 1000001 is outside 8..1000000"), std::string::npos) << many.error();
    for (double cell : {1e-7, 1e-30}) {
      options.cellSize = cell;
      Result<TetMesh> fine = tetrahedralizeSurface(*s, options);
      ASSERT_FALSE(fine);
      EXPECT_NE(fine.error().find("would make about"), std::string::npos) << fine.error();
    }
  }
  // The generators' lattice: counted without overflow.
  Result<TetMesh> sphere = makeSphere(1e6, 1e-9);
  ASSERT_FALSE(sphere);
  EXPECT_NE(sphere.error().find("lattice vertices, more than"), std::string::npos) << sphere.error();
}

TEST(Tetrahedralize, StanfordBunny) {
  Result<TriangleSurface> s = readObj(std::string(CLEAVE_ASSETS) + "/bunny.obj");
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ(s->vertices.size(), 1839u);
  EXPECT_EQ(s->triangles.size(), 3674u);
  ASSERT_TRUE(isClosedSurface(*s));
  const double surfaceVolume = enclosedVolume(*s);
  TetrahedralizeOptions options;
  options.targetVertexCount = 4910;
  LatticeMeshReport r;
  const auto start = std::chrono::steady_clock::now();
  Result<TetMesh> m = tetrahedralizeSurface(*s, options, &r);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(m) << m.error();
  std::printf("bunny: %d vertices (target 4910), %d tets, volume %.5g vs surface %.5g (%+.2f%%), %.3f s, cell %.6g, "
              "sel %d, %d evaluations, snapped %d/%d, gap max %.3g mean %.3g, repair %d, dropped %d, "
              "min 6V/l^3 %.3f, min dihedral %.1f deg\n",
              m->vertexCount(), m->tetCount(), totalRestVolume(*m), surfaceVolume,
              100.0 * (totalRestVolume(*m) / surfaceVolume - 1.0), seconds, r.cellSize, r.selectedTets, r.evaluations,
              r.snappedVertices, r.boundaryVertices, r.maxSurfaceGap, r.meanSurfaceGap, r.repairTets, r.droppedTets,
              r.minRelativeVolume, r.minDihedralDegrees);
  expectValid(*m);
  EXPECT_TRUE(isClosedManifold(m->boundaryFaces));
  EXPECT_NEAR(m->vertexCount(), 4910, 491);
  EXPECT_EQ(m->vertexCount(), 4937);  // deterministic: the figure docs/core-api.md states
  EXPECT_NEAR(totalRestVolume(*m) / surfaceVolume, 1.0, 0.05);
  EXPECT_GT(r.minRelativeVolume, 0.099);
  EXPECT_GT(r.minDihedralDegrees, 5.0);
  Result<TetMesh> again = tetrahedralizeSurface(*s, options);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->rest, m->rest);
  EXPECT_EQ(again->tets, m->tets);
}

TEST(Tetrahedralize, NearlyTouchingCubesGiveAManifoldMesh) {
  // Two unit cubes 0.05 apart, meshed at cell 0.3: lattice tets bridge the gap in places, which the manifold
  // repair has to resolve (touching-at-an-edge/vertex configurations).
  Result<TriangleSurface> a = parseObj(kCube, "cube.obj");
  ASSERT_TRUE(a);
  TriangleSurface two = *a;
  for (const Vec3& p : a->vertices) two.vertices.push_back(p + Vec3(1.05, 0.13, 0.07));
  for (const Tri& t : a->triangles) two.triangles.push_back({t[0] + 8, t[1] + 8, t[2] + 8});
  ASSERT_TRUE(isClosedSurface(two));
  for (double h : {0.3, 0.23, 0.17}) {
    TetrahedralizeOptions options;
    options.cellSize = h;
    LatticeMeshReport r;
    Result<TetMesh> m = tetrahedralizeSurface(two, options, &r);
    ASSERT_TRUE(m) << m.error();
    std::printf("two cubes h=%.2f: %d vertices, volume %.4f, repair %d, dropped %d\n", h, m->vertexCount(),
                totalRestVolume(*m), r.repairTets, r.droppedTets);
    expectValid(*m);
  }
}
