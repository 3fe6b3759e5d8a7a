#include "surface_vertex_update.h"

#include <algorithm>
#include <limits>

namespace cleave::fracture_detail {

void recordSurfaceVertices(FractureGeometry& g) {
  FractureGeometry::TopologyCache& c = g.topologyCache;
  const size_t vertices = g.vertexNode.size();
  c.vertexHead.assign(vertices, -1);  // a vertex's lowest slot: the first that names it
  for (size_t s = 0; s < 4 * g.cornerVertex.size(); ++s) {
    const int v = g.cornerVertex[s / 4][s % 4];
    if (c.vertexHead[v] < 0) c.vertexHead[v] = static_cast<int>(s);
  }
  c.vertexCount = static_cast<int>(vertices);
  c.numberedAnchor.assign(g.anchor.begin(), g.anchor.end());
  c.numberedPieces = static_cast<int>(g.pieces.size());
}

void updateSurfaceVertices(FractureGeometry& g, Dsu& slots, const std::vector<Vec3>& particleRest,
                           const std::vector<int>& nodes) {
  FractureGeometry::TopologyCache& c = g.topologyCache;
  TopologyScratch& t = g.scratch;
  const int np = static_cast<int>(g.pieces.size()), known = std::min(c.numberedPieces, np);
  // The nodes re-derived: those listed, and the corners of pieces whose anchor changed (a vertex's
  // parent is the nearest anchor of its pieces).
  auto& redo = t.nodeMark;
  redo.assign(g.nodeRest.size(), 0);
  std::vector<int>& at = t.redoNodes;
  at.clear();
  auto list = [&](int n) {
    if (!redo[n]) redo[n] = 1, at.push_back(n);
  };
  for (int n : nodes) list(n);
  for (int p = 0; p < known; ++p)
    if (g.anchor[p] != c.numberedAnchor[p])
      for (int n : g.pieces[p]) list(n);

  // The classes at those nodes: their slots as (head slot, slot), grouped per node (a class holds
  // slots of one node only), and the classes as (head slot, first entry), in head order.
  std::vector<std::pair<int, int>>& slotsAt = t.redoSlots;
  std::vector<std::pair<int, int>>& classes = t.redoClasses;
  slotsAt.clear();
  classes.clear();
  for (int n : at) {
    const size_t first = slotsAt.size();
    for (int q : g.nodePieces[n]) {
      const int s = 4 * q + cornerOf(g.pieces[q], n);
      slotsAt.emplace_back(slots.find(s), s);
    }
    std::sort(slotsAt.begin() + static_cast<std::ptrdiff_t>(first), slotsAt.end());
    for (size_t e = first; e < slotsAt.size(); ++e)
      if (e == first || slotsAt[e].first != slotsAt[e - 1].first) classes.emplace_back(slotsAt[e].first, static_cast<int>(e));
  }
  std::sort(classes.begin(), classes.end());

  // The new numbering merges, by head slot, the kept vertices (old ids ascend with their heads) and
  // the re-derived classes.
  const int oldCount = c.vertexCount;
  g.vertexNode.resize(static_cast<size_t>(oldCount));  // drop the last call's pinch-split copies
  g.vertexParent.resize(static_cast<size_t>(oldCount));
  g.vertexOffset.resize(static_cast<size_t>(oldCount));
  auto& rename = t.rootVertex;  // old id → new id, −1: re-derived
  rename.assign(static_cast<size_t>(oldCount), -1);
  std::vector<int>& node = t.newVertexNode;
  std::vector<int>& parent = t.newVertexParent;
  std::vector<Vec3>& offset = t.newVertexOffset;
  std::vector<int>& head = t.newVertexHead;
  node.clear(), parent.clear(), offset.clear(), head.clear();
  std::vector<int>& classVertex = t.redoVertex;  // per entry of slotsAt: its new vertex
  classVertex.resize(slotsAt.size());
  size_t j = 0;
  auto emitClasses = [&](int below) {  // the re-derived classes with a head slot below `below`
    for (; j < classes.size() && classes[j].first < below; ++j) {
      const int r = classes[j].first, n = g.pieces[r / 4][r % 4];
      const int v = static_cast<int>(node.size());
      int best = -1;
      double bestD = std::numeric_limits<double>::infinity();
      for (size_t e = static_cast<size_t>(classes[j].second); e < slotsAt.size() && slotsAt[e].first == r; ++e) {
        classVertex[e] = v;
        if (n < g.particleCount) continue;
        const int a = g.anchor[slotsAt[e].second / 4];
        const double dd = (particleRest[a] - g.nodeRest[n]).squaredNorm();
        if (dd < bestD || (dd == bestD && a < best)) bestD = dd, best = a;
      }
      if (n < g.particleCount) best = n;
      node.push_back(n);
      parent.push_back(best);
      offset.push_back(g.nodeRest[n] - particleRest[best]);
      head.push_back(r);
    }
  };
  for (int v = 0; v < oldCount; ++v) {
    if (redo[g.vertexNode[v]]) continue;
    emitClasses(c.vertexHead[v]);
    rename[v] = static_cast<int>(node.size());
    node.push_back(g.vertexNode[v]);
    parent.push_back(g.vertexParent[v]);
    offset.push_back(g.vertexOffset[v]);
    head.push_back(c.vertexHead[v]);
  }
  emitClasses(std::numeric_limits<int>::max());

  // Corners: the kept ones renamed, those at the re-derived nodes (every corner of a new or divided
  // piece among them) set from their class.
  g.cornerVertex.resize(static_cast<size_t>(np));
  for (int p = 0; p < known; ++p)
    for (int& v : g.cornerVertex[p]) v = rename[v];
  for (size_t e = 0; e < slotsAt.size(); ++e) {
    const int s = slotsAt[e].second;
    g.cornerVertex[s / 4][s % 4] = classVertex[e];
  }
  g.vertexNode.swap(node);
  g.vertexParent.swap(parent);
  g.vertexOffset.swap(offset);
  c.vertexHead.swap(head);
  c.vertexCount = static_cast<int>(g.vertexNode.size());
  c.numberedAnchor.assign(g.anchor.begin(), g.anchor.end());
  c.numberedPieces = np;
}

}  // namespace cleave::fracture_detail
