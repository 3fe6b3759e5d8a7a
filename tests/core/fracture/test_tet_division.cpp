// Tetrahedra division: every sign pattern of a plane against one tet gives positive pieces whose
// volumes sum to the tet's, with conforming faces; planes through a vertex or along an edge too.
#include <gtest/gtest.h>

#include <random>

#include "cleave/mesh_generators.h"
#include "cleave/tet_mesh.h"
#include "fracture/fracture_geometry.h"
#include "fracture/tet_division.h"

using namespace cleave;

namespace {

std::vector<Vec3> unitTet() { return {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)}; }

}  // namespace

TEST(TetDivision, AllSignPatternsGivePositivePiecesThatSumToTheTet) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.05, 0.95);
  int configurations = 0;
  for (int pattern = 1; pattern < 15; ++pattern) {  // 14 patterns with both signs present
    for (int trial = 0; trial < 50; ++trial) {
      std::vector<Vec3> rest = unitTet();
      rest[1] += Vec3(u(rng), u(rng), u(rng)) * 0.3;  // irregular tet
      const Tet tet{0, 1, 2, 3};
      const double v0 = signedTetVolume(rest[0], rest[1], rest[2], rest[3]);
      ASSERT_GT(v0, 0);
      std::array<double, 4> d;
      for (int k = 0; k < 4; ++k) d[k] = ((pattern >> k) & 1 ? 1 : -1) * u(rng);
      std::array<int, 6> cut{};
      for (int e = 0; e < 6; ++e) {
        const int a = kTetEdge[e][0], b = kTetEdge[e][1];
        cut[e] = -1;
        if ((d[a] > 0) != (d[b] > 0)) {
          const double t = d[a] / (d[a] - d[b]);
          cut[e] = static_cast<int>(rest.size());
          rest.push_back(rest[a] + t * (rest[b] - rest[a]));
        }
      }
      std::vector<SubTet> out;
      divideTet(tet, {kFaceExterior, kFaceExterior, kFaceExterior, kFaceExterior}, d, cut, rest, out);
      const int plus = __builtin_popcount(static_cast<unsigned>(pattern));
      EXPECT_EQ(out.size(), (plus == 2 ? 6u : 4u));
      double sum = 0;
      int fractureFaces = 0;
      for (const SubTet& s : out) {
        const double v = signedTetVolume(rest[s.nodes[0]], rest[s.nodes[1]], rest[s.nodes[2]], rest[s.nodes[3]]);
        EXPECT_GT(v, 0);
        sum += v;
        for (auto tag : s.faceTag) fractureFaces += tag == kFaceFracture;
      }
      EXPECT_NEAR(sum, v0, 1e-12 * v0);
      // The cross-section appears once per side: a triangle (3 cut edges) or a quad as 2 triangles.
      EXPECT_EQ(fractureFaces, plus == 2 ? 4 : 2);
      ++configurations;
    }
  }
  EXPECT_EQ(configurations, 700);
}

TEST(TetDivision, PlanesThroughAVertexOrAlongAnEdgeStayPositive) {
  const TetMesh one = buildTetMesh(unitTet(), {Tet{0, 1, 2, 3}}, "unit tet").value();
  struct Plane {
    Vec3 point, normal;
    const char* what;
  };
  const Plane planes[] = {
      {Vec3(0, 0, 0), Vec3(1, 1, 1).normalized(), "through vertex 0"},
      {Vec3(1, 0, 0), Vec3(1, -1, 0).normalized(), "through vertex 1 and the opposite edge's middle"},
      {Vec3(0, 0, 0), Vec3(1, -1, 0).normalized(), "along edge 0–3"},
      {Vec3(0, 0, 0.5), Vec3(0, 0, 1), "parallel to a face"},
      {Vec3(0, 0, 0), Vec3(0, 0, 1), "in the plane of a face"},
  };
  for (const Plane& pl : planes) {
    FractureGeometry g;
    g.initialise(one.rest, one.tets, one.boundaryFaces);
    g.cutByPlane(pl.point, pl.normal, {0}, {0, 1, 2, 3}, one.rest, 1e-9);
    double sum = 0;
    for (int p = 0; p < static_cast<int>(g.pieces.size()); ++p) {
      const double v = g.pieceRestVolume(p);
      EXPECT_GT(v, 0) << pl.what;
      sum += v;
    }
    EXPECT_NEAR(sum, 1.0 / 6, 1e-12 / 6) << pl.what;
  }
}

// Corners on the plane (d = 0, fracture nodes a crack reuses): one zero corner gives a tet and a
// pyramid of 2, two give 2 tets; the cross-section (a triangle through the zero corners) is tagged
// once per side and the pieces still fill the tet exactly.
TEST(TetDivision, CornersOnThePlaneAreReusedNotCut) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(0.05, 0.95);
  int configurations = 0;
  for (int code = 0; code < 81; ++code) {  // every corner −, 0 or +
    std::array<int, 4> sign;
    int np = 0, nm = 0, nz = 0;
    for (int k = 0, c = code; k < 4; ++k, c /= 3) {
      sign[k] = c % 3 - 1;
      np += sign[k] > 0, nm += sign[k] < 0, nz += sign[k] == 0;
    }
    if (nz == 0 || np == 0 || nm == 0) continue;
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<Vec3> rest = unitTet();
      rest[2] += Vec3(u(rng), u(rng), u(rng)) * 0.3;
      const double v0 = signedTetVolume(rest[0], rest[1], rest[2], rest[3]);
      std::array<double, 4> d;
      for (int k = 0; k < 4; ++k) d[k] = sign[k] * u(rng);
      std::array<int, 6> cut{};
      int cuts = 0;
      for (int e = 0; e < 6; ++e) {
        const int a = kTetEdge[e][0], b = kTetEdge[e][1];
        cut[e] = -1;
        if (d[a] * d[b] < 0) {
          cut[e] = static_cast<int>(rest.size());
          rest.push_back(rest[a] + d[a] / (d[a] - d[b]) * (rest[b] - rest[a]));
          ++cuts;
        }
      }
      EXPECT_EQ(cuts, nz == 1 ? 2 : 1);
      std::vector<SubTet> out;
      divideTet({0, 1, 2, 3}, {kFaceExterior, kFaceExterior, kFaceExterior, kFaceExterior}, d, cut, rest, out);
      ASSERT_EQ(out.size(), nz == 1 ? 3u : 2u);
      double sum = 0;
      int fractureFaces = 0, plusPieces = 0;
      for (const SubTet& s : out) {
        const double v = signedTetVolume(rest[s.nodes[0]], rest[s.nodes[1]], rest[s.nodes[2]], rest[s.nodes[3]]);
        EXPECT_GT(v, 0);
        sum += v;
        plusPieces += s.side > 0;
        for (int k = 0; k < 4; ++k) {
          if (s.nodes[k] < 4) {
            EXPECT_TRUE(sign[s.nodes[k]] == 0 || sign[s.nodes[k]] == s.side);  // corners keep their side
          }
        }
        for (auto tag : s.faceTag) fractureFaces += tag == kFaceFracture;
      }
      EXPECT_NEAR(sum, v0, 1e-12 * v0);
      EXPECT_EQ(fractureFaces, 2);
      EXPECT_EQ(plusPieces, nz == 2 ? 1 : (np == 1 ? 1 : 2));
      ++configurations;
    }
  }
  EXPECT_EQ(configurations, (24 + 12) * 20);  // 1 zero: 4 × 6 patterns with both signs; 2 zeros: 6 × 2
}
