// Tetrahedra division: every sign pattern of a plane against one tet gives positive pieces whose
// volumes sum to the tet's; planes through a vertex or along an edge too; neighbours sharing a cut face
// get the same triangles on it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <set>
#include <sstream>
#include <string>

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

// Conforming faces between neighbours: two tets A = (p0 p1 p2 a) and B = (p0 p2 p1 b) share the face
// (p0 p1 p2). For every sign (−, 0, +) of the five corners against the plane (so every choice of cut
// edges, with corners on the plane), every relative order of the ids of the shared face's six possible
// nodes (its corners and the cut nodes of its edges, the other nodes' ids mixed in at random) and
// random corner orders of each tet, the triangles A's pieces have in the shared face are exactly B's
// (and cover it, tagged with the face's tag). A quad split along the other diagonal on one side, or a
// piece dropped, fails here.
TEST(TetDivision, NeighboursSharingACutFaceGetTheSameTrianglesOnIt) {
  // Nodes: corners 0..4 (p0 p1 p2 a b); cut nodes of the shared face's edges 5..7 (p0p1, p1p2, p0p2);
  // of a's edges 8..10 (p0a, p1a, p2a); of b's edges 11..13.
  const Vec3 corner[5] = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0.3, 0.3, 1), Vec3(0.3, 0.3, -1)};
  const int faceEdge[3][2] = {{0, 1}, {1, 2}, {0, 2}};
  auto edgeNode = [&](int u, int v) -> int {  // local node of edge (u, v); u, v corners
    if (u > v) std::swap(u, v);
    for (int e = 0; e < 3; ++e)
      if (faceEdge[e][0] == u && faceEdge[e][1] == v) return 5 + e;
    if (u == 3) return -1;  // a and b share no tet
    return (v == 3 ? 8 : 11) + u;
  };
  // The 12 even permutations of (0 1 2 3): corner orders that keep a tet positively oriented.
  std::vector<std::array<int, 4>> even;
  std::array<int, 4> perm{0, 1, 2, 3};
  do {
    int inversions = 0;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) inversions += perm[i] > perm[j];
    if (inversions % 2 == 0) even.push_back(perm);
  } while (std::next_permutation(perm.begin(), perm.end()));
  ASSERT_EQ(even.size(), 12u);
  const std::array<int, 4> tetA{0, 1, 2, 3}, tetB{0, 2, 1, 4};
  const double faceArea = 0.5;
  std::mt19937 rng(30);
  std::uniform_real_distribution<double> magnitude(0.2, 1.0);
  int pairs = 0, cutFaces = 0;
  for (int code = 0; code < 243; ++code) {
    std::array<int, 5> sign;
    for (int k = 0, c = code; k < 5; ++k, c /= 3) sign[k] = c % 3 - 1;
    std::array<int, 6> faceOrder{0, 1, 2, 3, 4, 5};  // relative order of the ids of local nodes 0, 1, 2, 5, 6, 7
    const int faceLocal[6] = {0, 1, 2, 5, 6, 7};
    do {
      // Ids: a random permutation of 0..13, then the shared face's six nodes given the ids their
      // slots hold, in faceOrder's order.
      std::array<int, 14> id;
      for (int k = 0; k < 14; ++k) id[k] = k;
      std::shuffle(id.begin(), id.end(), rng);
      std::array<int, 6> slots;
      for (int k = 0; k < 6; ++k) slots[k] = id[faceLocal[k]];
      std::sort(slots.begin(), slots.end());
      for (int k = 0; k < 6; ++k) id[faceLocal[k]] = slots[faceOrder[k]];
      // Plane distances and rest positions by id (cut nodes where the plane crosses the edge).
      std::array<double, 5> d;
      for (int k = 0; k < 5; ++k) d[k] = sign[k] * magnitude(rng);
      std::vector<Vec3> rest(14, Vec3::Zero());
      for (int k = 0; k < 5; ++k) rest[id[k]] = corner[k];
      for (int u = 0; u < 5; ++u)
        for (int v = u + 1; v < 5; ++v)
          if (const int n = edgeNode(u, v); n >= 0)
            rest[id[n]] = d[u] * d[v] < 0 ? Vec3(corner[u] + d[u] / (d[u] - d[v]) * (corner[v] - corner[u]))
                                          : Vec3(0.5 * (corner[u] + corner[v]));
      std::set<int> faceNodes;
      for (int n : faceLocal) faceNodes.insert(id[n]);
      // Divides one tet (local corners `t` in corner order `order`); returns the sorted triangles
      // its pieces have in the shared face, and their area, checking each one's tag.
      auto trianglesOnFace = [&](const std::array<int, 4>& t, const std::array<int, 4>& order, double& area) {
        Tet nodes;
        std::array<double, 4> dd;
        std::array<std::uint8_t, 4> tag;
        std::array<int, 4> local;
        for (int k = 0; k < 4; ++k) {
          local[k] = t[order[k]];
          nodes[k] = id[local[k]];
          dd[k] = d[local[k]];
        }
        for (int k = 0; k < 4; ++k) tag[k] = local[k] >= 3 ? kFaceInterior : kFaceExterior;  // opposite the apex: shared
        std::array<int, 6> cut;
        for (int e = 0; e < 6; ++e) cut[e] = id[edgeNode(local[kTetEdge[e][0]], local[kTetEdge[e][1]])];
        std::vector<SubTet> out;
        bool divided = false;
        for (int k = 0; k < 4; ++k)
          for (int l = 0; l < 4; ++l) divided = divided || (dd[k] > 0 && dd[l] < 0);
        if (divided) {
          divideTet(nodes, tag, dd, cut, rest, out);
          EXPECT_FALSE(out.empty());
        } else {
          out.push_back(SubTet{nodes, tag, 1});
        }
        std::multiset<std::array<int, 3>> triangles;
        area = 0;
        for (const SubTet& s : out) {
          for (int f = 0; f < 4; ++f) {
            std::array<int, 3> tri{s.nodes[kTetFace[f][0]], s.nodes[kTetFace[f][1]], s.nodes[kTetFace[f][2]]};
            if (!faceNodes.count(tri[0]) || !faceNodes.count(tri[1]) || !faceNodes.count(tri[2])) continue;
            EXPECT_EQ(s.faceTag[f], kFaceInterior) << "a triangle in the shared face lost the face's tag";
            area += 0.5 * (rest[tri[1]] - rest[tri[0]]).cross(rest[tri[2]] - rest[tri[0]]).norm();
            std::sort(tri.begin(), tri.end());
            triangles.insert(tri);
          }
        }
        return triangles;
      };
      const auto& orderA = even[std::size_t(rng() % 12)];
      const auto& orderB = even[std::size_t(rng() % 12)];
      double areaA = 0, areaB = 0;
      const auto a = trianglesOnFace(tetA, orderA, areaA);
      const auto b = trianglesOnFace(tetB, orderB, areaB);
      auto describe = [&] {
        std::ostringstream s;
        s << "signs";
        for (int k = 0; k < 5; ++k) s << ' ' << sign[k];
        s << ", face node ids";
        for (int n : faceLocal) s << ' ' << id[n];
        s << ": A has " << a.size() << " triangles on the face, B " << b.size();
        return s.str();
      };
      ASSERT_TRUE(a == b) << describe();
      ASSERT_NEAR(areaA, faceArea, 1e-12) << describe();
      ASSERT_NEAR(areaB, faceArea, 1e-12) << describe();
      ++pairs;
      cutFaces += a.size() > 1;
    } while (std::next_permutation(faceOrder.begin(), faceOrder.end()));
  }
  EXPECT_EQ(pairs, 243 * 720);
  std::printf("[conforming] %d neighbour pairs, %d with the shared face divided\n", pairs, cutFaces);
  EXPECT_GT(cutFaces, pairs / 3);
}
