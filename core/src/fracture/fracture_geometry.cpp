#include "fracture_geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <span>

#include "cleave/tet_mesh.h"
#include "fracture_topology_util.h"
#include "pinch_split.h"
#include "surface_vertex_update.h"

namespace cleave {

namespace {

using namespace fracture_detail;  // the topology steps shared with the from-scratch reference

void eraseValue(std::vector<int>& v, int x) {
  auto it = std::lower_bound(v.begin(), v.end(), x);
  if (it != v.end() && *it == x) v.erase(it);
}
void insertValue(std::vector<int>& v, int x) { v.insert(std::lower_bound(v.begin(), v.end(), x), x); }

// Faces sharing a node triple are paired in (piece, face) order; conforming division gives at most two.
void pairFaces(const std::vector<std::pair<std::array<int, 3>, int>>& sorted, std::vector<std::array<int, 4>>& neighbour) {
  for (size_t i = 0; i < sorted.size();) {
    size_t j = i + 1;
    while (j < sorted.size() && sorted[j].first == sorted[i].first) ++j;
    for (size_t a = i; a < j; ++a) neighbour[sorted[a].second / 4][sorted[a].second % 4] = -1;
    for (size_t a = i; a + 1 < j; a += 2) {
      neighbour[sorted[a].second / 4][sorted[a].second % 4] = sorted[a + 1].second;
      neighbour[sorted[a + 1].second / 4][sorted[a + 1].second % 4] = sorted[a].second;
    }
    i = j;
  }
}

// The pieces using all three nodes a, b, c (ascending) into `abc`: those around the node with the
// fewest pieces that hold the other two (nodePieces lists are ascending).
void piecesSharingFace(const std::vector<std::vector<int>>& nodePieces, const std::vector<Tet>& pieces, int a, int b,
                       int c, std::vector<int>& abc) {
  abc.clear();
  if (nodePieces[b].size() < nodePieces[a].size()) std::swap(a, b);
  if (nodePieces[c].size() < nodePieces[a].size()) std::swap(a, c);
  for (int q : nodePieces[a])
    if (holdsNode(pieces[q], b) && holdsNode(pieces[q], c)) abc.push_back(q);
}

}  // namespace

void FractureGeometry::initialise(const std::vector<Vec3>& rest, const std::vector<Tet>& tets,
                                  const std::vector<Tri>& boundary) {
  particleCount = static_cast<int>(rest.size());
  nodeRest = rest;
  pieces = tets;
  origin.resize(tets.size());
  anchor.resize(tets.size());
  faceTag.resize(tets.size());
  originPieces.assign(tets.size(), {});
  nodePieces.assign(rest.size(), {});
  pieceFragment.clear();  // numbered afresh by rebuildTopology
  std::vector<std::array<int, 3>> bkeys;
  bkeys.reserve(boundary.size());
  for (const Tri& f : boundary) bkeys.push_back(sortedTriple(f[0], f[1], f[2]));
  std::sort(bkeys.begin(), bkeys.end());
  for (size_t t = 0; t < tets.size(); ++t) {
    const int ti = static_cast<int>(t);
    origin[t] = ti;
    anchor[t] = tets[t][0];
    originPieces[t] = {ti};
    for (int k = 0; k < 4; ++k) {
      nodePieces[tets[t][k]].push_back(ti);
      const auto key = sortedTriple(tets[t][kTetFace[k][0]], tets[t][kTetFace[k][1]], tets[t][kTetFace[k][2]]);
      faceTag[t][k] = std::binary_search(bkeys.begin(), bkeys.end(), key) ? kFaceExterior : kFaceInterior;
    }
  }
  cutCount = 0;
  rebuildAdjacency(static_cast<int>(tets.size()));
}

void FractureGeometry::rebuildAdjacency(int originalTetCount) {
  topologyCache = TopologyCache{};
  nodePieces.assign(nodeRest.size(), {});
  originPieces.assign(originalTetCount, {});
  for (int p = 0; p < static_cast<int>(pieces.size()); ++p) {
    for (int n : pieces[p]) nodePieces[n].push_back(p);  // ascending: p increases
    originPieces[origin[p]].push_back(p);
  }
  std::vector<std::pair<std::array<int, 3>, int>> faces;
  faces.reserve(pieces.size() * 4);
  for (int p = 0; p < static_cast<int>(pieces.size()); ++p)
    for (int f = 0; f < 4; ++f)
      faces.push_back({sortedTriple(pieces[p][kTetFace[f][0]], pieces[p][kTetFace[f][1]], pieces[p][kTetFace[f][2]]), 4 * p + f});
  std::sort(faces.begin(), faces.end());
  faceNeighbour.assign(pieces.size(), {-1, -1, -1, -1});
  pairFaces(faces, faceNeighbour);
}

void FractureGeometry::updateFaceNeighbours(const std::vector<int>& touched) {
  faceNeighbour.resize(pieces.size(), {-1, -1, -1, -1});
  // Pairing a face pairs every face with its node triple: a touched piece's face already paired from
  // its neighbour's side is skipped (the same faces, so the same pairing).
  auto& isTouched = scratch.pieceMark;
  auto& position = scratch.piecePosition;
  isTouched.assign(pieces.size(), 0);
  position.resize(pieces.size());
  for (size_t j = 0; j < touched.size(); ++j) {
    isTouched[touched[j]] = 1;
    position[touched[j]] = static_cast<int>(j);
  }
  std::vector<std::uint8_t> paired(4 * touched.size(), 0);
  std::vector<std::pair<std::array<int, 3>, int>> sharing;
  std::vector<int> abc;
  for (size_t j = 0; j < touched.size(); ++j) {
    const int p = touched[j];
    for (int f = 0; f < 4; ++f) {
      if (paired[4 * j + f]) continue;
      const int a = pieces[p][kTetFace[f][0]], b = pieces[p][kTetFace[f][1]], c = pieces[p][kTetFace[f][2]];
      piecesSharingFace(nodePieces, pieces, a, b, c, abc);
      sharing.clear();
      const auto key = sortedTriple(a, b, c);
      for (int q : abc)  // ascending
        for (int g = 0; g < 4; ++g)
          if (sortedTriple(pieces[q][kTetFace[g][0]], pieces[q][kTetFace[g][1]], pieces[q][kTetFace[g][2]]) == key)
            sharing.push_back({key, 4 * q + g});
      pairFaces(sharing, faceNeighbour);
      for (const auto& [k, face] : sharing)
        if (isTouched[face / 4]) paired[4 * static_cast<size_t>(position[face / 4]) + face % 4] = 1;
    }
  }
}

void FractureGeometry::reserveGrowth(double headroom) {
  const auto room = [headroom](size_t n) { return static_cast<size_t>(std::ceil(headroom * static_cast<double>(n))); };
  // resize writes every new element (its pages are touched); the resize back keeps contents and capacity.
  const auto grow = [](auto& v, size_t n) {
    const size_t keep = v.size();
    if (n <= keep) return;
    v.resize(n);
    v.resize(keep);
  };
  const size_t np = room(pieces.size()), nf = 4 * np, nn = room(nodeRest.size());
  grow(pieces, np);
  grow(faceTag, np);
  grow(origin, np);
  grow(anchor, np);
  grow(faceNeighbour, np);
  grow(pieceFragment, np);
  grow(cornerVertex, np);
  grow(nodeRest, nn);
  grow(nodePieces, nn);
  grow(vertexNode, room(vertexNode.size()));
  grow(vertexParent, room(vertexParent.size()));
  grow(vertexOffset, room(vertexOffset.size()));
  grow(surfaceTriangles, room(surfaceTriangles.size()));
  grow(surfaceKind, room(surfaceKind.size()));
  grow(surfaceFragment, room(surfaceFragment.size()));
  TopologyCache& c = topologyCache;
  grow(c.closed, nf);
  grow(c.slotClass, nf);
  grow(c.emitted, nf);
  grow(c.edgeShared, 3 * nf);
  grow(c.pinched, nf);
  grow(c.raw.lists.glued, 2 * np);
  grow(c.raw.lists.open, room(c.raw.lists.open.size()));
  grow(c.raw.lists.openApart, room(c.raw.lists.openApart.size()));
  grow(c.raw.lists.single, room(surfaceTriangles.size()));
  grow(c.raw.anchor, np);
  grow(c.hasParticle, np);
  TopologyScratch& t = scratch;
  for (auto* v : {&t.closed, &t.faceLogged}) grow(*v, nf);
  for (auto* v : {&t.hasParticle, &t.rootHasParticle, &t.pieceMark}) grow(*v, np);
  for (auto* v : {&t.candidatePair, &t.rootVertex}) grow(*v, nf);
  grow(t.faceMark, nf);
  for (auto* v : {&t.joined, &t.adopt, &t.fragments, &t.rootFragment, &t.piecePosition}) grow(*v, np);
  grow(t.previousFragment, np);
  grow(t.parentDistance, room(vertexNode.size()));
  grow(t.nodeDistance, nn);
  grow(t.nodeKnown, nn);
  grow(t.nodeMark, nn);
  grow(t.nodeLogged, nn);
  grow(t.pairs.glued, 2 * np);  // about two closed pairs per piece
  grow(t.pairs.single, room(surfaceTriangles.size()));
}

double FractureGeometry::pieceRestVolume(int p) const {
  const Tet& t = pieces[p];
  return signedTetVolume(nodeRest[t[0]], nodeRest[t[1]], nodeRest[t[2]], nodeRest[t[3]]);
}

int FractureGeometry::cutByPlane(const Vec3& point, const Vec3& normal, const std::vector<int>& seedTets,
                                 const std::vector<int>& sideParticles, const std::vector<Vec3>& particleRest,
                                 double snapDistance, double reuseDistance, int piecesPerTet, std::vector<int>* keptWhole) {
  if (keptWhole) keptWhole->clear();
  const double onPlane = std::max(snapDistance, reuseDistance);
  // Signed distance. A particle within snapDistance of the plane counts as on its + side (simulation
  // of simplicity; cluster splitting sorts particles by the same rule). A fracture node (massless)
  // within reuseDistance lies on the plane (0): edges at it are not cut again and the crack passes
  // through it (§5.2: reuse existing fracture-surface vertices), so a crack snapped through an
  // existing vertex (§5.1) makes no near-coincident nodes and no zero-volume slivers whose
  // orientation is rounding noise.
  auto dist = [&](const Vec3& x) {
    const double d = (x - point).dot(normal);
    return d > -snapDistance && d < snapDistance ? std::max(d, snapDistance) : d;
  };
  std::vector<double>& d = scratch.nodeDistance;
  PageArray<std::uint8_t>& known = scratch.nodeKnown;
  d.assign(nodeRest.size(), std::numeric_limits<double>::quiet_NaN());
  known.assign(nodeRest.size(), 0);
  auto nodeDist = [&](int n) {
    if (!known[n]) {
      if (n < particleCount) {
        d[n] = dist(nodeRest[n]);
      } else {
        const double dn = (nodeRest[n] - point).dot(normal);
        d[n] = std::abs(dn) < onPlane ? 0.0 : dn;
      }
      known[n] = 1;
    }
    return d[n];
  };
  auto opposite = [](double a, double b) { return (a > 0 && b < 0) || (a < 0 && b > 0); };
  auto straddles = [&](int p) {
    bool pos = false, neg = false;
    for (int n : pieces[p]) {
      const double dn = nodeDist(n);
      pos |= dn > 0;
      neg |= dn < 0;
    }
    return pos && neg;
  };

  // Pieces to divide: the seeds' pieces crossing the plane. Pieces outside the seeds that share a
  // cut edge are closed off (conforming refinement, no crack), so a crack stays a local patch.
  std::vector<int> queue, whole;
  if (piecesPerTet > 0) {
    // Pieces per tet bounded: a crossed piece whose tet already holds piecesPerTet pieces is not cut
    // again. The crack passes through its fracture nodes instead (§5.2's reuse, widened): the nodes of
    // its side without particles (the one nearer the plane if both qualify) are put on the plane. A
    // node's distance is shared by every piece holding it, so faces stay conforming; putting a node on
    // the plane never makes another piece cross it. Particles keep their side (the clusters' split).
    for (int t : seedTets)
      for (int p : originPieces[t]) {
        if (originPieces[t].size() < static_cast<size_t>(piecesPerTet) || !straddles(p)) continue;
        double far[2] = {0, 0};  // per side (+, −): the largest distance of its nodes
        bool particle[2] = {false, false};
        for (int n : pieces[p]) {
          const double dn = nodeDist(n);
          if (dn == 0) continue;
          const int side = dn > 0 ? 0 : 1;
          far[side] = std::max(far[side], std::abs(dn));
          particle[side] |= n < particleCount;
        }
        if (particle[0] && particle[1]) continue;  // a first cut of an original edge: divided
        const int side = particle[0] ? 1 : particle[1] ? 0 : (far[0] < far[1] ? 0 : 1);  // the side put on it
        for (int n : pieces[p])
          if (d[n] != 0 && (d[n] > 0) == (side == 0)) d[n] = 0;
        if (keptWhole) keptWhole->push_back(p);
        // A piece without particles follows, as a divided one would, a particle on the side it stays on.
        if (!particle[0] && !particle[1] && (dist(particleRest[anchor[p]]) > 0) != (side == 1)) {
          const Tet& nodes = pieces[p];
          const Vec3 centroid = (nodeRest[nodes[0]] + nodeRest[nodes[1]] + nodeRest[nodes[2]] + nodeRest[nodes[3]]) / 4;
          int best = -1;
          double bestD = std::numeric_limits<double>::infinity();
          for (int q : sideParticles)
            if ((dist(particleRest[q]) > 0) == (side == 1)) {
              const double dq = (particleRest[q] - centroid).squaredNorm();
              if (dq < bestD) bestD = dq, best = q;
            }
          if (best >= 0) {
            anchor[p] = best;
            topologyCache.changedPieces.push_back(p);
          }
        }
      }
  }
  for (int t : seedTets)
    for (int p : originPieces[t]) (straddles(p) ? queue : whole).push_back(p);
  // A face of three reused nodes lies on the plane: between pieces on its two sides it is a crack face.
  int retagged = 0;
  {
    std::vector<int> abc;
    for (int p : whole) {
      int off = -1, zeros = 0;
      for (int k = 0; k < 4; ++k) {
        if (nodeDist(pieces[p][k]) == 0) ++zeros;
        else off = k;
      }
      if (zeros != 3 || nodeDist(pieces[p][off]) < 0) continue;  // found once, from the + side
      const int a = pieces[p][kTetFace[off][0]], b = pieces[p][kTetFace[off][1]], c = pieces[p][kTetFace[off][2]];
      piecesSharingFace(nodePieces, pieces, a, b, c, abc);
      for (int q : abc) {
        if (q == p) continue;
        for (int k = 0; k < 4; ++k) {
          const int nq = pieces[q][k];
          if (nq == a || nq == b || nq == c || nodeDist(nq) >= 0) continue;
          faceTag[p][off] = kFaceFracture;
          faceTag[q][k] = kFaceFracture;
          topologyCache.changedPieces.push_back(p);  // their pairs are classified again
          topologyCache.changedPieces.push_back(q);
          ++retagged;
        }
      }
    }
  }
  if (queue.empty()) {
    if (retagged > 0) ++cutCount;
    return 0;
  }
  std::sort(queue.begin(), queue.end());
  queue.erase(std::unique(queue.begin(), queue.end()), queue.end());

  // One new node per cut edge, created in sorted edge order (deterministic ids).
  std::vector<std::pair<int, int>> cutEdges;
  for (int p : queue)
    for (const auto& e : kTetEdge) {
      const int a = pieces[p][e[0]], b = pieces[p][e[1]];
      if (opposite(nodeDist(a), nodeDist(b))) cutEdges.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(cutEdges.begin(), cutEdges.end());
  cutEdges.erase(std::unique(cutEdges.begin(), cutEdges.end()), cutEdges.end());
  const int firstNew = nodeCount();
  for (const auto& [a, b] : cutEdges) {
    const double da = nodeDist(a), db = nodeDist(b);
    const double t = da / (da - db);  // eq. 1: the cut point divides the edge as f(a) : f(b)
    nodeRest.push_back(nodeRest[a] + t * (nodeRest[b] - nodeRest[a]));
    nodePieces.emplace_back();
  }
  d.resize(nodeRest.size(), 0.0);
  known.resize(nodeRest.size(), 1);
  auto cutNodeOf = [&](int a, int b) {
    const auto key = std::make_pair(std::min(a, b), std::max(a, b));
    const auto it = std::lower_bound(cutEdges.begin(), cutEdges.end(), key);
    return it != cutEdges.end() && *it == key ? firstNew + static_cast<int>(it - cutEdges.begin()) : -1;
  };

  // Closure pieces: outside the divided set but holding a cut edge.
  std::vector<int> closure, shared;
  {
    auto& mark = scratch.pieceMark;
    mark.assign(pieces.size(), 0);
    for (int p : queue) mark[p] = 1;
    for (const auto& [a, b] : cutEdges) {
      shared.clear();
      std::set_intersection(nodePieces[a].begin(), nodePieces[a].end(), nodePieces[b].begin(), nodePieces[b].end(),
                            std::back_inserter(shared));
      for (int p : shared)
        if (!mark[p]) {
          mark[p] = 1;
          closure.push_back(p);
        }
    }
    std::sort(closure.begin(), closure.end());
  }

  std::vector<int> touched;  // pieces whose faces changed: their adjacency is re-paired at the end
  auto replacePiece = [&](int p, const std::vector<SubTet>& sub, const std::vector<int>& anchors) {
    const int org = origin[p];
    topologyCache.changedNodes.insert(topologyCache.changedNodes.end(), pieces[p].begin(), pieces[p].end());
    for (int n : pieces[p]) eraseValue(nodePieces[n], p);
    eraseValue(originPieces[org], p);
    for (size_t s = 0; s < sub.size(); ++s) {
      const int id = s == 0 ? p : static_cast<int>(pieces.size());
      if (s > 0) {
        pieces.emplace_back();
        faceTag.emplace_back();
        origin.push_back(org);
        anchor.push_back(0);
        // Its fragment id until the next rebuildTopology: the piece it was cut from (stable ids).
        if (pieceFragment.size() == static_cast<size_t>(id)) pieceFragment.push_back(pieceFragment[p]);
      }
      pieces[id] = sub[s].nodes;
      touched.push_back(id);
      topologyCache.changedPieces.push_back(id);
      topologyCache.changedNodes.insert(topologyCache.changedNodes.end(), pieces[id].begin(), pieces[id].end());
      faceTag[id] = sub[s].faceTag;
      anchor[id] = anchors[s];
      for (int n : pieces[id]) insertValue(nodePieces[n], id);
      insertValue(originPieces[org], id);
    }
  };

  // A piece with particle corners follows one of them (the nearest to its centroid, lowest id on a
  // tie): a piece anchored to a particle it does not hold would stay with that particle when a later
  // crack separates the two without cutting the piece, and its particle corners would then belong to
  // another fragment than the piece (non-manifold surfaces, chips). Returns -1 without particle corners.
  auto ownCornerAnchor = [&](const Tet& nodes) {
    const Vec3 centroid = (nodeRest[nodes[0]] + nodeRest[nodes[1]] + nodeRest[nodes[2]] + nodeRest[nodes[3]]) / 4;
    int best = -1;
    double bestD = std::numeric_limits<double>::infinity();
    for (int n : nodes)
      if (n < particleCount) {
        const double dn = (particleRest[n] - centroid).squaredNorm();
        if (dn < bestD || (dn == bestD && n < best)) bestD = dn, best = n;
      }
    return best;
  };

  std::vector<SubTet> sub;
  std::vector<int> anchors;
  for (int p : queue) {
    const Tet parent = pieces[p];
    const int parentAnchor = anchor[p];
    std::array<double, 4> dd;
    for (int k = 0; k < 4; ++k) dd[k] = nodeDist(parent[k]);
    std::array<int, 6> cut{};
    for (int e = 0; e < 6; ++e) cut[e] = cutNodeOf(parent[kTetEdge[e][0]], parent[kTetEdge[e][1]]);
    sub.clear();
    divideTet(parent, faceTag[p], dd, cut, nodeRest, sub);
    anchors.clear();
    for (const SubTet& st : sub) {
      // Anchor: nearest particle on this side among the parent's corners, the parent's anchor, the splits'.
      const Vec3 centroid =
          (nodeRest[st.nodes[0]] + nodeRest[st.nodes[1]] + nodeRest[st.nodes[2]] + nodeRest[st.nodes[3]]) / 4;
      const bool plus = st.side > 0;
      if (const int own = ownCornerAnchor(st.nodes); own >= 0) {
        anchors.push_back(own);
        continue;
      }
      int best = -1;
      double bestD = std::numeric_limits<double>::infinity();
      for (int k = 0; k < 4; ++k)
        if (parent[k] < particleCount && (dd[k] > 0) == plus) {
          const double dk = (particleRest[parent[k]] - centroid).squaredNorm();
          if (dk < bestD) bestD = dk, best = parent[k];
        }
      if (best < 0 && (dist(particleRest[parentAnchor]) > 0) == plus) best = parentAnchor;
      if (best < 0)
        for (int q : sideParticles)
          if ((dist(particleRest[q]) > 0) == plus) {
            const double dq = (particleRest[q] - centroid).squaredNorm();
            if (dq < bestD) bestD = dq, best = q;
          }
      anchors.push_back(best >= 0 ? best : parentAnchor);
    }
    replacePiece(p, sub, anchors);
  }

  // Conforming closure: triangulate each face by the rule its neighbour uses (one split edge: two
  // triangles; two: corner triangle + quad split through its lowest id) and cone to the centroid.
  for (int p : closure) {
    const Tet parent = pieces[p];
    // Not cracked: a sub-piece follows its own particle corner, else the parent's anchor.
    auto closureAnchor = [&, parentAnchor = anchor[p]](const Tet& nodes) {
      const int own = ownCornerAnchor(nodes);
      return own >= 0 ? own : parentAnchor;
    };
    int splitEdge = -1, splitCount = 0;
    for (int e = 0; e < 6; ++e)
      if (cutNodeOf(parent[kTetEdge[e][0]], parent[kTetEdge[e][1]]) >= 0) splitEdge = e, ++splitCount;
    if (splitCount == 1) {
      // One split edge (the common case at a crack front): bisect it, no centroid needed.
      const int i = kTetEdge[splitEdge][0], j = kTetEdge[splitEdge][1];
      const int m = cutNodeOf(parent[i], parent[j]);
      sub.clear();
      for (int half = 0; half < 2; ++half) {
        SubTet st;
        st.nodes = parent;
        st.nodes[half == 0 ? j : i] = m;  // same orientation as the parent
        st.faceTag = faceTag[p];
        st.faceTag[half == 0 ? i : j] = kFaceInterior;  // the bisecting face
        st.side = 1;
        sub.push_back(st);
      }
      anchors.clear();
      for (const SubTet& st : sub) anchors.push_back(closureAnchor(st.nodes));
      replacePiece(p, sub, anchors);
      continue;
    }
    const Vec3 centroid = (nodeRest[parent[0]] + nodeRest[parent[1]] + nodeRest[parent[2]] + nodeRest[parent[3]]) / 4;
    const int z = nodeCount();
    nodeRest.push_back(centroid);
    nodePieces.emplace_back();
    sub.clear();
    auto cone = [&](int a, int b, int c, std::uint8_t tag) {
      SubTet st;
      st.nodes = {a, c, b, z};  // outward (a, b, c) seen from the inside point z
      if (signedTetVolume(nodeRest[a], nodeRest[c], nodeRest[b], centroid) < 0) std::swap(st.nodes[1], st.nodes[2]);
      st.faceTag = {kFaceInterior, kFaceInterior, kFaceInterior, tag};
      st.side = 1;
      sub.push_back(st);
    };
    for (int f = 0; f < 4; ++f) {
      int v[3] = {parent[kTetFace[f][0]], parent[kTetFace[f][1]], parent[kTetFace[f][2]]};
      const std::uint8_t tag = faceTag[p][f];
      int m[3];  // m[k]: node on edge (v[k], v[k+1])
      int splits = 0;
      for (int k = 0; k < 3; ++k) splits += (m[k] = cutNodeOf(v[k], v[(k + 1) % 3])) >= 0;
      if (splits == 0) {
        cone(v[0], v[1], v[2], tag);
      } else if (splits == 1) {
        int k = 0;
        while (m[k] < 0) ++k;
        cone(v[k], m[k], v[(k + 2) % 3], tag);
        cone(m[k], v[(k + 1) % 3], v[(k + 2) % 3], tag);
      } else {
        int k = 0;  // the unsplit edge is (v[k+1], v[k+2]); X = v[k] is the shared corner
        while (m[(k + 1) % 3] >= 0) ++k;
        const int X = v[k], Y = v[(k + 1) % 3], Zc = v[(k + 2) % 3];
        const int mXY = m[k], nZX = m[(k + 2) % 3];
        cone(X, mXY, nZX, tag);
        if (std::min(mXY, Zc) < std::min(Y, nZX)) {
          cone(mXY, Y, Zc, tag);
          cone(mXY, Zc, nZX, tag);
        } else {
          cone(mXY, Y, nZX, tag);
          cone(Y, Zc, nZX, tag);
        }
      }
    }
    anchors.clear();
    for (const SubTet& st : sub) anchors.push_back(closureAnchor(st.nodes));
    replacePiece(p, sub, anchors);
  }
  updateFaceNeighbours(touched);
  ++cutCount;
  return static_cast<int>(queue.size());
}

void FractureGeometry::rebuildTopology(const ParticleMemberships& memberships, const std::vector<Vec3>& particleRest,
                                       const std::vector<int>* particleGroup) {
  if (topologyPassOverride) {
    topologyCache.valid = false;  // what it cached no longer matches
    topologyPassOverride(*this, memberships, particleRest, particleGroup);
    return;
  }
  const int np = static_cast<int>(pieces.size());
  // Face i = 4·piece + face; pairs come from the maintained adjacency (no global sort).
  if (faceNeighbour.size() != pieces.size()) rebuildAdjacency(static_cast<int>(originPieces.size()));
  // Every particle group follows some pieces before the faces between groups are classified (L1).
  if (particleGroup) fracture_detail::anchorPiecesInEveryGroup(pieces, particleCount, *particleGroup, anchor);
  TopologyCache& cache = topologyCache;
  // Pieces are only ever divided in place or appended (cutByPlane), and every piece so changed is listed.
  bool warm = cache.valid && cache.pieceCount <= np;
  if (!warm) cache.raw.valid = false;
  cache.pieceCount = np;
  // Face i is face i % 4 of piece i / 4; its node triple is derived where needed (a per-face copy
  // of it cost more in growth and first-touch page faults than deriving it does).
  const size_t nf = static_cast<size_t>(np) * 4;
  auto faceKey = [&](size_t i) {
    const Tet& t = pieces[i / 4];
    return sortedTriple(t[kTetFace[i % 4][0]], t[kTetFace[i % 4][1]], t[kTetFace[i % 4][2]]);
  };

  FacePairs& pairs = scratch.pairs;
  auto& hasParticle = cache.hasParticle;  // re-derived for the pieces cut since
  if (warm) {
    hasParticle.resize(static_cast<size_t>(np), 0);
    for (int p : cache.changedPieces) {
      hasParticle[p] = 0;
      for (int n : pieces[p]) hasParticle[p] |= n < particleCount;
    }
  } else {
    piecesHoldingParticles(*this, hasParticle);
  }
  // Classify and emit; where a crack face inside a group pinches the surface, hold it closed (rounds);
  // a pinch on faces between groups (a piece of one group wedged between pieces of another around an
  // edge) is split per sheet after the numbering.
  // The surface state is worked on in the cache's own arrays: the rounds log what they change and it
  // is put back at the end, so the cache again holds the state before the rounds (no copy of these
  // arrays and of the slot classes per call: 9 bytes a face).
  auto& pinched = cache.pinched;
  auto& heldClosed = scratch.heldClosed;
  auto& emittedFlag = cache.emitted;
  auto& edgeShared = cache.edgeShared;
  auto& candidatePair = scratch.candidatePair;  // per face: its open pair, −1 unmatched, −2 not a candidate
  long pinchedCount = 0;
  bool any = false;
  // Corner slots joined through closed faces; each round only adds the faces it holds closed
  // (vertex classes depend on the unions made, not their order). A surface vertex is a class of
  // slots, named here by its DSU root; vertex ids are numbered once, after the rounds.
  // The warm path takes the cached classes, the cold one starts from singletons; both in the cache's
  // array, whose entries the rounds change are logged and put back at the end.
  Dsu slots(cache.slotClass, Dsu::keep);
  auto glue = [&](size_t a, size_t b) {
    const int pa = static_cast<int>(a / 4), pb = static_cast<int>(b / 4);
    for (int n : faceKey(a)) slots.unite(pa * 4 + cornerOf(pieces[pa], n), pb * 4 + cornerOf(pieces[pb], n));
  };
  classifyFacePairs(nf, faceNeighbour, faceTag, memberships, particleGroup, hasParticle, anchor, pairs, scratch,
                    &cache.raw, cache.changedPieces);

  // An open crack face whose vertices are all still held together elsewhere would pinch the surface
  // into a non-manifold edge; such faces stay closed until their neighbourhood opens too.
  heldClosed.assign(pairs.open.size(), 0);
  // Faces closed by the classification; nodes where that changed since the cached state.
  auto& closed = scratch.closed;
  closed.assign(nf, 0);
  for (const auto& [a, b] : pairs.glued) closed[a] = closed[b] = 1;
  std::vector<int> changedNodes;
  if (warm) {
    // Distinct by a mark per node, then sorted: the cut lists every node of each piece it replaced
    // (5k–12k entries for 108–326 nodes in the 1-ring pull; sorting them all took 0.12–0.37 ms a cut).
    auto& listed = scratch.nodeMark;
    listed.assign(nodeRest.size(), 0);
    auto list = [&](int n) {
      if (!listed[n]) {
        listed[n] = 1;
        changedNodes.push_back(n);
      }
    };
    for (int n : cache.changedNodes) list(n);
    cache.closed.resize(nf, 0);
    for (size_t i = 0; i < nf; ++i)
      if (closed[i] != cache.closed[i])
        for (int n : faceKey(i)) list(n);
    std::sort(changedNodes.begin(), changedNodes.end());
    // A slot's class holds the slots of the same node joined through closed faces around that node:
    // re-derived at the changed nodes only, each class named by its lowest slot.
    cache.slotClass.resize(nf, 0);
    std::vector<int> localParent;
    auto& piecePosition = scratch.piecePosition;  // piece → its index around the node at hand
    piecePosition.resize(static_cast<size_t>(np));
    for (int n : changedNodes) {
      const std::vector<int>& around = nodePieces[n];  // ascending, so their slots ascend too
      for (size_t j = 0; j < around.size(); ++j) piecePosition[around[j]] = static_cast<int>(j);
      localParent.resize(around.size());
      std::iota(localParent.begin(), localParent.end(), 0);
      auto findLocal = [&](int i) {
        while (localParent[i] != i) i = localParent[i] = localParent[localParent[i]];
        return i;
      };
      for (size_t j = 0; j < around.size(); ++j) {
        const int q = around[j];
        for (int g = 0; g < 4; ++g) {
          if (pieces[q][g] == n || !closed[4 * static_cast<size_t>(q) + g]) continue;
          const int q2 = faceNeighbour[q][g] / 4;
          const int j2 = piecePosition[q2];  // q2 holds n too (the face does): it is around n
          const int ra = findLocal(static_cast<int>(j)), rb = findLocal(j2);
          if (ra != rb) localParent[std::max(ra, rb)] = std::min(ra, rb);
        }
      }
      for (size_t j = 0; j < around.size(); ++j) {
        const int r = findLocal(static_cast<int>(j));
        cache.slotClass[around[j] * 4 + cornerOf(pieces[around[j]], n)] = around[r] * 4 + cornerOf(pieces[around[r]], n);
      }
    }
  } else {
    slots.reset(nf);
    for (const auto& [a, b] : pairs.glued) glue(a, b);
    for (size_t i = 0; i < nf; ++i) slots.parent[i] = slots.find(static_cast<int>(i));  // the lowest slot
  }
  cache.closed.swap(closed);  // closed is not read again this pass (scratch: assigned before use)
  cache.changedPieces.clear();
  cache.changedNodes.clear();
  // Surface-face candidates: unmatched faces (always emitted) and both faces of each open pair.
  candidatePair.assign(nf, -2);
  for (size_t i : pairs.single) candidatePair[i] = -1;
  for (size_t k = 0; k < pairs.open.size(); ++k)
    candidatePair[pairs.open[k].first] = candidatePair[pairs.open[k].second] = static_cast<int>(k);
  auto rootVerts = [&](size_t i) {
    const int base = static_cast<int>(i / 4) * 4;
    const auto& corner = kTetFace[i % 4];
    return Tri{slots.find(base + corner[0]), slots.find(base + corner[1]), slots.find(base + corner[2])};
  };
  // In the rounds, each face's state (emitted, pinched, edges shared) and each node's slot classes are
  // logged before they first change, and put back after the pass.
  bool logging = false;
  std::vector<FaceStateUndo>& undoFaces = scratch.undoFaces;
  std::vector<std::pair<int, int>>& undoSlots = scratch.undoSlots;
  auto& faceLogged = scratch.faceLogged;  // all 0 between calls
  auto& nodeLogged = scratch.nodeLogged;
  undoFaces.clear();
  undoSlots.clear();
  faceLogged.resize(nf, 0);
  nodeLogged.resize(nodeRest.size(), 0);
  auto logFace = [&](size_t i) {
    if (!logging || faceLogged[i]) return;
    faceLogged[i] = 1;
    undoFaces.push_back({i, emittedFlag[i], pinched[i], {edgeShared[3 * i], edgeShared[3 * i + 1], edgeShared[3 * i + 2]}});
  };
  auto logNode = [&](int n) {  // a class holds slots of one node: unions and finds change only those
    if (nodeLogged[n]) return;
    nodeLogged[n] = 1;
    for (int q : nodePieces[n]) {
      const int s = 4 * q + cornerOf(pieces[q], n);
      undoSlots.emplace_back(s, slots.parent[s]);
    }
  };
  // Both faces of an open pair are emitted unless held closed or every vertex is still shared (the
  // two faces coincide and cancel).
  auto evaluatePair = [&](size_t k) {
    logFace(pairs.open[k].first);
    logFace(pairs.open[k].second);
    std::uint8_t on = 0;
    if (!heldClosed[k]) {
      Tri ta = rootVerts(pairs.open[k].first), tb = rootVerts(pairs.open[k].second);
      std::sort(ta.begin(), ta.end());
      std::sort(tb.begin(), tb.end());
      on = ta != tb;
    }
    emittedFlag[pairs.open[k].first] = emittedFlag[pairs.open[k].second] = on;
  };
  // A face is pinched when one of its directed edges (in surface vertices) is also an edge of another
  // emitted face: edgeShared[3i + k] for edge k of face i, pinched[i] their union.
  auto setPinched = [&](size_t i) {
    const std::uint8_t v = emittedFlag[i] && (edgeShared[3 * i] | edgeShared[3 * i + 1] | edgeShared[3 * i + 2]);
    pinchedCount += static_cast<long>(v) - static_cast<long>(pinched[i]);
    pinched[i] = v;
  };
  auto& directed = scratch.directed;
  auto& touchedNodes = scratch.touchedNodes;
  auto& edgePieces = scratch.edgePieces;
  std::vector<int>& pinchNodes = scratch.pinchNodes;  // every node the rounds touched
  pinchNodes.clear();
  auto& touchedFaces = scratch.touchedFaces;
  auto& newlyHeld = scratch.newlyHeld;
  auto& wasEmitted = scratch.wasEmitted;
  auto& touchedEdges = scratch.touchedEdges;
  // Re-derives the surface faces and surface edges at these nodes (ascending, distinct) after their
  // slots changed class: every face holding one of them, and every surface edge of those faces.
  auto updateAround = [&](std::span<const int> nodes) {
    // Each face once (a mark per face instead of a sort: what follows does not depend on the order).
    touchedFaces.clear();
    auto& mark = scratch.faceMark;
    mark.resize(nf, 0);
    if (++scratch.faceMarkStamp == 0) {  // wrapped: start the marks afresh
      std::fill(mark.begin(), mark.end(), 0);
      scratch.faceMarkStamp = 1;
    }
    const std::uint32_t stamp = scratch.faceMarkStamp;
    for (int n : nodes)
      for (int q : nodePieces[n])
        for (int g = 0; g < 4; ++g) {  // face g of q holds n unless n is its opposite corner
          const size_t i = 4 * static_cast<size_t>(q) + g;
          if (pieces[q][g] != n && mark[i] != stamp) {
            mark[i] = stamp;
            touchedFaces.push_back(i);
            logFace(i);
          }
        }
    touchedEdges.clear();
    // Only the edges of faces emitted before or after matter: a directed edge is shared only between
    // emitted faces, and edgeShared is set only on emitted faces (so a face emitted neither before nor
    // after holds no set entry and makes none elsewhere).
    wasEmitted.resize(touchedFaces.size());
    for (size_t j = 0; j < touchedFaces.size(); ++j) wasEmitted[j] = emittedFlag[touchedFaces[j]];
    for (size_t i : touchedFaces) {
      const int k = candidatePair[i];
      if (k < 0) {
        emittedFlag[i] = k == -1;
        continue;
      }
      // A pair sets both its faces: evaluated once, at its first face or, if that is not touched, here.
      const size_t first = pairs.open[static_cast<size_t>(k)].first;
      if (i == first || mark[first] != stamp) evaluatePair(static_cast<size_t>(k));
    }
    for (size_t j = 0; j < touchedFaces.size(); ++j) {
      const size_t i = touchedFaces[j];
      if (!wasEmitted[j] && !emittedFlag[i]) continue;
      const Tet& t = pieces[i / 4];
      const auto& corner = kTetFace[i % 4];
      for (int k = 0; k < 3; ++k) {
        const int u = t[corner[k]], w = t[corner[(k + 1) % 3]];
        touchedEdges.emplace_back(std::min(u, w), std::max(u, w));
      }
    }
    std::sort(touchedEdges.begin(), touchedEdges.end());
    touchedEdges.resize(static_cast<size_t>(std::unique(touchedEdges.begin(), touchedEdges.end()) - touchedEdges.begin()));
    for (const auto& [u, w] : touchedEdges) {
      // The pieces holding both ends: those around the end with fewer pieces that hold the other.
      const bool uFewer = nodePieces[u].size() <= nodePieces[w].size();
      const int other = uFewer ? w : u;
      edgePieces.clear();
      for (int q : nodePieces[uFewer ? u : w])
        if (holdsNode(pieces[q], other)) edgePieces.push_back(q);
      directed.clear();
      for (int q : edgePieces)
        for (int g = 0; g < 4; ++g) {
          if (pieces[q][g] == u || pieces[q][g] == w) continue;  // face g holds both ends
          const size_t i = 4 * static_cast<size_t>(q) + g;
          int k = 0;  // the face's edge (u, w) in its own corner order
          while (true) {
            const int x = pieces[q][kTetFace[g][k]], y = pieces[q][kTetFace[g][(k + 1) % 3]];
            if ((x == u && y == w) || (x == w && y == u)) break;
            ++k;
          }
          logFace(i);
          edgeShared[3 * i + k] = 0;
          if (emittedFlag[i])
            directed.push_back({{slots.find(q * 4 + kTetFace[g][k]), slots.find(q * 4 + kTetFace[g][(k + 1) % 3])}, 3 * i + k});
        }
      std::sort(directed.begin(), directed.end());
      for (size_t j = 1; j < directed.size(); ++j)
        if (directed[j].first == directed[j - 1].first) edgeShared[directed[j].second] = edgeShared[directed[j - 1].second] = 1;
      for (int q : edgePieces)
        for (int g = 0; g < 4; ++g)
          if (pieces[q][g] != u && pieces[q][g] != w) setPinched(4 * static_cast<size_t>(q) + g);
    }
    for (size_t i : touchedFaces) setPinched(i);
  };
  for (int round = 0;; ++round) {
    if (round == 0) {
      if (warm) {
        // The cached state before the rounds, re-derived where the classes or the faces changed.
        // The pinched flags and their count too: updateAround re-derives them at every face whose
        // emitted flag or edges it re-derives (new faces start unemitted, unshared and unpinched).
        emittedFlag.resize(nf, 0);
        edgeShared.resize(nf * 3, 0);
        pinched.resize(nf, 0);
        pinchedCount = cache.pinchedCount;
        updateAround(changedNodes);
      } else {
        emittedFlag.assign(nf, 0);
        for (size_t i : pairs.single) emittedFlag[i] = 1;
        for (size_t k = 0; k < pairs.open.size(); ++k) evaluatePair(k);
        directed.clear();
        for (size_t i = 0; i < nf; ++i)
          if (emittedFlag[i]) {
            const Tri t = rootVerts(i);
            for (int k = 0; k < 3; ++k) directed.push_back({{t[k], t[(k + 1) % 3]}, 3 * i + k});
          }
        std::sort(directed.begin(), directed.end());
        edgeShared.assign(nf * 3, 0);
        for (size_t i = 1; i < directed.size(); ++i)
          if (directed[i].first == directed[i - 1].first) edgeShared[directed[i].second] = edgeShared[directed[i - 1].second] = 1;
        pinched.assign(nf, 0);
        pinchedCount = 0;
        for (size_t i = 0; i < nf; ++i) setPinched(i);
      }
      cache.pinchedCount = pinchedCount;
      cache.valid = true;
      logging = true;
    } else {
      // Only slots at the nodes of the faces just held closed changed class.
      touchedNodes.clear();
      for (size_t k : newlyHeld)
        for (int corner : kTetFace[pairs.open[k].first % 4]) touchedNodes.push_back(pieces[pairs.open[k].first / 4][corner]);
      std::sort(touchedNodes.begin(), touchedNodes.end());
      touchedNodes.resize(static_cast<size_t>(std::unique(touchedNodes.begin(), touchedNodes.end()) - touchedNodes.begin()));
      updateAround(touchedNodes);
      pinchNodes.insert(pinchNodes.end(), touchedNodes.begin(), touchedNodes.end());
    }
    any = pinchedCount > 0;
    if (!any || round > kMaxPinchRounds) break;
    newlyHeld.clear();
    for (size_t k = 0; k < pairs.open.size(); ++k)
      if (!heldClosed[k] && !pairs.openApart[k] && (pinched[pairs.open[k].first] || pinched[pairs.open[k].second])) {
        heldClosed[k] = 1;  // pieces of different groups never glue again
        newlyHeld.push_back(k);
      }
    for (size_t k : newlyHeld)
      for (int corner : kTetFace[pairs.open[k].first % 4]) logNode(pieces[pairs.open[k].first / 4][corner]);
    for (size_t k : newlyHeld) glue(pairs.open[k].first, pairs.open[k].second);
    if (newlyHeld.empty()) break;
  }
  // Surface vertices: one per class of corner slots, numbered by their first slot; where faces between
  // groups (never held closed) still pinch, the vertices at the pinch are split per sheet.
  // Warm: renamed from the last call's numbering outside the nodes whose classes can differ from its
  // (changed before the rounds, or by this call's or that call's pinch rounds).
  if (warm && cache.numbered) {
    std::vector<int>& at = scratch.numberNodes;
    at = changedNodes;
    at.insert(at.end(), pinchNodes.begin(), pinchNodes.end());
    at.insert(at.end(), cache.pinchNodes.begin(), cache.pinchNodes.end());
    std::sort(at.begin(), at.end());
    at.erase(std::unique(at.begin(), at.end()), at.end());
    updateSurfaceVertices(*this, slots, particleRest, at);
  } else {
    numberSurfaceVertices(*this, slots, particleRest);
    recordSurfaceVertices(*this);
  }
  cache.pinchNodes.swap(pinchNodes);
  cache.numbered = true;
  std::vector<size_t> pinchedFaces;
  if (any)
    for (size_t i = 0; i < nf; ++i)
      if (pinched[i]) pinchedFaces.push_back(i);
  const size_t unsplit = vertexNode.size();
  pinchedFacesLeft = splitPinchedVertices(*this, emittedFlag, pinchedFaces);
  pinchVerticesSplit = static_cast<int>(vertexNode.size() - unsplit);
  labelFragments(*this, pairs, heldClosed, &scratch.joined);
  emitSurfaceFaces(*this, emittedFlag);
  // The cache back to the state before the rounds.
  for (const FaceStateUndo& u : undoFaces) {
    emittedFlag[u.face] = u.emitted;
    pinched[u.face] = u.pinched;
    for (int k = 0; k < 3; ++k) edgeShared[3 * u.face + k] = u.edgeShared[k];
    faceLogged[u.face] = 0;
  }
  for (const auto& [s, parent] : undoSlots) {
    slots.parent[s] = parent;
    nodeLogged[pieces[s / 4][s % 4]] = 0;
  }
}

}  // namespace cleave
