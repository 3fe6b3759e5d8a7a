// FractureGeometry: the body as pieces (tets over nodes) that planes divide, and the surface they bound.
//
// Nodes are the mesh's particles (node i = particle i for i < #V) and the points where cracks cut
// edges. Pieces start as the mesh's tets; a crack plane divides every piece it crosses in the
// seeds into tets (tet_division.h), with one node per cut edge so neighbours always share faces. Whether a piece face is open is decided afterwards: a face on a crack plane opens when the
// particles its two pieces follow ("anchors") no longer share a cluster. Each node is then split
// into one surface vertex per group of pieces around it joined through closed faces; the surface is
// the set of piece faces left unmatched, which is closed by construction.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "cleave/clusters.h"
#include "cleave/fracture.h"
#include "dropped_on_copy.h"
#include "page_array.h"
#include "tet_division.h"

namespace cleave {

// Fracture nodes this close to a new crack plane (× the mesh's mean edge length) are reused by it
// (§5.2) rather than cut around.
constexpr double kFractureNodeReuse = 0.1;

// One face of one piece: its sorted node triple, the piece and the face (opposite corner) index.
struct FaceRecord {
  std::array<int, 3> key;
  int piece;
  int face;
};

// Faces as index pairs into the face records (lower index first), in ascending order of that index.
struct FacePairs {
  PageArray<std::pair<size_t, size_t>> glued;  // closed faces (pieces stay joined across them)
  PageArray<std::pair<size_t, size_t>> open;   // crack faces that open, and faces between groups
  PageArray<std::uint8_t> openApart;           // per open pair: 1 if it lies between particle groups
  PageArray<size_t> single;                    // faces without a neighbour (the body's boundary)
};

// The face pairs by raw kind (glued, open, open between groups: before the slit rule), kept between
// topology calls and between the classification's rounds. A kind depends only on the pair's faces, its
// pieces' anchors and those anchors' clusters and groups, so a round classifies again only the pairs
// touching a piece that was cut or retagged, re-anchored, or anchored to a particle whose clusters or
// group changed, and patches the lists there (no pass over every face). Exact: the lists it keeps are
// the ones a full classification would give, in the same order.
struct RawPairCache {
  bool valid = false;
  FacePairs lists;                    // ascending by lower face, as a full classification lists them
  PageArray<int> anchor;              // per piece: its anchor when its pairs were classified
  PageArray<int> memberOffsets, memberClusters;  // the memberships then
  PageArray<int> clusterOffsets, clusterParticles;  // and each cluster's particles (ascending)
  PageArray<int> group;               // the particle groups then
  bool grouped = false;               // whether groups were given
};
constexpr std::uint8_t kRawGlued = 1, kRawOpen = 2, kRawApart = 3;

// One face's surface state before a pinch round changed it (rebuildTopology puts it back after the pass).
struct FaceStateUndo {
  size_t face;
  std::uint8_t emitted, pinched;
  std::array<std::uint8_t, 3> edgeShared;
};

// Working storage of cutByPlane and the topology pass, kept between calls so that a fracture step does not allocate
// (and first-touch) its per-face and per-piece arrays afresh: every fresh page costs a page fault when first
// written, a reused one none. The arrays sized by the face, piece or node count are PageArrays, whose growth
// faults only the pages grown into. Holds no state: every array is overwritten before it is read.
struct TopologyScratch {
  FacePairs pairs;
  PageArray<std::pair<size_t, size_t>> stillOpen;  // the slit rule's open pairs that stay open
  PageArray<std::uint8_t> stillApart;              // and their openApart flags
  PageArray<std::uint8_t> closed, heldClosed, hasParticle, rootHasParticle, wasEmitted;
  PageArray<int> candidatePair, joined, adopt, rootVertex, fragments, rootFragment, piecePosition;
  std::vector<int> previousFragment;  // swapped with FractureGeometry::pieceFragment
  PageArray<double> parentDistance;
  PageArray<std::uint32_t> faceMark;  // faceMark[i] == faceMarkStamp: face i already listed
  PageArray<std::uint8_t> nodeMark;   // node already listed as changed
  PageArray<std::uint8_t> particleChanged;  // classifyFacePairs': particles whose clusters or group changed
  PageArray<int> clusterOffsets, clusterParticles, clusterThen;  // and the clusters now, each's match then
  PageArray<int> stalePieces, crackStalePieces;  // classifyFacePairs' pieces to classify again (at crack faces)
  PageArray<size_t> involvedFaces;              // their faces and those faces' partners, ascending
  PageArray<std::uint64_t> involvedMark;        // the same as one bit per face
  FacePairs inserted;                           // their pairs classified afresh
  // updateSurfaceVertices': the nodes and slots re-derived, each slot's new vertex, the new arrays
  std::vector<int> redoNodes, redoVertex, newVertexNode, newVertexParent, newVertexHead, pinchNodes, numberNodes;
  std::vector<std::pair<int, int>> redoSlots, redoClasses;
  std::vector<Vec3> newVertexOffset;
  // rebuildTopology's surface edges and faces re-derived around changed nodes (updateAround) and the
  // faces each pinch round holds closed
  PageArray<std::pair<std::pair<int, int>, size_t>> directed;
  PageArray<std::pair<int, int>> touchedEdges;
  PageArray<int> touchedNodes, edgePieces;
  PageArray<size_t> touchedFaces, newlyHeld;
  // rebuildTopology's log of the pinch rounds' changes to the cached surface state (see FaceStateUndo),
  // as (slot, its class before) for the slot classes; faces and nodes logged (all 0 between calls)
  std::vector<FaceStateUndo> undoFaces;
  std::vector<std::pair<int, int>> undoSlots;
  PageArray<std::uint8_t> faceLogged, nodeLogged;
  std::uint32_t faceMarkStamp = 0;
  // cutByPlane's
  std::vector<double> nodeDistance;
  PageArray<std::uint8_t> nodeKnown, pieceMark;
};

struct FractureGeometry {
  int particleCount = 0;
  // Nodes.
  std::vector<Vec3> nodeRest;                 // rest position (m)
  std::vector<std::vector<int>> nodePieces;   // pieces using each node, ascending
  // Pieces.
  std::vector<Tet> pieces;                    // node ids, positively oriented in rest space
  std::vector<std::array<std::uint8_t, 4>> faceTag;  // FaceTag of the face opposite each corner
  std::vector<int> origin;                    // original mesh tet
  std::vector<int> anchor;                    // particle the piece follows
  std::vector<std::vector<int>> originPieces; // original tet → its pieces
  // Face adjacency: faceNeighbour[p][f] = 4·q + g when face f of piece p is face g of piece q, −1 on
  // the boundary. Kept up to date by cutByPlane for the pieces it touches only (and their neighbours'
  // entries), so rebuildTopology needs no global face sort; rebuildAdjacency derives it from scratch
  // and gives the same table.
  std::vector<std::array<int, 4>> faceNeighbour;
  int cutCount = 0;                           // planes applied

