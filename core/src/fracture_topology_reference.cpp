// The from-scratch reference of FractureGeometry::rebuildTopology: every pinch round re-derives every
// surface vertex, emitted face and directed edge of the body. rebuildTopology gives the same result
// bit for bit, re-deriving only what the faces held closed in each round change; tests compare the two.
#include <algorithm>
#include <limits>

#include "fracture_geometry.h"
#include "fracture_topology_util.h"

namespace cleave {

using fracture_detail::Dsu;
using fracture_detail::shareCluster;
using fracture_detail::sortedTriple;

void FractureGeometry::rebuildTopologyFromScratch(const ParticleMemberships& memberships, const std::vector<Vec3>& particleRest,
                                       const std::vector<int>* particleGroup) {
  const int np = static_cast<int>(pieces.size());
  struct FaceRec {
    std::array<int, 3> key;
    int piece;
    int face;
  };
  // Face i = 4·piece + face; pairs come from the maintained adjacency (no global sort).
  if (faceNeighbour.size() != pieces.size()) rebuildAdjacency(static_cast<int>(originPieces.size()));
  std::vector<FaceRec> faces(static_cast<size_t>(np) * 4);
  for (int p = 0; p < np; ++p)
    for (int f = 0; f < 4; ++f)
      faces[4 * static_cast<size_t>(p) + f] = {
          sortedTriple(pieces[p][kTetFace[f][0]], pieces[p][kTetFace[f][1]], pieces[p][kTetFace[f][2]]), p, f};

  auto cornerOf = [&](int p, int node) {
    for (int k = 0; k < 4; ++k)
      if (pieces[p][k] == node) return k;
    return 0;
  };
  std::vector<std::pair<size_t, size_t>> gluedPairs, openPairs;
  std::vector<std::uint8_t> openApart;
  std::vector<size_t> single;
  std::vector<std::uint8_t> hasParticle(np, 0);
  for (int p = 0; p < np; ++p)
    for (int n : pieces[p]) hasParticle[p] |= n < particleCount;
  // Passes: classify and emit; where a face between two particle groups still pinches the surface
  // (a piece of one group wedged between pieces of another around an edge), a particle-free piece
  // there joins the group across that face, and the pass repeats. Pieces with particle corners
  // never change group.
  auto faceVerts = [&](const FaceRec& f) {
    return Tri{cornerVertex[f.piece][kTetFace[f.face][0]], cornerVertex[f.piece][kTetFace[f.face][1]],
               cornerVertex[f.piece][kTetFace[f.face][2]]};
  };
  std::vector<std::uint8_t> pinched, heldClosed;
  std::vector<size_t> emitted;
  bool any = false;
  for (int pass = 0;; ++pass) {
    // Classify face pairs; then re-anchor groups of pieces that openings would leave without any
    // particle corner (slivers between cracks) to the neighbour across their first open face, and
    // classify again. Bounded rounds; each one only merges such orphans.
    for (int round = 0; round < 8; ++round) {
      gluedPairs.clear();
      openPairs.clear();
      openApart.clear();
      single.clear();
      for (size_t a = 0; a < faces.size(); ++a) {
        const int nb = faceNeighbour[a / 4][a % 4];
        if (nb < 0) {
          single.push_back(a);
          continue;
        }
        const size_t b = static_cast<size_t>(nb);
        if (b < a) continue;  // each pair once, from its lower face
        const FaceRec& fa = faces[a];
        const FaceRec& fb = faces[b];
        // A crack face opens once the particles its pieces follow share no cluster; any face opens
        // between pieces following different particle groups, so fragments follow the groups.
        const int aa = anchor[fa.piece], ab = anchor[fb.piece];
        const bool crack = faceTag[fa.piece][fa.face] == kFaceFracture && faceTag[fb.piece][fb.face] == kFaceFracture;
        const bool apart = particleGroup && (*particleGroup)[aa] != (*particleGroup)[ab];
        const bool open = apart || (crack && !shareCluster(memberships, aa, ab));
        (open ? openPairs : gluedPairs).emplace_back(a, b);
        if (open) openApart.push_back(apart);
      }
      // Within one particle group a crack opens only as a slit: a crack face that would cut pieces off
      // from the rest of their group stays closed (Kruskal order over the faces: deterministic).
      Dsu joined(static_cast<size_t>(np));
      for (const auto& [a, b] : gluedPairs) joined.unite(faces[a].piece, faces[b].piece);
      std::vector<std::pair<size_t, size_t>> stillOpen;
      std::vector<std::uint8_t> stillApart;
      for (size_t k = 0; k < openPairs.size(); ++k) {
        const int pa = faces[openPairs[k].first].piece, pb = faces[openPairs[k].second].piece;
        if (!openApart[k] && joined.find(pa) != joined.find(pb)) {
          joined.unite(pa, pb);
          gluedPairs.push_back(openPairs[k]);
        } else {
          stillOpen.push_back(openPairs[k]);
          stillApart.push_back(openApart[k]);
        }
      }
      openPairs.swap(stillOpen);
      openApart.swap(stillApart);
      std::vector<std::uint8_t> rootHasParticle(np, 0);
      for (int p = 0; p < np; ++p) rootHasParticle[joined.find(p)] |= hasParticle[p];
      std::vector<int> adopt(np, -1);  // orphan root → anchor to take
      bool orphans = false;
      for (const auto& [a, b] : openPairs) {
        const int pa = faces[a].piece, pb = faces[b].piece;
        const int ra = joined.find(pa), rb = joined.find(pb);
        if (!rootHasParticle[ra] && rootHasParticle[rb] && adopt[ra] < 0) adopt[ra] = anchor[pb], orphans = true;
        if (!rootHasParticle[rb] && rootHasParticle[ra] && adopt[rb] < 0) adopt[rb] = anchor[pa], orphans = true;
      }
      if (!orphans) break;
      for (int p = 0; p < np; ++p)
        if (const int r = joined.find(p); adopt[r] >= 0) anchor[p] = adopt[r];
    }

    // An open crack face whose vertices are all still held together elsewhere would pinch the surface
    // into a non-manifold edge; such faces stay closed until their neighbourhood opens too.
    heldClosed.assign(openPairs.size(), 0);
    // Corner slots joined through closed faces; each round only adds the faces it holds closed
    // (vertex classes depend on the unions made, not their order).
    Dsu slots(static_cast<size_t>(np) * 4);
    auto glue = [&](const FaceRec& fa, const FaceRec& fb) {
      for (int n : fa.key) slots.unite(fa.piece * 4 + cornerOf(fa.piece, n), fb.piece * 4 + cornerOf(fb.piece, n));
    };
    for (const auto& [a, b] : gluedPairs) glue(faces[a], faces[b]);
    for (int round = 0;; ++round) {
      // Surface vertices: one per class of corner slots.
      cornerVertex.assign(np, {-1, -1, -1, -1});
      vertexNode.clear();
      vertexParent.clear();
      vertexOffset.clear();
      std::vector<int> rootVertex(static_cast<size_t>(np) * 4, -1);
      std::vector<double> parentDist;
      for (int p = 0; p < np; ++p)
        for (int k = 0; k < 4; ++k) {
          const int r = slots.find(p * 4 + k);
          if (rootVertex[r] < 0) {
            rootVertex[r] = static_cast<int>(vertexNode.size());
            vertexNode.push_back(pieces[p][k]);
            vertexParent.push_back(-1);
            parentDist.push_back(std::numeric_limits<double>::infinity());
          }
          const int v = rootVertex[r];
          cornerVertex[p][k] = v;
          const int node = pieces[p][k];
          if (node < particleCount) {
            vertexParent[v] = node;
            parentDist[v] = 0;
          } else {
            const double dd = (particleRest[anchor[p]] - nodeRest[node]).squaredNorm();
            if (dd < parentDist[v] || (dd == parentDist[v] && anchor[p] < vertexParent[v])) {
              parentDist[v] = dd;
              vertexParent[v] = anchor[p];
            }
          }
        }
      vertexOffset.resize(vertexNode.size());
      for (size_t v = 0; v < vertexNode.size(); ++v)
        vertexOffset[v] = nodeRest[vertexNode[v]] - particleRest[vertexParent[v]];

      // Surface faces: unmatched faces, and both sides of each open crack face pair.
      emitted = single;
      for (size_t k = 0; k < openPairs.size(); ++k) {
        if (heldClosed[k]) continue;
        Tri ta = faceVerts(faces[openPairs[k].first]), tb = faceVerts(faces[openPairs[k].second]);
        std::sort(ta.begin(), ta.end());
        std::sort(tb.begin(), tb.end());
        if (ta == tb) continue;  // every vertex still shared: the two faces coincide and cancel
        emitted.push_back(openPairs[k].first);
        emitted.push_back(openPairs[k].second);
      }
      std::vector<std::pair<std::pair<int, int>, size_t>> directed;
      for (size_t i : emitted) {
        const Tri t = faceVerts(faces[i]);
        for (int k = 0; k < 3; ++k) directed.push_back({{t[k], t[(k + 1) % 3]}, i});
      }
      std::sort(directed.begin(), directed.end());
      pinched.assign(faces.size(), 0);
      any = false;
      for (size_t i = 1; i < directed.size(); ++i)
        if (directed[i].first == directed[i - 1].first) {
          pinched[directed[i].second] = pinched[directed[i - 1].second] = 1;
          any = true;
        }
      if (!any || round > 64) break;
      bool changed = false;
      for (size_t k = 0; k < openPairs.size(); ++k)
        if (!heldClosed[k] && !openApart[k] && (pinched[openPairs[k].first] || pinched[openPairs[k].second])) {
          heldClosed[k] = 1, changed = true;  // pieces of different groups never glue again
          glue(faces[openPairs[k].first], faces[openPairs[k].second]);
        }
      if (!changed) break;
    }
    if (!any || pass >= 16) break;
    std::vector<int> adopt(np, -1);
    bool moved = false;
    for (size_t k = 0; k < openPairs.size(); ++k) {
      if (!openApart[k] || !(pinched[openPairs[k].first] || pinched[openPairs[k].second])) continue;
      const int pa = faces[openPairs[k].first].piece, pb = faces[openPairs[k].second].piece;
      // The particle-free piece moves; of two particle-free pieces, the higher-numbered one.
      int from = -1, to = -1;
      if (!hasParticle[pa] && (hasParticle[pb] || pa > pb)) from = pa, to = pb;
      else if (!hasParticle[pb]) from = pb, to = pa;
      if (from < 0 || adopt[from] >= 0) continue;
      adopt[from] = anchor[to];
      moved = true;
    }
    if (!moved) break;
    for (int p = 0; p < np; ++p)
      if (adopt[p] >= 0) anchor[p] = adopt[p];
  }
  Dsu frag(static_cast<size_t>(np));
  for (const auto& [a, b] : gluedPairs) frag.unite(faces[a].piece, faces[b].piece);
  for (size_t k = 0; k < openPairs.size(); ++k)
    if (heldClosed[k]) frag.unite(faces[openPairs[k].first].piece, faces[openPairs[k].second].piece);

  // Fragments numbered by lowest piece.
  pieceFragment.assign(np, -1);
  std::vector<int> rootFragment(np, -1);
  fragmentCount = 0;
  for (int p = 0; p < np; ++p) {
    const int r = frag.find(p);
    if (rootFragment[r] < 0) rootFragment[r] = fragmentCount++;
    pieceFragment[p] = rootFragment[r];
  }

  surfaceTriangles.clear();
  surfaceKind.clear();
  surfaceFragment.clear();
  std::sort(emitted.begin(), emitted.end(), [&](size_t a, size_t b) {
    return faces[a].piece != faces[b].piece ? faces[a].piece < faces[b].piece : faces[a].face < faces[b].face;
  });
  for (size_t i : emitted) {
    const FaceRec& f = faces[i];
    surfaceTriangles.push_back(faceVerts(f));
    // Faces exposed by separation (crack faces, or inner faces a crack opened) are fracture faces.
    surfaceKind.push_back(faceTag[f.piece][f.face] == kFaceExterior ? SurfaceFaceKind::Exterior : SurfaceFaceKind::Fracture);
    surfaceFragment.push_back(pieceFragment[f.piece]);
  }
}

}  // namespace cleave
