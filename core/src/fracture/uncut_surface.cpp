#include "uncut_surface.h"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <utility>

#include "tet_division.h"

namespace cleave {

namespace {

int cornerOf(const Tet& t, int node) {
  for (int k = 0; k < 4; ++k)
    if (t[k] == node) return k;
  return -1;
}

// The tets around node n (mesh.vertexTets, ascending) fall into fans: classes joined through the faces
// they share that contain n. rebuildTopology glues every shared face of an uncut mesh, so each fan is
// one class of corner slots, i.e. one surface vertex. Writes for each tet around n the list position
// of the lowest tet of its fan into `fan`; returns the number of fans.
struct FanScratch {
  std::vector<std::array<int, 3>> faces;  // (lower other node, higher other node, list position)
  std::vector<int> fan;
};
int fansAround(const TetMesh& mesh, int n, FanScratch& s) {
  const int b = mesh.vertexTetOffsets[n], m = mesh.vertexTetOffsets[n + 1] - b;
  s.fan.resize(m);
  std::iota(s.fan.begin(), s.fan.end(), 0);
  s.faces.clear();
  for (int j = 0; j < m; ++j) {
    const Tet& tet = mesh.tets[mesh.vertexTets[b + j]];
    const int k = cornerOf(tet, n);
    for (int f = 0; f < 4; ++f) {
      if (f == k) continue;  // the face opposite n does not contain it
      int other[2], o = 0;
      for (int c : kTetFace[f])
        if (c != k) other[o++] = tet[c];
      s.faces.push_back({std::min(other[0], other[1]), std::max(other[0], other[1]), j});
    }
  }
  std::sort(s.faces.begin(), s.faces.end());
  auto find = [&](int j) {
    while (s.fan[j] != j) j = s.fan[j] = s.fan[s.fan[j]];
    return j;
  };
  for (size_t i = 1; i < s.faces.size(); ++i)
    if (s.faces[i][0] == s.faces[i - 1][0] && s.faces[i][1] == s.faces[i - 1][1]) {
      const int x = find(s.faces[i][2]), y = find(s.faces[i - 1][2]);
      if (x != y) s.fan[std::max(x, y)] = std::min(x, y);  // the root is the lowest position
    }
  int fans = 0;
  for (int j = 0; j < m; ++j) {
    s.fan[j] = find(j);
    fans += s.fan[j] == j;
  }
  return fans;
}

}  // namespace

void buildUncutSurface(const TetMesh& mesh, FractureGeometry& g) {
  const int nv = mesh.vertexCount();
  g.particleCount = nv;
  // A fan's surface vertex is numbered where rebuildTopology meets its first corner slot scanning
  // pieces (= tets) and their corners in order: slot 4·(lowest tet of the fan) + corner of n in it.
  // Nodes with one fan (all but non-manifold ones) need no per-tet record.
  std::vector<std::pair<std::int64_t, int>> firstSlot;  // (slot, node) per fan
  firstSlot.reserve(nv);
  std::vector<int> multiStart(nv, -1);  // nodes with several fans: start of their per-tet fan slots
  std::vector<std::int64_t> multiSlot;
  FanScratch scratch;
  for (int n = 0; n < nv; ++n) {
    const int b = mesh.vertexTetOffsets[n], m = mesh.vertexTetOffsets[n + 1] - b;
    const int fans = fansAround(mesh, n, scratch);
    auto slotOf = [&](int j) {
      const int t = mesh.vertexTets[b + j];
      return 4 * static_cast<std::int64_t>(t) + cornerOf(mesh.tets[t], n);
    };
    for (int j = 0; j < m; ++j)
      if (scratch.fan[j] == j) firstSlot.emplace_back(slotOf(j), n);
    if (fans > 1) {
      multiStart[n] = static_cast<int>(multiSlot.size());
      for (int j = 0; j < m; ++j) multiSlot.push_back(slotOf(scratch.fan[j]));
    }
  }
  std::sort(firstSlot.begin(), firstSlot.end());
  const int vertexCount = static_cast<int>(firstSlot.size());
  std::vector<int> nodeVertex(nv, -1);  // the vertex of a one-fan node
  g.vertexNode.resize(vertexCount);
  g.vertexParent.resize(vertexCount);
  g.vertexOffset.resize(vertexCount);
  for (int v = 0; v < vertexCount; ++v) {
    const int n = firstSlot[v].second;
    g.vertexNode[v] = n;
    g.vertexParent[v] = n;                        // every node of an uncut mesh is a particle
    g.vertexOffset[v] = mesh.rest[n] - mesh.rest[n];  // as rebuildTopology: node rest − parent rest
    if (multiStart[n] < 0) nodeVertex[n] = v;
  }
  auto slotVertex = [&](int t, int k) {
    const int n = mesh.tets[t][k];
    if (multiStart[n] < 0) return nodeVertex[n];
    const auto b = mesh.vertexTets.begin() + mesh.vertexTetOffsets[n];
    const int j = static_cast<int>(std::lower_bound(b, mesh.vertexTets.begin() + mesh.vertexTetOffsets[n + 1], t) - b);
    const std::int64_t slot = multiSlot[multiStart[n] + j];
    return static_cast<int>(std::lower_bound(firstSlot.begin(), firstSlot.end(), std::make_pair(slot, n)) -
                            firstSlot.begin());
  };

  // Fragments: tets joined through faces, i.e. through shared fans; numbered by their lowest tet.
  std::vector<int> parent(vertexCount);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (int t = 0; t < mesh.tetCount(); ++t) {
    const int a = find(slotVertex(t, 0));
    for (int k = 1; k < 4; ++k)
      if (const int r = find(slotVertex(t, k)); r != a) parent[std::max(a, r)] = std::min(a, r);
  }
  std::vector<int> rootFragment(vertexCount, -1);
  g.fragmentCount = 0;
  for (int t = 0; t < mesh.tetCount(); ++t)
    if (int& f = rootFragment[find(slotVertex(t, 0))]; f < 0) f = g.fragmentCount++;

  // Surface: the faces no other tet shares (the mesh's boundary faces), in piece-face order, each
  // with the corners' surface vertices in the tet's own face order.
  std::vector<std::int64_t> faces;  // 4·tet + face
  faces.reserve(mesh.boundaryFaces.size());
  for (const Tri& bf : mesh.boundaryFaces) {
    const int a = bf[0];
    for (int e = mesh.vertexTetOffsets[a]; e < mesh.vertexTetOffsets[a + 1]; ++e) {
      const int t = mesh.vertexTets[e];
      const Tet& tet = mesh.tets[t];
      const int kb = cornerOf(tet, bf[1]), kc = cornerOf(tet, bf[2]);
      if (kb < 0 || kc < 0) continue;
      faces.push_back(4 * static_cast<std::int64_t>(t) + (6 - cornerOf(tet, a) - kb - kc));  // the corner not on it
      break;
    }
  }
  std::sort(faces.begin(), faces.end());
  g.surfaceTriangles.resize(faces.size());
  g.surfaceKind.assign(faces.size(), SurfaceFaceKind::Exterior);
  g.surfaceFragment.resize(faces.size());
  for (size_t i = 0; i < faces.size(); ++i) {
    const int t = static_cast<int>(faces[i] / 4), f = static_cast<int>(faces[i] % 4);
    for (int c = 0; c < 3; ++c) g.surfaceTriangles[i][c] = slotVertex(t, kTetFace[f][c]);
    g.surfaceFragment[i] = rootFragment[find(slotVertex(t, 0))];
  }
}

}  // namespace cleave