  // What rebuildTopology keeps between calls so that the next call re-derives the raw pair kinds, the
  // surface vertices and the surface faces only around what changed (before the pinch rounds: the
  // rounds start from the same state each call). cutByPlane records the pieces and nodes it changes;
  // faces whose closed/open state changed are found by comparison. Not valid = derive everything.
  struct TopologyCache {
    bool valid = false;
    int pieceCount = 0;                       // pieces at the last call (faces 4·piece + face)
    PageArray<std::uint8_t> closed;           // face closed by its classification
    PageArray<int> slotClass;                 // corner slot 4·piece + corner → lowest slot joined to it
    PageArray<std::uint8_t> emitted;          // face on the surface
    PageArray<std::uint8_t> edgeShared;       // 3·face + edge: directed edge also on another surface face
    PageArray<std::uint8_t> pinched;          // face emitted with an edge shared (see edgeShared)
    long pinchedCount = 0;                    // faces pinched
    std::vector<int> changedPieces, changedNodes;  // by cutByPlane since the last call (cut or retagged)
    RawPairCache raw;                         // classifyFacePairs' raw pair kinds
    PageArray<std::uint8_t> hasParticle;      // per piece: 1 if a corner is a particle
    // The last numbering of the surface vertices (before the pinch split), renamed by the next call
    // outside the nodes that changed (surface_vertex_update.h).
    bool numbered = false;
    int vertexCount = 0, numberedPieces = 0;
    std::vector<int> vertexHead;              // per vertex: its lowest slot
    PageArray<int> numberedAnchor;            // per piece: its anchor then
    std::vector<int> pinchNodes;              // nodes whose classes that call's pinch rounds changed
  };
  DroppedOnCopy<TopologyCache> topologyCache;  // a copied body derives its first topology from scratch
  DroppedOnCopy<TopologyScratch> scratch;

