// The parts of the fracture topology pass that rebuildTopology and its from-scratch reference share:
// face-pair classification (paper §2.3, docs/algorithm.md: a crack face opens when its pieces' anchors share no
// cluster), surface-vertex numbering, orphan adoption and fragment labels. They differ only in how they
// re-derive surface vertices, faces and edges in the pinch rounds, which is what the tests compare.
#include <algorithm>
#include <bit>
#include <limits>

#include "fracture_topology_util.h"

namespace cleave::fracture_detail {

namespace {

// Each cluster's particles (ascending) from the memberships, as offsets and a flat list.
void clusterParticles(const ParticleMemberships& m, PageArray<int>& offsets, PageArray<int>& particles) {
  int clusters = 0;
  for (int c : m.cluster) clusters = std::max(clusters, c + 1);
  offsets.assign(static_cast<size_t>(clusters) + 1, 0);
  for (int c : m.cluster) ++offsets[c + 1];
  for (int c = 0; c < clusters; ++c) offsets[c + 1] += offsets[c];
  particles.resize(m.cluster.size());
  std::vector<int> fill(offsets.begin(), offsets.end() - 1);
  for (size_t i = 0; i + 1 < m.offsets.size(); ++i)
    for (int e = m.offsets[i]; e < m.offsets[i + 1]; ++e) particles[fill[m.cluster[e]]++] = static_cast<int>(i);
}

// A particle's change since the cache saw it: its group (every pair of its pieces can change kind), or
// only its clusters (only crack pairs can: the others' kind depends on the groups alone).
constexpr std::uint8_t kGroupChanged = 2, kClustersChanged = 1;

// Marks (kGroupChanged) the particles whose group changed as a partition, not as an id: groups are
// numbered by their lowest particle, so one group's split renumbers every group after it. Each group
// then is matched to the group its lowest particle is in now, and only the first group matched to a
// new group keeps it; a particle is marked unless it is in the match of its group then. Two unmarked
// particles are then in one group now exactly when they were then (the match is one-to-one).
void markRegroupedParticles(const std::vector<int>& group, const PageArray<int>& groupThen,
                            PageArray<std::uint8_t>& changed) {
  int groups = 0, groupsThen = 0;
  for (int g : group) groups = std::max(groups, g + 1);
  for (int g : groupThen) groupsThen = std::max(groupsThen, g + 1);
  std::vector<int> match(static_cast<size_t>(groupsThen), -1), claimedBy(static_cast<size_t>(groups), -1);
  for (size_t i = 0; i < group.size(); ++i)
    if (int& m = match[groupThen[i]]; m < 0) {  // particle i is its group's lowest: particles ascend
      m = group[i];
      if (claimedBy[m] < 0) claimedBy[m] = groupThen[i];
    }
  for (size_t i = 0; i < group.size(); ++i)
    if (match[groupThen[i]] != group[i] || claimedBy[group[i]] != groupThen[i]) changed[i] = kGroupChanged;
}

// Marks the particles whose group (markRegroupedParticles), or whose clusters (each taken as its set of
// particles), differ from those the cache saw (kGroupChanged, kClustersChanged). A split renumbers the
// clusters after it (its children replace their parent in place), so clusters are matched by content,
// walking both tables in order: only clusters of the same particles match, and one left unmatched counts
// as new (which only marks more particles).
void markChangedParticles(const ParticleMemberships& m, const std::vector<int>* particleGroup, const RawPairCache& raw,
                          TopologyScratch& scratch) {
  auto& offsets = scratch.clusterOffsets;
  auto& members = scratch.clusterParticles;
  clusterParticles(m, offsets, members);
  const int clusters = static_cast<int>(offsets.size()) - 1, clustersThen = static_cast<int>(raw.clusterOffsets.size()) - 1;
  auto same = [&](int now, int then) {
    return std::equal(members.begin() + offsets[now], members.begin() + offsets[now + 1],
                      raw.clusterParticles.begin() + raw.clusterOffsets[then],
                      raw.clusterParticles.begin() + raw.clusterOffsets[then + 1]);
  };
  auto within = [&](int now, int then) {
    return std::includes(raw.clusterParticles.begin() + raw.clusterOffsets[then],
                         raw.clusterParticles.begin() + raw.clusterOffsets[then + 1], members.begin() + offsets[now],
                         members.begin() + offsets[now + 1]);
  };
  auto& then = scratch.clusterThen;  // cluster now → the cluster it was, −1: new
  then.assign(static_cast<size_t>(clusters), -1);
  for (int c = 0, t = 0; c < clusters && t < clustersThen;) {
    if (same(c, t)) then[c++] = t++;
    else if (within(c, t)) ++c;  // a child of cluster t
    else ++t;                    // cluster t split (its children came before) or is gone
  }
  const size_t particles = m.offsets.size() - 1;
  scratch.particleChanged.assign(particles, 0);
  if (particleGroup) markRegroupedParticles(*particleGroup, raw.group, scratch.particleChanged);
  for (size_t i = 0; i < particles; ++i) {
    if (scratch.particleChanged[i] == kGroupChanged) continue;
    const int e0 = m.offsets[i], e1 = m.offsets[i + 1], f0 = raw.memberOffsets[i], f1 = raw.memberOffsets[i + 1];
    bool changed = e1 - e0 != f1 - f0;
    for (int k = 0; !changed && k < e1 - e0; ++k) changed = then[m.cluster[e0 + k]] != raw.memberClusters[f0 + k];
    scratch.particleChanged[i] = changed ? kClustersChanged : 0;
  }
}

// Faces to classify again above 1 / kPatchedFaceShare of all: classifyFacePairs classifies every face.
constexpr size_t kPatchedFaceShare = 8;

// Drops from `list` (ascending by key) its entries whose key is marked in `mark` (one bit per key) and
// merges in `inserts` (ascending, each keyed by a marked key), in place; `flags`, if given, runs
// parallel to `list` (and `insertFlags` to `inserts`). Linear: the kept entries are moved up, then the
// inserts merged in from the back. In the list's own storage, which grows only by what the crack adds
// (a second array written whole each call was fresh pages whenever it had to grow).
template <class T, class KeyOf>
void patchSorted(PageArray<T>& list, const PageArray<std::uint64_t>& mark, const PageArray<T>& inserts,
                 KeyOf keyOf, PageArray<std::uint8_t>* flags = nullptr,
                 const PageArray<std::uint8_t>* insertFlags = nullptr) {
  const auto marked = [&](const T& e) {
    const size_t k = keyOf(e);
    return ((mark[k / 64] >> (k % 64)) & 1) != 0;  // classified again
  };
  size_t kept = 0;
  while (kept < list.size() && !marked(list[kept])) ++kept;
  for (size_t e = kept; e < list.size(); ++e)
    if (!marked(list[e])) {
      list[kept] = list[e];
      if (flags) (*flags)[kept] = (*flags)[e];
      ++kept;
    }
  const size_t total = kept + inserts.size();
  list.resize(total);  // keeps the first `kept`; grows geometrically
  if (flags) flags->resize(total);
  // Kept and inserted keys differ (an insert's key is marked), so the merge order is strict.
  for (size_t i = kept, j = inserts.size(), n = total; j > 0;) {
    --n;
    if (i > 0 && keyOf(list[i - 1]) > keyOf(inserts[j - 1])) {
      --i;
      list[n] = list[i];
      if (flags) (*flags)[n] = (*flags)[i];
    } else {
      --j;
      list[n] = inserts[j];
      if (flags) (*flags)[n] = (*insertFlags)[j];
    }
  }
}

}  // namespace

void classifyFacePairs(size_t faceCount, const std::vector<std::array<int, 4>>& faceNeighbour,
                       const std::vector<std::array<std::uint8_t, 4>>& faceTag, const ParticleMemberships& memberships,
                       const std::vector<int>* particleGroup, std::span<const std::uint8_t> hasParticle,
                       std::vector<int>& anchor, FacePairs& pairs, TopologyScratch& scratch,
                       RawPairCache* raw, const std::vector<int>& changedPieces) {
  const int np = static_cast<int>(anchor.size());
  const size_t particles = memberships.offsets.empty() ? 0 : memberships.offsets.size() - 1;
  // What the cached lists cannot answer: particles whose clusters or group changed since they were
  // classified, and (per round) pieces cut, retagged or re-anchored since.
  auto& particleChanged = scratch.particleChanged;
  bool reuse = raw && raw->valid && raw->grouped == (particleGroup != nullptr) &&
               raw->memberOffsets.size() == memberships.offsets.size() && raw->anchor.size() <= static_cast<size_t>(np);
  if (reuse) markChangedParticles(memberships, particleGroup, *raw, scratch);
  // The raw kind of the pair of faces a < b: a crack face opens once the particles its pieces follow
  // share no cluster; any face opens between pieces following different particle groups, so
  // fragments follow the groups.
  auto rawKind = [&](size_t a, size_t b) {
    const size_t pa = a / 4, pb = b / 4;  // face i is face i % 4 of piece i / 4
    const int aa = anchor[pa], ab = anchor[pb];
    const bool crack = faceTag[pa][a % 4] == kFaceFracture && faceTag[pb][b % 4] == kFaceFracture;
    const bool apart = particleGroup && (*particleGroup)[aa] != (*particleGroup)[ab];
    return apart ? kRawApart : crack && !shareCluster(memberships, aa, ab) ? kRawOpen : kRawGlued;
  };
  // Face a's pair into `to` by its raw kind, from its lower face only (a face without a partner: single).
  const auto listFace = [&](size_t a, FacePairs& to) {
    const int nb = faceNeighbour[a / 4][a % 4];
    if (nb < 0) {
      to.single.push_back(a);
      return;
    }
    const size_t b = static_cast<size_t>(nb);
    if (b < a) return;
    const std::uint8_t kind = rawKind(a, b);
    if (kind == kRawGlued) {
      to.glued.emplace_back(a, b);
    } else {
      to.open.emplace_back(a, b);
      to.openApart.push_back(kind == kRawApart);
    }
  };
  for (int round = 0; round < 8; ++round) {
    // The pieces the lists cannot answer for, their faces and those faces' partners: every pair
    // whose faces, pieces or kind can have changed has one of these faces as its lower face (a face
    // whose partner changed is the new partner of a listed piece's face). A piece whose anchor's
    // clusters changed, and nothing else, is stale at its crack faces only (`crackStale`): only a crack
    // pair's kind reads the clusters.
    auto& stale = scratch.stalePieces;
    auto& crackStale = scratch.crackStalePieces;
    bool patch = false;
    if (reuse) {
      stale.clear();
      crackStale.clear();
      size_t staleFaces = 0;
      const size_t known = raw->anchor.size();
      for (size_t p = 0; p < static_cast<size_t>(np); ++p) {
        if (p >= known || anchor[p] != raw->anchor[p] || particleChanged[anchor[p]] == kGroupChanged) {
          stale.push_back(static_cast<int>(p));
          staleFaces += 4;
        } else if (particleChanged[anchor[p]] == kClustersChanged) {
          const auto& tag = faceTag[p];
          const size_t cracks = static_cast<size_t>(tag[0] == kFaceFracture) + (tag[1] == kFaceFracture) +
                                (tag[2] == kFaceFracture) + (tag[3] == kFaceFracture);
          if (cracks > 0) crackStale.push_back(static_cast<int>(p)), staleFaces += cracks;
        }
      }
      if (round == 0) {
        stale.append(changedPieces.begin(), changedPieces.end());
        staleFaces += 4 * changedPieces.size();
      }
      // Past a share of the faces, patching costs more than classifying every face (the same lists).
      patch = staleFaces <= faceCount / kPatchedFaceShare;
    }
    if (patch) {
      // Marked per face, then read back in ascending order by 64 faces at a time (a sort of them cost
      // more than the face pass it replaces; cutByPlane lists a piece once per cut).
      auto& mark = scratch.involvedMark;
      mark.assign((faceCount + 63) / 64, 0);
      const auto markFace = [&](int p, int f) {
        const size_t a = 4 * static_cast<size_t>(p) + f;
        mark[a / 64] |= std::uint64_t{1} << (a % 64);
        if (const int nb = faceNeighbour[p][f]; nb >= 0) mark[static_cast<size_t>(nb) / 64] |= std::uint64_t{1} << (nb % 64);
      };
      for (int p : stale)
        for (int f = 0; f < 4; ++f) markFace(p, f);
      for (int p : crackStale)
        for (int f = 0; f < 4; ++f)
          if (faceTag[p][f] == kFaceFracture) markFace(p, f);
      auto& involved = scratch.involvedFaces;
      involved.clear();
      for (size_t w = 0; w < mark.size(); ++w)
        for (std::uint64_t bits = mark[w]; bits != 0; bits &= bits - 1)
          involved.push_back(64 * w + static_cast<size_t>(std::countr_zero(bits)));
      FacePairs& in = scratch.inserted;
      in.glued.clear();
      in.open.clear();
      in.openApart.clear();
      in.single.clear();
      for (size_t a : involved) listFace(a, in);  // a pair is listed at its lower face, involved too
      FacePairs& lists = raw->lists;
      const auto pairKey = [](const std::pair<size_t, size_t>& e) { return e.first; };
      patchSorted(lists.glued, mark, in.glued, pairKey);
      patchSorted(lists.open, mark, in.open, pairKey, &lists.openApart, &in.openApart);
      patchSorted(lists.single, mark, in.single, [](size_t e) { return e; });
      pairs.glued.assign(lists.glued.begin(), lists.glued.end());
      pairs.open.assign(lists.open.begin(), lists.open.end());
      pairs.openApart.assign(lists.openApart.begin(), lists.openApart.end());
      pairs.single.assign(lists.single.begin(), lists.single.end());
    } else {
      pairs.glued.clear();
      pairs.open.clear();
      pairs.openApart.clear();
      pairs.single.clear();
      for (size_t a = 0; a < faceCount; ++a) listFace(a, pairs);
      if (raw) {
        raw->lists.glued.assign(pairs.glued.begin(), pairs.glued.end());
        raw->lists.open.assign(pairs.open.begin(), pairs.open.end());
        raw->lists.openApart.assign(pairs.openApart.begin(), pairs.openApart.end());
        raw->lists.single.assign(pairs.single.begin(), pairs.single.end());
      }
    }
    if (raw) {
      // Every pair touching a stale piece was classified afresh: the lists now answer for all of them.
      raw->anchor.assign(anchor.begin(), anchor.end());
      if (!reuse || round == 0) {
        raw->memberOffsets.assign(memberships.offsets.begin(), memberships.offsets.end());
        raw->memberClusters.assign(memberships.cluster.begin(), memberships.cluster.end());
        if (reuse) {
          raw->clusterOffsets.swap(scratch.clusterOffsets);
          raw->clusterParticles.swap(scratch.clusterParticles);
        } else {
          clusterParticles(memberships, raw->clusterOffsets, raw->clusterParticles);
        }
        if (particleGroup) raw->group.assign(particleGroup->begin(), particleGroup->end());
        else raw->group.clear();
        raw->grouped = particleGroup != nullptr;
        raw->valid = true;
        particleChanged.assign(particles, 0);
        reuse = true;
      }
    }
    // Within one particle group a crack opens only as a slit: a crack face that would cut pieces off
    // from the rest of their group stays closed (Kruskal order over the faces: deterministic).
    Dsu joined(scratch.joined, static_cast<size_t>(np));
    for (const auto& [a, b] : pairs.glued) joined.unite(static_cast<int>(a / 4), static_cast<int>(b / 4));
    auto& stillOpen = scratch.stillOpen;
    auto& stillApart = scratch.stillApart;
    stillOpen.clear();
    stillApart.clear();
    for (size_t k = 0; k < pairs.open.size(); ++k) {
      const int pa = static_cast<int>(pairs.open[k].first / 4), pb = static_cast<int>(pairs.open[k].second / 4);
      if (!pairs.openApart[k] && joined.find(pa) != joined.find(pb)) {
        joined.unite(pa, pb);
        pairs.glued.push_back(pairs.open[k]);
      } else {
        stillOpen.push_back(pairs.open[k]);
        stillApart.push_back(pairs.openApart[k]);
      }
    }
    pairs.open.swap(stillOpen);
    pairs.openApart.swap(stillApart);
    auto& rootHasParticle = scratch.rootHasParticle;
    rootHasParticle.assign(np, 0);
    for (int p = 0; p < np; ++p) rootHasParticle[joined.find(p)] |= hasParticle[p];
    auto& adopt = scratch.adopt;  // orphan root → anchor to take
    adopt.assign(np, -1);
    bool orphans = false;
    for (const auto& [a, b] : pairs.open) {
      const int pa = static_cast<int>(a / 4), pb = static_cast<int>(b / 4);
      const int ra = joined.find(pa), rb = joined.find(pb);
      if (!rootHasParticle[ra] && rootHasParticle[rb] && adopt[ra] < 0) adopt[ra] = anchor[pb], orphans = true;
      if (!rootHasParticle[rb] && rootHasParticle[ra] && adopt[rb] < 0) adopt[rb] = anchor[pa], orphans = true;
    }
    if (!orphans) break;
    for (int p = 0; p < np; ++p)
      if (const int r = joined.find(p); adopt[r] >= 0) anchor[p] = adopt[r];
  }
}

void anchorPiecesInEveryGroup(const std::vector<Tet>& pieces, int particleCount, const std::vector<int>& particleGroup,
                              std::vector<int>& anchor) {
  int groups = 0;
  for (int i = 0; i < particleCount; ++i) groups = std::max(groups, particleGroup[i] + 1);
  std::vector<int> size(groups, 0), owned(groups, 0);
  for (int i = 0; i < particleCount; ++i) ++size[particleGroup[i]];
  std::vector<std::vector<int>> mixedAround(groups);  // group → mixed pieces holding one of its particles
  auto cornersIn = [&](const Tet& t, int group) {
    int c = 0;
    for (int n : t) c += n < particleCount && particleGroup[n] == group;
    return c;
  };
  auto firstCornerIn = [&](const Tet& t, int group) {
    for (int n : t)
      if (n < particleCount && particleGroup[n] == group) return n;
    return -1;
  };
  const int np = static_cast<int>(pieces.size());
  for (int p = 0; p < np; ++p) {
    const Tet& t = pieces[p];
    // Most pieces have their particle corners in one group (or none): that group is the best, and its
    // first corner the anchor unless the anchor is in it already (what the general rule below gives).
    int only = -1, onlyCorner = -1;
    bool oneGroup = true;
    for (int n : t) {
      if (n >= particleCount) continue;
      const int g = particleGroup[n];
      if (only < 0) {
        only = g;
        onlyCorner = n;
      } else if (g != only) {
        oneGroup = false;
      }
    }
    if (oneGroup) {
      if (only >= 0 && particleGroup[anchor[p]] != only) anchor[p] = onlyCorner;
      ++owned[particleGroup[anchor[p]]];
      continue;
    }
    int best = -1, bestCount = 0, first = -1;
    bool mixed = false;
    for (int k = 0; k < 4; ++k) {
      if (t[k] >= particleCount) continue;
      const int g = particleGroup[t[k]];
      if (first < 0) first = g;
      mixed |= g != first;
      bool seen = false;  // each group once, at its first corner
      for (int j = 0; j < k; ++j) seen |= t[j] < particleCount && particleGroup[t[j]] == g;
      if (seen) continue;
      const int count = cornersIn(t, g);
      if (count > bestCount || (count == bestCount && (size[g] < size[best] || (size[g] == size[best] && g < best))))
        best = g, bestCount = count;
    }
    if (best >= 0 && particleGroup[anchor[p]] != best) anchor[p] = firstCornerIn(t, best);
    ++owned[particleGroup[anchor[p]]];
    if (!mixed) continue;
    for (int k = 0; k < 4; ++k) {
      if (t[k] >= particleCount) continue;
      const int g = particleGroup[t[k]];
      if (mixedAround[g].empty() || mixedAround[g].back() != p) mixedAround[g].push_back(p);
    }
  }
  for (int g = 0; g < groups; ++g) {
    if (owned[g] > 0 || size[g] == 0) continue;
    int take = -1, takeCount = 0;
    for (int p : mixedAround[g]) {  // ascending
      if (owned[particleGroup[anchor[p]]] < 2) continue;
      const int count = cornersIn(pieces[p], g);
      if (count > takeCount) take = p, takeCount = count;
    }
    if (take < 0) continue;
    --owned[particleGroup[anchor[take]]];
    anchor[take] = firstCornerIn(pieces[take], g);
    ++owned[g];
  }
}

void numberSurfaceVertices(FractureGeometry& g, Dsu& slots, const std::vector<Vec3>& particleRest) {
  const int np = static_cast<int>(g.pieces.size());
  g.cornerVertex.assign(np, {-1, -1, -1, -1});
  g.vertexNode.clear();
  g.vertexParent.clear();
  g.vertexOffset.clear();
  auto& rootVertex = g.scratch.rootVertex;
  rootVertex.assign(static_cast<size_t>(np) * 4, -1);
  auto& parentDist = g.scratch.parentDistance;
  parentDist.clear();
  for (int p = 0; p < np; ++p)
    for (int k = 0; k < 4; ++k) {
      const int r = slots.find(p * 4 + k);
      if (rootVertex[r] < 0) {
        rootVertex[r] = static_cast<int>(g.vertexNode.size());
        g.vertexNode.push_back(g.pieces[p][k]);
        g.vertexParent.push_back(-1);
        parentDist.push_back(std::numeric_limits<double>::infinity());
      }
      const int v = rootVertex[r];
      g.cornerVertex[p][k] = v;
      const int node = g.pieces[p][k];
      if (node < g.particleCount) {
        g.vertexParent[v] = node;
        parentDist[v] = 0;
      } else {
        const double dd = (particleRest[g.anchor[p]] - g.nodeRest[node]).squaredNorm();
        if (dd < parentDist[v] || (dd == parentDist[v] && g.anchor[p] < g.vertexParent[v])) {
          parentDist[v] = dd;
          g.vertexParent[v] = g.anchor[p];
        }
      }
    }
  g.vertexOffset.resize(g.vertexNode.size());
  for (size_t v = 0; v < g.vertexNode.size(); ++v)
    g.vertexOffset[v] = g.nodeRest[g.vertexNode[v]] - particleRest[g.vertexParent[v]];
}

void labelFragments(FractureGeometry& g, const FacePairs& pairs,
                    std::span<const std::uint8_t> heldClosed, const PageArray<int>* joinedByGlued) {
  const int np = static_cast<int>(g.pieces.size());
  // A lower-root union-find names each component by its lowest piece whatever the order of the
  // unions, so starting from the slit rule's (the same glued pairs) gives the same roots.
  Dsu frag(g.scratch.fragments, joinedByGlued ? 0 : static_cast<size_t>(np));
  if (joinedByGlued) frag.parent = *joinedByGlued;
  else
    for (const auto& [a, b] : pairs.glued) frag.unite(static_cast<int>(a / 4), static_cast<int>(b / 4));
  for (size_t k = 0; k < pairs.open.size(); ++k)
    if (heldClosed[k]) frag.unite(static_cast<int>(pairs.open[k].first / 4), static_cast<int>(pairs.open[k].second / 4));

  // Stable ids. g.pieceFragment holds each piece's id from the last call (cutByPlane gives a new piece
  // the id of the piece it was cut from; -1: none). Each component is visited at its lowest piece, its
  // DSU root. It keeps that piece's previous id unless a lower component took it (a fragment that split
  // keeps its id on the part holding its lowest piece). The others take, in order of their lowest
  // piece, the ids left vacant, then new ones. If fewer fragments remain than before (fragments that
  // merged), the highest ids move into the vacancies so that ids stay 0 .. count − 1.
  std::vector<int>& previous = g.scratch.previousFragment;  // swapped: pieceFragment reuses the old buffer
  previous.swap(g.pieceFragment);
  previous.resize(np, -1);
  const int previousCount = g.fragmentCount;
  auto& rootFragment = g.scratch.rootFragment;
  rootFragment.assign(np, -1);
  std::vector<std::uint8_t> idTaken(previousCount, 0);
  std::vector<int> fresh;  // roots without an id, ascending
  int count = 0;
  for (int p = 0; p < np; ++p) {
    if (frag.find(p) != p) continue;  // the DSU root is the component's lowest piece
    ++count;
    const int k = previous[p];
    if (k >= 0 && k < previousCount && !idTaken[k]) {
      idTaken[k] = 1;
      rootFragment[p] = k;
    } else {
      fresh.push_back(p);
    }
  }
  int next = 0;  // lowest id not yet looked at for a vacancy
  int appended = previousCount;
  for (int r : fresh) {
    while (next < previousCount && idTaken[next]) ++next;
    if (next < previousCount) {
      idTaken[next] = 1;
      rootFragment[r] = next;
    } else {
      rootFragment[r] = appended++;
    }
  }
  if (count < previousCount) {
    // Vacancies below count, filled from the ids in use at count or above (both ascending).
    std::vector<int> vacant, moved(previousCount, -1);
    for (int k = 0; k < count; ++k)
      if (!idTaken[k]) vacant.push_back(k);
    size_t v = 0;
    for (int k = count; k < previousCount; ++k)
      if (idTaken[k]) moved[k] = vacant[v++];
    for (int p = 0; p < np; ++p)
      if (rootFragment[p] >= count) rootFragment[p] = moved[rootFragment[p]];
  }
  g.fragmentCount = count;
  g.pieceFragment.resize(np);
  for (int p = 0; p < np; ++p) g.pieceFragment[p] = rootFragment[frag.find(p)];
}

void emitSurfaceFaces(FractureGeometry& g, std::span<const std::uint8_t> emitted) {
  g.surfaceTriangles.clear();
  g.surfaceKind.clear();
  g.surfaceFragment.clear();
  // The split corners ascend as the faces do: one cursor through them (not a search per face).
  auto split = g.splitCorners.begin();
  for (size_t i = 0; i < emitted.size(); ++i) {  // faces are in (piece, face) order
    if (!emitted[i]) continue;
    const FaceRecord f{{}, static_cast<int>(i / 4), static_cast<int>(i % 4)};
    Tri t = faceVertices(g, f);
    for (; split != g.splitCorners.end() && split->first < 3 * i + 3; ++split)
      if (split->first >= 3 * i) t[split->first - 3 * i] = split->second;
    g.surfaceTriangles.push_back(t);
    g.surfaceKind.push_back(g.faceTag[f.piece][f.face] == kFaceExterior ? SurfaceFaceKind::Exterior : SurfaceFaceKind::Fracture);
    g.surfaceFragment.push_back(g.pieceFragment[f.piece]);
  }
}

}  // namespace cleave::fracture_detail
