// Small helpers shared by the fracture topology passes (fracture_geometry.cpp and the from-scratch
// reference in tests/support/topology_reference.cpp).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <numeric>
#include <span>
#include <utility>
#include <vector>

#include "cleave/clusters.h"
#include "fracture_geometry.h"

namespace cleave::fracture_detail {

// Cap of the pinch rounds (holding pinched crack faces closed). Each round holds at least one more face,
// so they end; pinches left when they stop (on faces between groups, which are never held) are split
// per sheet (pinch_split.h).
constexpr int kMaxPinchRounds = 64;

inline std::array<int, 3> sortedTriple(int a, int b, int c) {
  std::array<int, 3> k{a, b, c};
  std::sort(k.begin(), k.end());
  return k;
}

// Union-find over 0 .. n−1 (the lower root wins), on its own storage or on a caller's (kept between
// calls so that it is not allocated afresh).
struct Dsu {
  PageArray<int> own;
  PageArray<int>& parent;
  explicit Dsu(size_t n) : parent(own) { reset(n); }
  Dsu(PageArray<int>& storage, size_t n) : parent(storage) { reset(n); }
  static constexpr struct Keep {} keep{};
  Dsu(PageArray<int>& storage, Keep) : parent(storage) {}  // the parents already in storage
  Dsu(const Dsu&) = delete;
  Dsu& operator=(const Dsu&) = delete;
  void reset(size_t n) {
    parent.resize(n);
    std::iota(parent.begin(), parent.end(), 0);
  }
  int find(int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void unite(int a, int b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// Whether tet t has node n as a corner.
inline bool holdsNode(const Tet& t, int n) { return t[0] == n || t[1] == n || t[2] == n || t[3] == n; }

inline bool shareCluster(const ParticleMemberships& m, int a, int b) {
  if (a == b) return true;
  auto i = m.cluster.begin() + m.offsets[a], ie = m.cluster.begin() + m.offsets[a + 1];
  auto j = m.cluster.begin() + m.offsets[b], je = m.cluster.begin() + m.offsets[b + 1];
  while (i != ie && j != je) {  // both lists ascend
    if (*i == *j) return true;
    if (*i < *j) ++i; else ++j;
  }
  return false;
}


// Index (0..3) of `node` among the corners of `piece` (0 if absent).
inline int cornerOf(const Tet& piece, int node) {
  for (int k = 0; k < 4; ++k)
    if (piece[k] == node) return k;
  return 0;
}

// Per piece: 1 if any of its corners is a particle (into `has`, reusing its storage).
template <class Bytes>
void piecesHoldingParticles(const FractureGeometry& g, Bytes& has) {
  has.assign(g.pieces.size(), 0);
  for (size_t p = 0; p < g.pieces.size(); ++p)
    for (int n : g.pieces[p]) has[p] |= n < g.particleCount;
}

// The surface vertices of one face (g.cornerVertex of its three corners).
inline Tri faceVertices(const FractureGeometry& g, const FaceRecord& f) {
  const std::array<int, 4>& c = g.cornerVertex[f.piece];
  return Tri{c[kTetFace[f.face][0]], c[kTetFace[f.face][1]], c[kTetFace[f.face][2]]};
}

// The surface vertices of face i (face i % 4 of piece i / 4): its corners' vertices, with those a pinch
// split replaced (g.splitCorners).
inline Tri surfaceFaceVertices(const FractureGeometry& g, size_t i) {
  Tri t = faceVertices(g, FaceRecord{{}, static_cast<int>(i / 4), static_cast<int>(i % 4)});
  if (g.splitCorners.empty()) return t;
  for (auto it = std::lower_bound(g.splitCorners.begin(), g.splitCorners.end(), std::make_pair(3 * i, -1));
       it != g.splitCorners.end() && it->first < 3 * i + 3; ++it)
    t[it->first - 3 * i] = it->second;
  return t;
}

// Classifies every face pair (faces 0 .. faceCount − 1, face i being face i % 4 of piece i / 4), then re-anchors groups of pieces that the openings would leave without
// any particle corner (slivers between cracks) to the neighbour across their first open face, and
// classifies again (at most 8 rounds; each only merges such orphans). Within one particle group a crack
// opens only as a slit (Kruskal order over the faces, deterministic). Updates `anchor` in place.
// With `raw`, the raw pair kinds are taken from it where still valid and it is brought up to date;
// `changedPieces` lists the pieces whose faces or neighbours changed since it was (cutByPlane's list).
void classifyFacePairs(size_t faceCount, const std::vector<std::array<int, 4>>& faceNeighbour,
                       const std::vector<std::array<std::uint8_t, 4>>& faceTag, const ParticleMemberships& memberships,
                       const std::vector<int>* particleGroup, std::span<const std::uint8_t> hasParticle,
                       std::vector<int>& anchor, FacePairs& pairs, TopologyScratch& scratch,
                       RawPairCache* raw = nullptr, const std::vector<int>& changedPieces = {});

// Gives every particle group pieces (docs/limits.md L1). A piece whose particle corners lie in several
// groups (an uncut tet when surfaces are off; a piece no crack divided between two particles that never
// shared a cluster) follows the group holding most of its corners (ties: the group of fewer particles,
// then the lower id), keeping its anchor if that is in the group, else its first corner there. Then each
// group still owning no piece (ascending id) takes, of the pieces holding its particles whose group owns
// another piece, the one with most of its corners (ties: lowest piece), anchored to its first corner in
// the group. A piece with particle corners of one group follows one of them. Particle-free pieces keep
// their anchors. A group stays without a piece only if every piece holding one of its particles is the
// only piece of another group. Updates `anchor` in place.
void anchorPiecesInEveryGroup(const std::vector<Tet>& pieces, int particleCount, const std::vector<int>& particleGroup,
                              std::vector<int>& anchor);

// Surface vertices of `g`: one per class of corner slots (slot 4·piece + corner), numbered by their first
// slot; each follows its particle corner, else the nearest anchor of its pieces (ties: lower particle).
void numberSurfaceVertices(FractureGeometry& g, Dsu& slots, const std::vector<Vec3>& particleRest);

// g.surfaceTriangles, surfaceKind, surfaceFragment from the faces flagged in `emitted` (face i: face i % 4
// of piece i / 4), in (piece, face) order; faces exposed by separation (crack faces, or inner faces a crack opened) are fracture faces.
void emitSurfaceFaces(FractureGeometry& g, std::span<const std::uint8_t> emitted);

// g.pieceFragment / g.fragmentCount: pieces joined by closed or held-closed faces. Ids are stable: a
// fragment keeps the id its pieces had (g.pieceFragment on entry; a split fragment keeps it on the part
// holding its lowest piece); new fragments take vacant ids, then new ones; the first call numbers by
// lowest piece. Ids are 0 .. fragmentCount − 1 (after a merge the highest ids fill the vacancies).
// `joinedByGlued`, if given, is a lower-root union-find parent array over the pieces already joined
// through pairs.glued (classifyFacePairs' last one), so those unions are not made again.
void labelFragments(FractureGeometry& g, const FacePairs& pairs,
                    std::span<const std::uint8_t> heldClosed, const PageArray<int>* joinedByGlued = nullptr);

}  // namespace cleave::fracture_detail