  // Derived by rebuildTopology().
  PageArray<std::array<int, 4>> cornerVertex;  // surface vertex of each piece corner
  std::vector<int> vertexNode;                // surface vertex → node
  std::vector<int> vertexParent;              // surface vertex → particle it follows
  std::vector<Vec3> vertexOffset;             // rest offset u⁰ from the parent particle (m)
  std::vector<int> pieceFragment;             // fragment id of each piece
  int fragmentCount = 0;
  std::vector<Tri> surfaceTriangles;          // in surface-vertex ids
  std::vector<SurfaceFaceKind> surfaceKind;
  std::vector<int> surfaceFragment;
  // Where faces between groups pinched the surface (an edge carrying more than two faces of a fragment),
  // the vertices at that edge are split per sheet (pinch_split.h): the corners that take a new vertex,
  // as (3·face + corner of the face, vertex), ascending; pinchVerticesSplit counts the new vertices.
  std::vector<std::pair<size_t, int>> splitCorners;
  int pinchVerticesSplit = 0;
  // Surface faces at the split vertices still open after the split (a directed edge there used twice or
  // without its reverse: some fragment's surface not closed); 0 when every fragment is closed.
  int pinchedFacesLeft = 0;

  void initialise(const std::vector<Vec3>& rest, const std::vector<Tet>& tets, const std::vector<Tri>& boundary);

  // Divides the pieces of `seedTets` (original tet ids) crossed by the rest-space plane through `point`
  // with unit `normal`. Pieces outside them that share a cut edge are refined without a crack (faces
  // triangulated by the same rule, coned to their centroid), so faces stay conforming and a crack
  // stays a local patch whose edge is the crack front.
  // Anchors of new pieces: the nearest particle corner on their side, else the parent's anchor if on
  // their side, else the nearest of `sideParticles` (particles of the split clusters) on their side.
  // Particles within snapDistance of the plane count as on its + side; fracture nodes within
  // max(snapDistance, reuseDistance) lie on it and are reused (§5.2), and faces of three such nodes
  // between pieces on the two sides become crack faces.
  // With piecesPerTet > 0, a crossed piece whose original tet already holds that many pieces is not
  // cut: the nodes of its side without particles (the nearer side if both have none) are put on the
  // plane, so the crack runs through them (FractureSettings::maxPiecesPerTet); *keptWhole lists them.
  // Returns the number of pieces divided.
  int cutByPlane(const Vec3& point, const Vec3& normal, const std::vector<int>& seedTets,
                 const std::vector<int>& sideParticles, const std::vector<Vec3>& particleRest,
                 double snapDistance, double reuseDistance = 0, int piecesPerTet = 0,
                 std::vector<int>* keptWhole = nullptr);

  // Recomputes open faces, surface vertices, fragments and surface triangles (classification and
  // fragments over every piece; surface vertices and faces re-derived only around pieces, nodes and
  // faces changed since the last call, see TopologyCache). `memberships` gives
  // each particle's clusters (a crack face opens when its two anchors share none); with
  // `particleGroup` (group id per particle, see particleGroups) every face between pieces anchored in
  // different groups opens too, so the surface's fragments are the groups that move apart; pieces
  // holding particles of several groups are first re-anchored so that every group owns pieces
  // (fracture_detail::anchorPiecesInEveryGroup).
  void rebuildTopology(const ParticleMemberships& memberships, const std::vector<Vec3>& particleRest,
                       const std::vector<int>* particleGroup = nullptr);

  // For tests: a pass to run instead of rebuildTopology's own (the from-scratch reference, so that a
  // copy of a body stepped with it checks a real run step by step). Null in every body.
  using TopologyPass = void (*)(FractureGeometry&, const ParticleMemberships&, const std::vector<Vec3>&,
                                const std::vector<int>*);
  TopologyPass topologyPassOverride = nullptr;

  // Rebuilds nodePieces, originPieces and faceNeighbour from pieces and origin (after a snapshot
  // restore; also the from-scratch reference for the incremental updates).
  void rebuildAdjacency(int originalTetCount);

  // Grows the capacity of the per-piece, per-face, per-node and surface arrays (and their working
  // storage) to `headroom` × their current sizes and touches it, so that the cracks that add up to that
  // many pieces do not pay for allocation and first-touch page faults. For load time
  // (Body::prepareFracture); contents are unchanged.
  void reserveGrowth(double headroom);

  double pieceRestVolume(int piece) const;
  void updateFaceNeighbours(const std::vector<int>& touched);  // re-pairs every face of these pieces
  int nodeCount() const { return static_cast<int>(nodeRest.size()); }
};

}  // namespace cleave
