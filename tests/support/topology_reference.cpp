// The from-scratch reference of FractureGeometry::rebuildTopology: every pinch round re-derives every
// surface vertex, emitted face and directed edge of the body. rebuildTopology gives the same result
// bit for bit, re-deriving only what the faces held closed in each round change; tests compare the two.
#include "topology_reference.h"

#include <algorithm>
#include <limits>

#include "fracture/fracture_topology_util.h"
#include "fracture/pinch_split.h"

namespace cleave {

using namespace fracture_detail;  // the topology steps shared with the from-scratch reference

void rebuildTopologyFromScratch(FractureGeometry& g, const ParticleMemberships& memberships,
                                const std::vector<Vec3>& particleRest, const std::vector<int>* particleGroup) {
  const int np = static_cast<int>(g.pieces.size());
  // Face i = 4·piece + face; pairs come from the maintained adjacency (no global sort).
  if (g.faceNeighbour.size() != g.pieces.size()) g.rebuildAdjacency(static_cast<int>(g.originPieces.size()));
  // Every particle group follows some pieces before the faces between groups are classified (L1).
  if (particleGroup) fracture_detail::anchorPiecesInEveryGroup(g.pieces, g.particleCount, *particleGroup, g.anchor);
  std::vector<FaceRecord> faces(static_cast<size_t>(np) * 4);
  for (int p = 0; p < np; ++p)
    for (int f = 0; f < 4; ++f)
      faces[4 * static_cast<size_t>(p) + f] = {
          sortedTriple(g.pieces[p][kTetFace[f][0]], g.pieces[p][kTetFace[f][1]], g.pieces[p][kTetFace[f][2]]), p, f};

  FacePairs pairs;
  TopologyScratch own;  // the reference keeps nothing between calls
  std::vector<std::uint8_t> hasParticle;
  piecesHoldingParticles(g, hasParticle);
  // Classify and emit; where a crack face inside a group pinches the surface, hold it closed (rounds);
  // a pinch on faces between groups is split per sheet after the rounds.
  std::vector<std::uint8_t> pinched, heldClosed;
  std::vector<size_t> emitted;
  bool any = false;
  classifyFacePairs(faces.size(), g.faceNeighbour, g.faceTag, memberships, particleGroup, hasParticle, g.anchor, pairs, own);

  // An open crack face whose vertices are all still held together elsewhere would pinch the surface
  // into a non-manifold edge; such faces stay closed until their neighbourhood opens too.
  heldClosed.assign(pairs.open.size(), 0);
  // Corner slots joined through closed faces; each round only adds the faces it holds closed
  // (vertex classes depend on the unions made, not their order).
  Dsu slots(static_cast<size_t>(np) * 4);
  auto glue = [&](const FaceRecord& fa, const FaceRecord& fb) {
    for (int n : fa.key) slots.unite(fa.piece * 4 + cornerOf(g.pieces[fa.piece], n), fb.piece * 4 + cornerOf(g.pieces[fb.piece], n));
  };
  for (const auto& [a, b] : pairs.glued) glue(faces[a], faces[b]);
  for (int round = 0;; ++round) {
    // Surface vertices: one per class of corner slots.
    numberSurfaceVertices(g, slots, particleRest);

    // Surface faces: unmatched faces, and both sides of each open crack face pair.
    emitted.assign(pairs.single.begin(), pairs.single.end());
    for (size_t k = 0; k < pairs.open.size(); ++k) {
      if (heldClosed[k]) continue;
      Tri ta = faceVertices(g, faces[pairs.open[k].first]), tb = faceVertices(g, faces[pairs.open[k].second]);
      std::sort(ta.begin(), ta.end());
      std::sort(tb.begin(), tb.end());
      if (ta == tb) continue;  // every vertex still shared: the two faces coincide and cancel
      emitted.push_back(pairs.open[k].first);
      emitted.push_back(pairs.open[k].second);
    }
    std::vector<std::pair<std::pair<int, int>, size_t>> directed;
    for (size_t i : emitted) {
      const Tri t = faceVertices(g, faces[i]);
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
    if (!any || round > kMaxPinchRounds) break;
    bool changed = false;
    for (size_t k = 0; k < pairs.open.size(); ++k)
      if (!heldClosed[k] && !pairs.openApart[k] && (pinched[pairs.open[k].first] || pinched[pairs.open[k].second])) {
        heldClosed[k] = 1, changed = true;  // pieces of different groups never glue again
        glue(faces[pairs.open[k].first], faces[pairs.open[k].second]);
      }
    if (!changed) break;
  }
  labelFragments(g, pairs, heldClosed);

  std::vector<std::uint8_t> emittedFlag(faces.size(), 0);
  for (size_t i : emitted) emittedFlag[i] = 1;
  std::vector<size_t> pinchedFaces;
  for (size_t i = 0; i < faces.size(); ++i)
    if (pinched[i]) pinchedFaces.push_back(i);
  const size_t unsplit = g.vertexNode.size();
  g.pinchedFacesLeft = splitPinchedVertices(g, emittedFlag, pinchedFaces);
  g.pinchVerticesSplit = static_cast<int>(g.vertexNode.size() - unsplit);
  // Its own emission (the pass's walks the split corners with one cursor; here a search per face).
  g.surfaceTriangles.clear();
  g.surfaceKind.clear();
  g.surfaceFragment.clear();
  for (size_t i = 0; i < emittedFlag.size(); ++i) {
    if (!emittedFlag[i]) continue;
    const int p = static_cast<int>(i / 4), f = static_cast<int>(i % 4);
    g.surfaceTriangles.push_back(surfaceFaceVertices(g, i));
    g.surfaceKind.push_back(g.faceTag[p][f] == kFaceExterior ? SurfaceFaceKind::Exterior : SurfaceFaceKind::Fracture);
    g.surfaceFragment.push_back(g.pieceFragment[p]);
  }
}

}  // namespace cleave
