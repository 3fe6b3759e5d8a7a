// Test helper: a tet mesh is valid when every tet is positive and its boundary is a closed 2-manifold.
#pragma once

#include <gtest/gtest.h>

#include <map>
#include <vector>

#include "cleave/body.h"
#include "cleave/surface_mesh.h"
#include "cleave/tet_mesh.h"

namespace cleave {

// Every tet positive and the boundary a closed 2-manifold, also at vertices (one fan per boundary vertex).
inline void expectValid(const TetMesh& m) {
  for (int t = 0; t < m.tetCount(); ++t) {
    const Tet& tet = m.tets[t];
    ASSERT_GT(signedTetVolume(m.rest[tet[0]], m.rest[tet[1]], m.rest[tet[2]], m.rest[tet[3]]), 0) << "tet " << t;
  }
  EXPECT_TRUE(isClosedManifold(m.boundaryFaces));
  // Vertex manifoldness: the link edges (b→c of each boundary face (v, b, c)) around v form one cycle.
  std::vector<std::map<int, int>> next(m.rest.size());
  for (const Tri& f : m.boundaryFaces)
    for (int k = 0; k < 3; ++k) next[f[k]][f[(k + 1) % 3]] = f[(k + 2) % 3];
  for (size_t v = 0; v < next.size(); ++v) {
    if (next[v].empty()) continue;
    const int start = next[v].begin()->first;
    int at = start;
    size_t steps = 0;
    do {
      const auto it = next[v].find(at);
      at = it == next[v].end() ? -1 : it->second;
      ++steps;
    } while (at >= 0 && at != start && steps <= next[v].size());
    EXPECT_EQ(steps, next[v].size()) << "non-manifold boundary vertex " << v;
    if (steps != next[v].size()) return;
  }
  // The boundary encloses the tets: its volume equals the tets' volume.
  EXPECT_NEAR(enclosedVolume(boundarySurface(m)), totalRestVolume(m), 1e-9 * totalRestVolume(m));
}

// A body's surface is closed per fragment: every fragment id in range and holding triangles, and each
// fragment's triangles a closed 2-manifold (what BodySurface promises).
inline void expectClosedFragments(const BodySurface& s) {
  ASSERT_GE(s.fragmentCount, 1);
  ASSERT_EQ(s.triangleFragment.size(), s.triangles.size());
  std::vector<std::vector<Tri>> perFragment(static_cast<std::size_t>(s.fragmentCount));
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    ASSERT_GE(s.triangleFragment[t], 0);
    ASSERT_LT(s.triangleFragment[t], s.fragmentCount);
    perFragment[static_cast<std::size_t>(s.triangleFragment[t])].push_back(s.triangles[t]);
  }
  for (int f = 0; f < s.fragmentCount; ++f) {
    EXPECT_FALSE(perFragment[static_cast<std::size_t>(f)].empty()) << "fragment " << f << " has no triangles";
    EXPECT_TRUE(isClosedManifold(perFragment[static_cast<std::size_t>(f)])) << "fragment " << f << " is not closed";
  }
}

}  // namespace cleave
