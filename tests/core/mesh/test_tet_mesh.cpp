// TetMesh topology: the adjacency buildTetMesh derives (edges, neighbours, tets around each vertex,
// boundary faces) is what its definition says, computed here the direct way (sorting every tet's
// directed edges and faces); a face held by three tets is refused by name.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "cleave/mesh_generators.h"
#include "cleave/tet_mesh.h"

using namespace cleave;

namespace {

void expectTopologyAsDefined(const TetMesh& m, const char* what) {
  const int n = m.vertexCount();
  std::vector<std::pair<int, int>> dir, vt;
  for (int t = 0; t < m.tetCount(); ++t)
    for (int i = 0; i < 4; ++i) {
      vt.emplace_back(m.tets[t][i], t);
      for (int j = 0; j < 4; ++j)
        if (i != j) dir.emplace_back(m.tets[t][i], m.tets[t][j]);
    }
  std::sort(dir.begin(), dir.end());
  dir.erase(std::unique(dir.begin(), dir.end()), dir.end());
  std::sort(vt.begin(), vt.end());
  std::vector<int> nOff(n + 1, 0), nb, tOff(n + 1, 0), vtets;
  std::vector<Edge> edges;
  for (const auto& [a, b] : dir) {
    ++nOff[a + 1];
    nb.push_back(b);
    if (a < b) edges.push_back({a, b});
  }
  for (const auto& [v, t] : vt) ++tOff[v + 1], vtets.push_back(t);
  for (int v = 0; v < n; ++v) nOff[v + 1] += nOff[v], tOff[v + 1] += tOff[v];
  EXPECT_EQ(m.neighborOffsets, nOff) << what;
  EXPECT_EQ(m.neighbors, nb) << what;
  EXPECT_EQ(m.edges, edges) << what;
  EXPECT_EQ(m.vertexTetOffsets, tOff) << what;
  EXPECT_EQ(m.vertexTets, vtets) << what;
  // Boundary: oriented faces whose corner set appears once among all tets' faces.
  std::vector<std::pair<std::array<int, 3>, Tri>> faces;
  for (const Tet& t : m.tets)
    for (const Tri& f : {Tri{t[1], t[2], t[3]}, Tri{t[0], t[3], t[2]}, Tri{t[0], t[1], t[3]}, Tri{t[0], t[2], t[1]}}) {
      std::array<int, 3> key = f;
      std::sort(key.begin(), key.end());
      faces.push_back({key, f});
    }
  std::sort(faces.begin(), faces.end());
  std::vector<Tri> boundary;
  for (size_t i = 0; i < faces.size(); ++i) {
    const bool before = i > 0 && faces[i - 1].first == faces[i].first;
    const bool after = i + 1 < faces.size() && faces[i + 1].first == faces[i].first;
    if (!before && !after) boundary.push_back(faces[i].second);
  }
  std::sort(boundary.begin(), boundary.end());
  EXPECT_EQ(m.boundaryFaces, boundary) << what;
  EXPECT_TRUE(isClosedManifold(m.boundaryFaces)) << what;
}

}  // namespace

TEST(TetMesh, AdjacencyIsWhatItsDefinitionSays) {
  expectTopologyAsDefined(makeBox(Vec3(2, 1, 1), Eigen::Vector3i(6, 3, 4)).value(), "box");
  expectTopologyAsDefined(makeSphere(0.5, 0.1).value(), "sphere");
  expectTopologyAsDefined(makePaperDumbbell().value(), "paper dumbbell");
  // The same box with its tets shuffled and their corners rotated (orders the lattice never gives).
  TetMesh box = makeBox(Vec3(1, 1, 1), Eigen::Vector3i(3, 3, 3)).value();
  std::mt19937 rng(7);
  std::shuffle(box.tets.begin(), box.tets.end(), rng);
  for (Tet& t : box.tets) std::rotate(t.begin(), t.begin() + (rng() % 4), t.end());
  expectTopologyAsDefined(buildTetMesh(box.rest, box.tets, "shuffled box").value(), "shuffled box");
}

TEST(TetMesh, AFaceHeldByThreeTetsIsRefusedByName) {
  const std::vector<Vec3> v = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(0, 0, -1), Vec3(0.1, 0.1, 2)};
  const auto r = buildTetMesh(v, {{0, 1, 2, 3}, {0, 1, 2, 4}, {0, 1, 2, 5}}, "stack");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error(), "stack: face (0, 1, 2) is shared by 3 tets (overlapping or duplicated tets)");
}
