// Fracture phases of a step: detection (§3), cluster splitting and tetrahedra division (§4–6),
// and the surface of the pieces (positions of fracture-surface vertices, eq. 2).
#pragma once

#include <memory>
#include <vector>

#include "cleave/body_asset.h"
#include "cleave/fracture.h"
#include "cleave/rotation.h"
#include "cleave/settings.h"
#include "cleave/tasks.h"
#include "dropped_on_copy.h"
#include "fracture_geometry.h"

namespace cleave {

struct BodyState;

struct CrackPlane {
  Vec3 restPoint;   // m, rest space
  Vec3 restNormal;  // unit, rest space
  double radius;  // rest radius of the broken cluster (m)
};

// Fracture detection's result for a candidate cluster (scratch of detectAndSplit, reused from step to
// step; set for candidates only).
struct StretchProbe {
  StretchInfo info;    // principal stretch of F
  double stretch = 0;  // σ₁ − 1, or toughness/compressiveToughness × (1 − σ₃) if larger
};

// What a split writes its new cluster table and per-cluster arrays into: swapped with the arrays they
// replace, so a split step reuses the last split's storage instead of allocating and first-touching it
// afresh (every fresh page costs a page fault when first written).
// Holds no state: everything is overwritten before it is read, so a copy of the body leaves it out.
// prepareFracture touches it at load.
struct SplitBuffers {
  // The body's own cluster table when s.clusters points at it. A split overwrites it in place (after
  // swapping the new table in from `spare`) only while nothing else shares it (a copied body, a snapshot
  // restore or the asset's table get a new one instead).
  std::shared_ptr<Clusters> owned;
  Clusters spare;
  std::vector<std::uint8_t> cooling;
  std::vector<Quat> warm;
  std::vector<Mat3> rotation;
  std::vector<Vec3> centre;
  std::vector<int> stamp, planOf, carriedFrom;
  std::vector<std::vector<int>> planSeeds, planSides;  // per crack: its region's tets, the split clusters' particles
};

// Which clusters hold a held particle (pinned, asleep or carried), so detection skips them: marked
// afresh only when the held particles or the clusters changed since, not every step (a pass over the
// held particles' memberships, most of a body pinned over its length).
struct GrippedClusters {
  std::vector<std::uint8_t> cluster;  // #C: 1 when gripped
  std::vector<std::uint8_t> held;     // #P: BodyState::held when `cluster` was marked
  bool valid = false;                 // false once the clusters changed (a split)
};

// updateSurface's lists that follow from the topology alone and its per-step rotations: a cache of the
// geometry, rebuilt whenever the topology changes (surfaceStep = -1, as after a split, a first build or a
// snapshot restore) or the body was copied (`built` false), so it holds nothing a snapshot must carry.
struct SurfaceScratch {
  bool built = false;               // the lists below follow the topology of FractureState::surfaceStep
  PageArray<int> rotationSlot;      // #S: the slot of the vertex's parent's mean rotation, -1 on its parent
  PageArray<int> slotParticle;      // per slot: the parent particle
  PageArray<int> slotOfParticle;    // #P: the particle's slot, or -1
  PageArray<int> particleVertexStart;  // #P + 1: particle i's vertices are particleVertex[start[i], start[i+1])
  PageArray<int> particleVertex;       // #S: the vertices by parent particle, ascending within one
  std::vector<Mat3> meanRotation;   // per slot, this step: its particle's cluster rotations summed, re-orthonormalised
  std::vector<int> vertexTriangleStart;  // #S + 1: vertex v's triangles are vertexTriangle[start[v], start[v+1])
  std::vector<int> vertexTriangle;       // 3 per triangle, ascending within a vertex (twice where it is twice a corner)
  std::vector<Vec3> triangleNormal;      // per triangle, this step: its cross product (twice its area, outward)
};

// detectAndSplit's per-cluster and per-particle arrays, written afresh in every detection (the step's last
// pass may fill `relative`) before they are read: a copy of the body leaves them out.
struct DetectionScratch {
  std::vector<StretchProbe> probes;     // #C: set for candidates
  std::vector<std::uint8_t> tested;     // #C: big enough, massive, not gripped
  std::vector<std::uint8_t> candidate;  // #C: tested, not cooling, strain > toughness
  std::vector<Vec3> relative;           // #P: positions relative to the reference particle
};

struct FractureState {
  std::vector<std::uint8_t> cooling;  // #C: split recently; breaks again only past the deformation limit until its strain < toughness
  std::vector<FractureEvent> events;  // of the last step
  std::vector<CrackPlane> cracks;     // every crack so far (for normal smoothing)
  bool geometryReady = false;         // surface fields current (pieces built too, unless none cut yet)
  FractureGeometry geometry;
  BodySurface surface;                // cached; positions valid for surfaceStep
  std::int64_t surfaceStep = -1;      // -1: the topology changed since `surface` was last filled
  DroppedOnCopy<SurfaceScratch> surfaceScratch;
  DroppedOnCopy<DetectionScratch> detection;
  DroppedOnCopy<GrippedClusters> gripped;  // detection cache (a copy marks afresh)
  double meanEdge = 0;                // cache: meanEdgeLength of the asset's mesh (0: not taken yet)
  DroppedOnCopy<SplitBuffers> split;
};

// Tests every cluster, splits the most stretched one (and all past the deformation limit) with the
// clusters overlapping it, and divides the pieces they own. Updates the state's clusters.
// Detection runs on `tasks` (clusters are independent; the candidates are then ordered serially, so
// the result does not depend on the thread count); splitting is serial. relativeTaken: the step's last
// pass has filled FractureState::detection.relative (fracture_inputs.h).
void detectAndSplit(BodyState& s, const BodyAsset& asset, const BodySettings& settings,
                    TaskSystem& tasks = serialTaskSystem(), bool relativeTaken = false);

// Makes sure the piece geometry exists and its topology matches the clusters.
void ensureGeometry(BodyState& s, const BodyAsset& asset);

// At load (Body::prepareFracture): the body takes its own copy of the cluster table and the split
// buffers are sized and touched, with `headroom` × the current cluster and cluster-tet counts, so the
// first splits do not pay for first-touch page faults. Results are unchanged.
void prepareSplitBuffers(BodyState& s, double headroom);

// Makes sure the surface fields of the geometry match the clusters; before the first split they come
// from the mesh (buildUncutSurface) and the pieces stay unbuilt.
void ensureSurfaceTopology(BodyState& s, const BodyAsset& asset);

// Recomputes surface positions and normals from the particles (eq. 2: x_parent + R̄ u⁰, R̄ the
// re-orthonormalised mean rotation of the parent's clusters). Mean rotations and positions run on
// `tasks`; the result does not depend on the thread count. positionsTaken: the step's last pass has
// placed them (fracture_inputs.h), kept unless the topology changed since.
void updateSurface(BodyState& s, const BodyAsset& asset, TaskSystem& tasks = serialTaskSystem(),
                   bool positionsTaken = false);

}  // namespace cleave
