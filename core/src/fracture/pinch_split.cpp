#include "pinch_split.h"

#include <algorithm>
#include <utility>

#include "fracture_topology_util.h"

namespace cleave::fracture_detail {

namespace {

// The face of piece q other than h that holds both nodes u and w (a tet has two such faces).
int otherEdgeFace(const Tet& q, int h, int u, int w) {
  for (int k = 0; k < 4; ++k)
    if (k != h && q[k] != u && q[k] != w) return k;
  return h;
}

// The surface vertex of the corner of `piece` at `node` (before any split).
int cornerVertexOf(const FractureGeometry& g, int piece, int node) { return g.cornerVertex[piece][cornerOf(g.pieces[piece], node)]; }

}  // namespace

int splitPinchedVertices(FractureGeometry& g, std::span<const std::uint8_t> emitted,
                         const std::vector<size_t>& pinchedFaces) {
  g.splitCorners.clear();
  if (pinchedFaces.empty()) return 0;
  std::vector<int> vertices;
  for (size_t i : pinchedFaces)
    for (int c : kTetFace[i % 4]) vertices.push_back(g.cornerVertex[i / 4][c]);
  std::sort(vertices.begin(), vertices.end());
  vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());

  // The face reached from emitted face (p, h) by turning about its edge (u, w) out of p: the first face
  // entering a piece whose slots at u and w are those of p (the same two surface vertices), crossing the
  // body's boundary from one end of the edge's fan of pieces to the other. −1 if none (not expected).
  const auto sheetNeighbour = [&](int p, int h, int u, int w) -> long {
    const int vu = cornerVertexOf(g, p, u), vw = cornerVertexOf(g, p, w);
    const auto inside = [&](int q) { return cornerVertexOf(g, q, u) == vu && cornerVertexOf(g, q, w) == vw; };
    int q = p, f = h;
    const size_t limit = 2 * g.nodePieces[u].size() + 4;  // pieces around the edge, each entered once
    for (size_t step = 0; step < limit; ++step) {
      int n = g.faceNeighbour[q][f];
      if (n < 0) {  // out through the boundary: back in at the other boundary face of the edge's fan
        int r = q, k = otherEdgeFace(g.pieces[q], f, u, w);
        for (size_t s = 0; s < limit && g.faceNeighbour[r][k] >= 0; ++s) {
          const int m = g.faceNeighbour[r][k];
          r = m / 4;
          k = otherEdgeFace(g.pieces[r], m % 4, u, w);
        }
        if (g.faceNeighbour[r][k] >= 0) return -1;
        n = 4 * r + k;
      }
      q = n / 4, f = n % 4;
      if (inside(q)) return emitted[static_cast<size_t>(n)] ? n : -1;
      f = otherEdgeFace(g.pieces[q], f, u, w);
    }
    return -1;
  };

  const size_t unsplitCount = g.vertexNode.size();
  std::vector<size_t> around, all;
  std::vector<int> parent;
  const auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (int v : vertices) {
    const int u = g.vertexNode[v];
    around.clear();  // the emitted faces at v, ascending
    for (int q : g.nodePieces[u]) {
      const int cu = cornerOf(g.pieces[q], u);
      if (g.cornerVertex[q][cu] != v) continue;
      for (int f = 0; f < 4; ++f)
        if (f != cu && emitted[4 * static_cast<size_t>(q) + f]) around.push_back(4 * static_cast<size_t>(q) + f);
    }
    all.insert(all.end(), around.begin(), around.end());
    parent.resize(around.size());
    for (size_t j = 0; j < around.size(); ++j) parent[j] = static_cast<int>(j);
    for (size_t j = 0; j < around.size(); ++j) {
      const int p = static_cast<int>(around[j] / 4), h = static_cast<int>(around[j] % 4);
      for (int c : kTetFace[h]) {
        const int w = g.pieces[p][c];
        if (w == u) continue;
        const long n = sheetNeighbour(p, h, u, w);
        const auto it = std::lower_bound(around.begin(), around.end(), static_cast<size_t>(n));
        if (n < 0 || it == around.end() || *it != static_cast<size_t>(n)) continue;
        const int a = find(static_cast<int>(j)), b = find(static_cast<int>(it - around.begin()));
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
      }
    }
    // The set holding the lowest face keeps v; each other set (by its lowest face) takes a new vertex.
    std::vector<int> copyOf(around.size(), -1);
    for (size_t j = 0; j < around.size(); ++j) {
      const int r = find(static_cast<int>(j));
      if (r == 0) continue;
      if (copyOf[r] < 0) {
        copyOf[r] = static_cast<int>(g.vertexNode.size());
        g.vertexNode.push_back(u);
        g.vertexParent.push_back(g.vertexParent[v]);
        g.vertexOffset.push_back(g.vertexOffset[v]);
      }
      const int p = static_cast<int>(around[j] / 4), h = static_cast<int>(around[j] % 4);
      for (int k = 0; k < 3; ++k)
        if (g.pieces[p][kTetFace[h][k]] == u) g.splitCorners.emplace_back(3 * around[j] + k, copyOf[r]);
    }
  }
  std::sort(g.splitCorners.begin(), g.splitCorners.end());

  // What is left open around the vertices split (or found whole): a directed edge at one of them used
  // twice, or without its reverse. Every face at such a vertex, or at a copy of it, was gathered.
  std::vector<std::uint8_t> atSplit(g.vertexNode.size(), 0);
  for (int v : vertices) atSplit[v] = 1;
  for (size_t v = unsplitCount; v < g.vertexNode.size(); ++v) atSplit[v] = 1;
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  std::vector<std::pair<std::pair<int, int>, size_t>> directed;
  for (size_t i : all) {
    const Tri t = surfaceFaceVertices(g, i);
    for (int k = 0; k < 3; ++k) directed.push_back({{t[k], t[(k + 1) % 3]}, i});
  }
  std::sort(directed.begin(), directed.end());
  std::vector<size_t> left;
  for (size_t j = 0; j < directed.size(); ++j) {
    const auto& [a, b] = directed[j].first;
    if (!atSplit[a] && !atSplit[b]) continue;
    const bool twice = (j > 0 && directed[j - 1].first == directed[j].first) ||
                       (j + 1 < directed.size() && directed[j + 1].first == directed[j].first);
    const auto reverse = std::lower_bound(directed.begin(), directed.end(), std::make_pair(std::make_pair(b, a), size_t{0}));
    if (twice || reverse == directed.end() || reverse->first != std::make_pair(b, a)) left.push_back(directed[j].second);
  }
  std::sort(left.begin(), left.end());
  return static_cast<int>(std::unique(left.begin(), left.end()) - left.begin());
}

}  // namespace cleave::fracture_detail
