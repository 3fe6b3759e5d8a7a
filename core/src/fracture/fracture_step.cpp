#include "fracture_step.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "body/body_state.h"
#include "fracture_inputs.h"
#include "cleave/rotation.h"
#include "solver/rotation_batch.h"
#include "solver/shape_matching.h"
#include "uncut_surface.h"

namespace cleave {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// Clusters per detection range: an F, a bound and (rarely) an SVD each, ~0.1–1 µs.
constexpr int kDetectionGrain = 64;
// Particles per range of the relative-position copy (the step's per-particle grain).
constexpr int kRelativeGrain = 128;
// Crack-vertex parents per range of the surface update (a rotation sum and a Newton polar rotation each,
// ~0.15 µs), surface vertices per range of their positions and normals (~3 ns each), and triangles per
// range of their cross products.
constexpr int kSurfaceSlotGrain = 16;
constexpr int kSurfaceVertexGrain = 1024;
constexpr int kSurfaceTriangleGrain = 2048;

// Directions where Aqq's eigenvalue is below this × its largest carry no stretch measure: members
// (nearly) on a plane or a line fix F only along their span (a split leaves such clusters).
constexpr double kSpanEigenRatio = 0.01;

// The directions a cluster's members span: Aqq's eigenvectors of eigenvalue ≥ kSpanEigenRatio × the largest
// (from Aqq⁻¹'s, whose kept eigenvalues are the inverses). `project`: some direction Aqq⁻¹ keeps is thinner,
// so F is measured as F·P, P the projector on the spanned ones; `rank`: how many are spanned.
struct ClusterSpan {
  int rank = 0;
  bool project = false;
  Mat3 projector = Mat3::Zero();
};

ClusterSpan clusterSpan(const Mat3& aqqInverse) {
  const Eigen::SelfAdjointEigenSolver<Mat3> es(aqqInverse);
  const Vec3 mu = es.eigenvalues();  // 1/λ, or 0 where the pseudo-inverse dropped λ (to rounding: ≪ 1e-13 × the largest)
  const double dropped = 1e-13 * mu.cwiseAbs().maxCoeff();
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  ClusterSpan span;
  for (int k = 0; k < 3; ++k)
    if (mu[k] > dropped) lo = std::min(lo, mu[k]), hi = std::max(hi, mu[k]), ++span.rank;
  if (!(hi * kSpanEigenRatio > lo)) return span;  // every direction Aqq⁻¹ keeps is spanned
  span.project = true;
  span.rank = 0;
  for (int k = 0; k < 3; ++k)
    if (mu[k] > dropped && mu[k] * kSpanEigenRatio <= lo) {
      span.projector += es.eigenvectors().col(k) * es.eigenvectors().col(k).transpose();
      ++span.rank;
    }
  return span;
}

struct Candidate {
  double stretch;
  int cluster;
  StretchInfo info;
};

struct SplitPlan {
  Vec3 point;
  Vec3 normal;
};

}  // namespace

void ensureGeometry(BodyState& s, const BodyAsset& asset) {
  FractureState& f = s.fracture;
  if (f.geometryReady && !f.geometry.pieces.empty()) return;
  if (f.geometry.pieces.empty()) f.geometry.initialise(asset.mesh.rest, asset.mesh.tets, asset.mesh.boundaryFaces);
  f.geometry.rebuildTopology(s.memberships, asset.mesh.rest, &s.group);  // kept with the clusters
  f.geometryReady = true;
  f.surfaceStep = -1;
}

void prepareSplitBuffers(BodyState& s, double headroom) {
  SplitBuffers& buf = s.fracture.split;
  if (!(buf.owned && s.clusters.get() == buf.owned.get())) {
    buf.owned = std::make_shared<Clusters>(*s.clusters);
    s.clusters = buf.owned;
  }
  const Clusters& c = *s.clusters;
  const auto room = [headroom](size_t n) { return static_cast<size_t>(std::ceil(headroom * static_cast<double>(n))) + 1; };
  // resize writes every element (the pages are touched), clear keeps the capacity.
  auto touch = [](auto& v, size_t n) {
    v.resize(n);
    v.clear();
  };
  const size_t nc = room(static_cast<size_t>(c.count()));
  touch(buf.spare.memberOffsets, nc + 1);
  touch(buf.spare.members, c.members.size());  // a split keeps the membership count
  touch(buf.spare.weights, c.members.size());
  touch(buf.spare.seeds, nc);
  touch(buf.spare.tetOffsets, nc + 1);
  touch(buf.spare.tets, room(c.tets.size()));
  touch(buf.cooling, nc);
  touch(buf.warm, nc);
  touch(buf.rotation, nc);
  touch(buf.centre, nc);
  touch(buf.carriedFrom, nc);
  touch(buf.planOf, nc);
  touch(buf.stamp, s.x.size());
  for (auto* v : {&buf.owned->memberOffsets, &buf.owned->seeds, &buf.owned->tetOffsets, &buf.owned->tets}) v->reserve(room(v->size()));
  s.fracture.cooling.reserve(nc);
  s.warmRotation.reserve(nc);
  s.rotation.reserve(nc);
  s.centre.reserve(nc);
}

void detectAndSplit(BodyState& s, const BodyAsset& asset, const BodySettings& settings, TaskSystem& tasks,
                    bool relativeTaken) {
  const FractureSettings& fs = settings.fracture;
  FractureState& f = s.fracture;
  f.events.clear();
  const int nc = s.clusters->count();
  f.cooling.resize(nc, 0);

  // Detection: principal stretch of F = Apq·Aqq⁻¹ of every cluster at the end-of-step positions, taken
  // relative to the body's reference particle (as Body::step takes its sums).
  auto t0 = Clock::now();
  const int particles = static_cast<int>(s.x.size());
  f.detection.relative.resize(particles);
  if (particles > 0 && !relativeTaken) {
    const Vec3 origin = s.x[s.referenceParticle];
    tasks.parallelFor(particles, kRelativeGrain, [&](int b, int e) {
      for (int i = b; i < e; ++i) f.detection.relative[i] = s.x[i] - origin;
    });
  }
  f.detection.probes.resize(nc);
  f.detection.tested.resize(nc);
  f.detection.candidate.resize(nc);
  // σ₁² = λmax(FᵀF) ≤ max row sum of |FᵀF| (Gershgorin circle theorem): clusters whose bound stays
  // below (1 + toughness)² by a margin far above the rounding of the bound and of the SVD (~1e-14
  // relative) cannot have σ₁ − 1 ≥ toughness, so they skip the SVD with the decision unchanged.
  const double below = (1 + fs.toughness) * (1 + fs.toughness) * (1 - 1e-9);
  // With compressiveToughness k, σ₃² = λmin(FᵀF) ≥ min row (diagonal − |off-diagonals|) (Gershgorin again):
  // above (1 − k)² by the same margin, 1 − σ₃ < k too. A squash counts toughness/k times its 1 − σ₃, so
  // ranking and the deformation limit compare both kinds in units of tension.
  const double kc = fs.compressiveToughness;
  const bool compression = kc > 0;
  const double above = compression ? (1 - kc) * (1 - kc) * (1 + 1e-9) : 0;
  const double squashScale = compression ? fs.toughness / kc : 0;
  // A cluster holding a held particle (pinned, asleep or carried) is gripped: its stretch is imposed, so
  // it does not break. Marked from the held particles' memberships (a pass over the particles, not over
  // every member), again only when the held particles or the clusters changed.
  GrippedClusters& grip = f.gripped;
  if (!grip.valid || grip.cluster.size() != static_cast<size_t>(nc) || grip.held != s.held) {
    grip.cluster.assign(nc, 0);
    for (int i = 0; i < particles; ++i)
      if (s.held[i])
        for (int e = s.memberships.offsets[i]; e < s.memberships.offsets[i + 1]; ++e) grip.cluster[s.memberships.cluster[e]] = 1;
    grip.held = s.held;
    grip.valid = true;
  }
  const std::vector<std::uint8_t>& gripped = grip.cluster;
  tasks.parallelFor(nc, kDetectionGrain, [&](int begin, int end) {
    // Blocks of one batch of cluster sums (clusterDeformationsBySums); their SVDs hold the FP environment once.
    constexpr int kBlock = kRotationBatch;
    for (int c0 = begin; c0 < end; c0 += kBlock) {
      Mat3 F[kBlock], deformation[kBlock];
      bool massive[kBlock];
      int which[kBlock];
      int m = 0;
      const int n = std::min(end - c0, kBlock);
      // F only for the runs of clusters not gripped (lane results do not depend on the batch: the same
      // bits), so a body held over most of its length pays detection for its free part.
      for (int r0 = c0; r0 < c0 + n;) {
        if (gripped[r0]) {
          ++r0;
          continue;
        }
        int r1 = r0 + 1;
        while (r1 < c0 + n && !gripped[r1]) ++r1;
        clusterDeformationsBySums(r0, r1 - r0, *s.clusters, s.clusterRest, f.detection.relative, deformation + (r0 - c0), massive + (r0 - c0));
        r0 = r1;
      }
      for (int c = c0; c < c0 + n; ++c) {
        f.detection.tested[c] = f.detection.candidate[c] = 0;
        const int k0 = s.clusters->memberOffsets[c], k1 = s.clusters->memberOffsets[c + 1];
        // One particle cannot stretch; a cluster below the size floor is tested against the limit only.
        if (k1 - k0 < 2 || !(s.clusterRest.mass[c] > 0)) continue;
        if (gripped[c]) continue;
        f.detection.tested[c] = k1 - k0 >= fs.minClusterSize;
        const Mat3& fc = deformation[c - c0];
        // FᵀF's six entries (dot products of F's columns) and its rows' sums of |entries|.
        const Vec3 a = fc.col(0), b = fc.col(1), d = fc.col(2);
        const double g00 = a.dot(a), g11 = b.dot(b), g22 = d.dot(d);
        const double g01 = std::abs(a.dot(b)), g02 = std::abs(a.dot(d)), g12 = std::abs(b.dot(d));
        const double row0 = g00 + g01 + g02, row1 = g01 + g11 + g12, row2 = g02 + g12 + g22;
        const bool tensionOutOfReach = std::max(row0, std::max(row1, row2)) < below;
        const bool compressionOutOfReach =
            !compression || std::min(g00 - g01 - g02, std::min(g11 - g01 - g12, g22 - g02 - g12)) > above;
        if (tensionOutOfReach && compressionOutOfReach) {
          if (f.cooling[c]) f.cooling[c] = 0;  // strain < toughness
          continue;
        }
        F[m] = fc;
        which[m++] = c;
      }
      StretchInfo info[kBlock];
      principalStretches(m, F, info);
      for (int j = 0; j < m; ++j) {
        const int c = which[j];
        // Members (nearly) on a plane or a line leave F undetermined across it: measured on the span only,
        // and the squash is the smallest singular value there (σ₃ of a flat cluster is 0, no squash).
        int rank = 3;
        if (info[j].singularValues[0] - 1 > fs.toughness || (compression && 1 - info[j].singularValues[2] > kc)) {
          const ClusterSpan span = clusterSpan(s.clusterRest.aqqInverse[c]);
          rank = span.rank;
          if (span.project) {
            const Mat3 spanned = F[j] * span.projector;
            principalStretches(1, &spanned, &info[j]);
          }
        }
        // A squash splits the cluster on a plane holding its squash axis u₃ (the normal u₁ is ⟂ u₃), as brittle
        // solids split axially under compression (Horii & Nemat-Nasser 1986, Phil. Trans. R. Soc. A 319).
        const double tension = info[j].singularValues[0] - 1;
        const double squash = rank > 0 ? 1 - info[j].singularValues[rank - 1] : 0;
        const double stretch = compression ? std::max(tension, squashScale * squash) : tension;
        // A cluster that split recently (cooling) or is below the size floor is spared the toughness test,
        // not the deformation limit: past it, it breaks whatever its history, or it would stretch into a
        // strand holding a torn body together.
        const int size = s.clusters->memberOffsets[c + 1] - s.clusters->memberOffsets[c];
        if (f.cooling[c] || size < fs.minClusterSize) {
          if (f.cooling[c] && stretch < fs.toughness) f.cooling[c] = 0;
          if (!(stretch > fs.deformationLimit)) continue;
        }
        if (stretch > fs.toughness) {
          f.detection.candidate[c] = 1;
          f.detection.probes[c] = {info[j], stretch};
        }
      }
    }
  });
  std::vector<Candidate> candidates;
  // (Flags in their own byte arrays: this serial scan reads 2 bytes a cluster, not each probe.)
  for (int c = 0; c < nc; ++c) {
    s.stats.clustersTested += f.detection.tested[c];
    if (f.detection.candidate[c]) candidates.push_back({f.detection.probes[c].stretch, c, f.detection.probes[c].info});
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    return a.stretch != b.stretch ? a.stretch > b.stretch : a.cluster < b.cluster;
  });
  s.stats.fractureDetectionMs = msSince(t0);
  if (candidates.empty()) return;

  // Splitting: the most stretched cluster and every one past the deformation limit, each with the
  // clusters overlapping it, by one rest-space plane per crack.
  t0 = Clock::now();
  const bool surfaces = fs.surfaces;
  if (surfaces) ensureGeometry(s, asset);
  if (!(f.meanEdge > 0)) f.meanEdge = meanEdgeLength(asset.mesh);  // a pass over every edge: once per body
  const double edge = f.meanEdge;
  const double snapEpsilon = 1e-7 * edge;
  const auto& rest = asset.mesh.rest;
  std::vector<int>& planOf = f.split.planOf;
  planOf.assign(nc, -1);
  std::vector<SplitPlan> plans;
  std::vector<std::vector<int>> planClusters;
  // The step's fracture budget: clusters split, crack planes and pieces in the cracks' regions (the
  // division and topology work). Past-limit clusters left over wait for the next steps (still strained,
  // they are candidates again), so a shatter spreads over frames; the most strained crack always runs.
  int budget = fs.maxSplitsPerStep;
  int crackBudget = fs.maxCracksPerStep;
  long pieceWork = 0;
  bool piecesSpent = false;
  std::vector<std::vector<int>>& planSeeds = f.split.planSeeds;
  std::vector<std::vector<int>>& planSides = f.split.planSides;
  for (size_t ci = 0; ci < candidates.size(); ++ci) {
    const Candidate& cand = candidates[ci];
    if (ci > 0 && cand.stretch <= fs.deformationLimit) break;
    const int b = cand.cluster;
    if (planOf[b] >= 0) continue;
    if (budget <= 0 || crackBudget <= 0 || piecesSpent) {
      ++s.stats.cracksDeferred;
      s.stats.piecesDeferred += piecesSpent ? 1 : 0;
      continue;
    }
    const Vec3 worldNormal = cand.info.worldDirection;
    Vec3 n = (s.rotation[b].transpose() * worldNormal).normalized();  // V⁰ = R⁻¹ u₁ (paper §2.3)
    Vec3 o = s.clusterRest.centre[b];
    double radius = 0;
    for (int k = s.clusters->memberOffsets[b]; k < s.clusters->memberOffsets[b + 1]; ++k)
      radius = std::max(radius, s.clusterRest.weightedOffset[k].offset().norm());
    // Whether the plane through `point` along `normal` leaves members of the broken cluster on both sides.
    auto splitsBroken = [&](const Vec3& point, const Vec3& normal) {
      bool pos = false, neg = false;
      for (int k = s.clusters->memberOffsets[b]; k < s.clusters->memberOffsets[b + 1]; ++k)
        ((rest[s.clusters->members[k]] - point).dot(normal) > -snapEpsilon ? pos : neg) = true;
      return pos && neg;
    };
    // A cluster that broke before, or one below the size floor, is here past the limit: it bridges a
    // crack and breaks along the nearest one (nearest plane, then its disc), as its own u₁ follows its few
    // members, not the pull. It keeps u₁ if that plane through its centre would not split it.
    if (f.cooling[b] || s.clusters->memberOffsets[b + 1] - s.clusters->memberOffsets[b] < fs.minClusterSize) {
      double nearest = std::numeric_limits<double>::infinity();
      Vec3 along = n;
      for (const CrackPlane& cp : f.cracks) {
        const Vec3 d = o - cp.restPoint;
        const double gap = std::abs(d.dot(cp.restNormal)) + std::max(0.0, d.norm() - cp.radius - radius);
        if (gap < nearest) nearest = gap, along = cp.restNormal.dot(n) >= 0 ? cp.restNormal : Vec3(-cp.restNormal);
      }
      if (splitsBroken(o, along)) n = along;
    }
    // §6: blend with the normals of nearby cracks (weight 0 = the paper).
    if (fs.crackSmoothing > 0) {
      Vec3 acc = Vec3::Zero();
      for (const CrackPlane& cp : f.cracks)
        if ((cp.restPoint - o).norm() < 2 * (radius + cp.radius)) acc += cp.restNormal.dot(n) >= 0 ? cp.restNormal : Vec3(-cp.restNormal);
      if (acc.norm() > 0) {
        const Vec3 blended = (1 - fs.crackSmoothing) * n + fs.crackSmoothing * acc.normalized();
        if (blended.norm() > 1e-6) n = blended.normalized();
      }
    }
    // §5.1: pass through the nearest existing fracture-surface vertex near the cluster centre (a node
    // on a crack face; the centroids of conforming refinement are not fracture-surface vertices).
    // The neighbourhood is the broken cluster itself: with a fixed radius of a fraction of an edge, a
    // large (2-ring) cluster breaking beside an unfinished crack, its centre a cluster radius away from
    // the front, starts a parallel crack instead of extending the front, and the crack steps.
    if (surfaces && fs.snapRadius > 0) {
      const FractureGeometry& g = f.geometry;
      double best = fs.snapRadius * radius;
      int bestNode = -1;
      for (int k = s.clusters->tetOffsets[b]; k < s.clusters->tetOffsets[b + 1]; ++k)
        for (int p : g.originPieces[s.clusters->tets[k]])
          for (int face = 0; face < 4; ++face) {
            if (g.faceTag[p][face] != kFaceFracture) continue;
            for (int c : kTetFace[face]) {
              const int node = g.pieces[p][c];
              const double dd = (g.nodeRest[node] - o).norm();
              if (dd < best || (dd == best && node < bestNode)) {
                best = dd;
                bestNode = node;
              }
            }
          }
      // A snapped plane that leaves every member on one side would not split the broken cluster (it would
      // stay stretched): the plane then keeps the cluster's centre.
      if (bestNode >= 0 && splitsBroken(g.nodeRest[bestNode], n)) o = g.nodeRest[bestNode];
    }
    // The broken cluster and its overlapping clusters, each split only if both sides keep members.
    std::vector<int> affected;
    for (int k = s.clusters->memberOffsets[b]; k < s.clusters->memberOffsets[b + 1]; ++k) {
      const int i = s.clusters->members[k];
      for (int e = s.memberships.offsets[i]; e < s.memberships.offsets[i + 1]; ++e) affected.push_back(s.memberships.cluster[e]);
    }
    std::sort(affected.begin(), affected.end());
    affected.erase(std::unique(affected.begin(), affected.end()), affected.end());
    std::vector<int> split;
    const int plan = static_cast<int>(plans.size());
    // Cluster c joins this crack if its members lie on both sides of the plane.
    auto splitIfStraddling = [&](int c) {
      bool pos = false, neg = false;
      for (int k = s.clusters->memberOffsets[c]; k < s.clusters->memberOffsets[c + 1]; ++k)
        ((rest[s.clusters->members[k]] - o).dot(n) > -snapEpsilon ? pos : neg) = true;
      if (pos && neg) {
        planOf[c] = plan;
        split.push_back(c);
        --budget;
      }
    };
    for (int c : affected) {
      if (planOf[c] >= 0 || budget <= 0) continue;
      splitIfStraddling(c);
    }
    // crackSpread: the crack goes on through the clusters that straddle its plane and overlap one it split,
    // that many overlaps further (breadth first, ascending within each hop).
    for (int hop = 0, from = 0; hop < fs.crackSpread && from < static_cast<int>(split.size()) && budget > 0; ++hop) {
      const int to = static_cast<int>(split.size());
      std::vector<int> next;
      for (int j = from; j < to; ++j)
        for (int k = s.clusters->memberOffsets[split[j]]; k < s.clusters->memberOffsets[split[j] + 1]; ++k) {
          const int i = s.clusters->members[k];
          for (int e = s.memberships.offsets[i]; e < s.memberships.offsets[i + 1]; ++e)
            if (planOf[s.memberships.cluster[e]] < 0) next.push_back(s.memberships.cluster[e]);
        }
      std::sort(next.begin(), next.end());
      next.erase(std::unique(next.begin(), next.end()), next.end());
      for (int c : next) {
        if (budget <= 0) break;
        splitIfStraddling(c);
      }
      from = to;
    }
    if (split.empty()) continue;
    if (surfaces) {
      // The crack's region: every tet touching a member of a split cluster, so the patch spans the whole
      // split region; its pieces are the crack's surface work.
      if (planSeeds.size() <= plans.size()) {
        planSeeds.resize(plans.size() + 1);
        planSides.resize(plans.size() + 1);
      }
      std::vector<int>& seedTets = planSeeds[plans.size()];
      std::vector<int>& sideParticles = planSides[plans.size()];
      seedTets.clear();
      sideParticles.clear();
      for (int c : split) {
        seedTets.insert(seedTets.end(), s.clusters->tets.begin() + s.clusters->tetOffsets[c],
                        s.clusters->tets.begin() + s.clusters->tetOffsets[c + 1]);
        for (int k = s.clusters->memberOffsets[c]; k < s.clusters->memberOffsets[c + 1]; ++k) {
          const int i = s.clusters->members[k];
          seedTets.insert(seedTets.end(), asset.mesh.vertexTets.begin() + asset.mesh.vertexTetOffsets[i],
                          asset.mesh.vertexTets.begin() + asset.mesh.vertexTetOffsets[i + 1]);
        }
        sideParticles.insert(sideParticles.end(), s.clusters->members.begin() + s.clusters->memberOffsets[c],
                             s.clusters->members.begin() + s.clusters->memberOffsets[c + 1]);
      }
      std::sort(seedTets.begin(), seedTets.end());
      seedTets.erase(std::unique(seedTets.begin(), seedTets.end()), seedTets.end());
      std::sort(sideParticles.begin(), sideParticles.end());
      sideParticles.erase(std::unique(sideParticles.begin(), sideParticles.end()), sideParticles.end());
      long work = 0;
      for (int t : seedTets) work += static_cast<long>(f.geometry.originPieces[t].size());
      if (!plans.empty() && pieceWork + work > fs.maxDivisionPiecesPerStep) {
        for (int c : split) planOf[c] = -1;  // this crack waits: its clusters stay whole
        budget += static_cast<int>(split.size());
        piecesSpent = true;
        ++s.stats.cracksDeferred;
        ++s.stats.piecesDeferred;
        continue;
      }
      pieceWork += work;
    }
    --crackBudget;
    plans.push_back({o, n});
    planClusters.push_back(split);
    f.cracks.push_back({o, n, radius});
    FractureEvent ev;
    ev.cluster = b;
    ev.position = s.centre[b];
    ev.normal = worldNormal;
    ev.stretch = cand.stretch;
    ev.clustersSplit = static_cast<int>(split.size());
    f.events.push_back(ev);
  }
  if (plans.empty()) {
    s.stats.splittingMs = msSince(t0);
    return;
  }

  // New cluster list: unsplit clusters copied, split ones replaced by their + and − children in place.
  SplitBuffers& buf = f.split;
  Clusters& next = buf.spare;
  for (std::vector<int>* v : {&next.memberOffsets, &next.members, &next.seeds, &next.tetOffsets, &next.tets}) v->clear();
  next.weights.clear();
  next.memberOffsets.push_back(0);
  next.tetOffsets.push_back(0);
  std::vector<std::uint8_t>& nextCooling = buf.cooling;
  std::vector<Quat>& nextWarm = buf.warm;
  std::vector<Mat3>& nextRot = buf.rotation;
  std::vector<Vec3>& nextCentre = buf.centre;
  std::vector<int>& carriedFrom = buf.carriedFrom;  // new cluster → the cluster it copies, −1 for a child
  nextCooling.clear();
  nextWarm.clear();
  nextRot.clear();
  nextCentre.clear();
  carriedFrom.clear();
  std::vector<Mat3> nextPlastic;
  std::vector<double> nextPlasticStrain;
  const bool ductile = static_cast<int>(s.plastic.size()) == nc;
  std::vector<int>& stamp = buf.stamp;
  stamp.assign(rest.size(), -1);
  int stampId = 0;
  // A kept cluster is copied whole (members, weights and tets as ranges); a child takes the members
  // listed and the parent's tets holding one of them.
  auto pushCluster = [&](int from, const std::vector<int>* memberIdx) {
    const bool child = memberIdx != nullptr;
    const int k0 = s.clusters->memberOffsets[from], k1 = s.clusters->memberOffsets[from + 1];
    if (child) {
      for (int k : *memberIdx) {
        next.members.push_back(s.clusters->members[k]);
        next.weights.push_back(s.clusters->weights[k]);
        stamp[s.clusters->members[k]] = stampId;
      }
    } else {
      next.members.insert(next.members.end(), s.clusters->members.begin() + k0, s.clusters->members.begin() + k1);
      next.weights.insert(next.weights.end(), s.clusters->weights.begin() + k0, s.clusters->weights.begin() + k1);
    }
    next.memberOffsets.push_back(static_cast<int>(next.members.size()));
    const int j0 = s.clusters->tetOffsets[from], j1 = s.clusters->tetOffsets[from + 1];
    if (child) {
      for (int k = j0; k < j1; ++k) {
        const Tet& t = asset.mesh.tets[s.clusters->tets[k]];
        if (stamp[t[0]] == stampId || stamp[t[1]] == stampId || stamp[t[2]] == stampId || stamp[t[3]] == stampId)
          next.tets.push_back(s.clusters->tets[k]);
      }
    } else {
      next.tets.insert(next.tets.end(), s.clusters->tets.begin() + j0, s.clusters->tets.begin() + j1);
    }
    next.tetOffsets.push_back(static_cast<int>(next.tets.size()));
    next.seeds.push_back(child ? -1 : s.clusters->seeds[from]);
    carriedFrom.push_back(child ? -1 : from);
    nextCooling.push_back(child ? 1 : f.cooling[from]);
    nextWarm.push_back(s.warmRotation[from]);
    nextRot.push_back(s.rotation[from]);
    nextCentre.push_back(s.centre[from]);
    if (ductile) {  // children keep their parent's plastic deformation
      nextPlastic.push_back(s.plastic[from]);
      nextPlasticStrain.push_back(s.plasticStrain[from]);
    }
    ++stampId;
  };
  std::vector<int> plus, minus;
  for (int c = 0; c < nc; ++c) {
    if (planOf[c] < 0) {
      pushCluster(c, nullptr);
      continue;
    }
    const SplitPlan& pl = plans[planOf[c]];
    plus.clear();
    minus.clear();
    for (int k = s.clusters->memberOffsets[c]; k < s.clusters->memberOffsets[c + 1]; ++k)
      ((rest[s.clusters->members[k]] - pl.point).dot(pl.normal) > -snapEpsilon ? plus : minus).push_back(k);
    pushCluster(c, &plus);
    pushCluster(c, &minus);
  }
  s.stats.clustersSplit = 0;
  for (const auto& pc : planClusters) s.stats.clustersSplit += static_cast<int>(pc.size());

  // Tetrahedra division of the pieces the split clusters own (before the clusters are replaced).
  if (surfaces) {
    const auto t1 = Clock::now();
    std::vector<int> kept;
    for (size_t pi = 0; pi < plans.size(); ++pi) {
      s.stats.piecesDivided += f.geometry.cutByPlane(plans[pi].point, plans[pi].normal, planSeeds[pi], planSides[pi],
                                                     rest, snapEpsilon, kFractureNodeReuse * edge, fs.maxPiecesPerTet, &kept);
      s.stats.piecesKeptWhole += static_cast<int>(kept.size());
    }
    s.stats.divisionMs = msSince(t1);
  }
  s.stats.cracks = static_cast<int>(plans.size());

  // The new table goes into the body's own one in place when nothing else shares it (`next` then holds
  // the previous table, for the carry below); else into a new one (the asset's table stays as it was).
  std::shared_ptr<const Clusters> previousOwner;
  const Clusters* previous = nullptr;
  if (buf.owned && s.clusters.get() == buf.owned.get() && buf.owned.use_count() == 2) {
    std::swap(*buf.owned, next);
    previous = &next;
  } else {
    previousOwner = std::move(s.clusters);
    previous = previousOwner.get();
    buf.owned = std::make_shared<Clusters>(std::move(next));
    s.clusters = buf.owned;
  }
  if (ductile) {
    s.plastic = std::move(nextPlastic);
    s.plasticStrain = std::move(nextPlasticStrain);
  }
  f.cooling.swap(nextCooling);
  s.warmRotation.swap(nextWarm);
  s.rotation.swap(nextRot);
  s.centre.swap(nextCentre);
  s.refreshClusterData(rest, asset.mass, &carriedFrom, previous);
  // The gripped marks under the new ids (the held particles did not change since detection): a kept
  // cluster keeps its mark, a child is gripped when one of its members is held.
  {
    const Clusters& now = *s.clusters;
    std::vector<std::uint8_t> marks(static_cast<size_t>(now.count()), 0);
    for (int c = 0; c < now.count(); ++c) {
      if (carriedFrom[c] >= 0) {
        marks[c] = gripped[carriedFrom[c]];
        continue;
      }
      for (int k = now.memberOffsets[c]; k < now.memberOffsets[c + 1] && !marks[c]; ++k) marks[c] = s.held[now.members[k]] != 0;
    }
    grip.cluster.swap(marks);
  }
  s.stats.splittingMs = msSince(t0);

  if (surfaces) {
    t0 = Clock::now();
    f.geometry.rebuildTopology(s.memberships, rest, &s.group);  // the groups refreshClusterData just counted
    f.geometryReady = true;
    f.surfaceStep = -1;
    s.stats.surfaceRebuildMs = msSince(t0);
    s.stats.pinchedFacesLeft = f.geometry.pinchedFacesLeft;
    s.stats.pinchVerticesSplit = f.geometry.pinchVerticesSplit;
  } else {
    f.geometryReady = false;
  }
}

void ensureSurfaceTopology(BodyState& s, const BodyAsset& asset) {
  FractureState& f = s.fracture;
  if (f.geometryReady) return;
  // No cluster has split yet (every split records its crack): the surface is the mesh's own, and the
  // piece geometry waits for the first crack (ensureGeometry in detectAndSplit).
  if (f.geometry.pieces.empty() && f.cracks.empty()) {
    buildUncutSurface(asset.mesh, f.geometry);
    f.geometryReady = true;
    f.surfaceStep = -1;
    return;
  }
  ensureGeometry(s, asset);
}

void updateSurface(BodyState& s, const BodyAsset& asset, TaskSystem& tasks, bool positionsTaken) {
  ensureSurfaceTopology(s, asset);
  FractureState& f = s.fracture;
  const FractureGeometry& g = f.geometry;
  BodySurface& out = f.surface;
  SurfaceScratch& sc = f.surfaceScratch;
  const size_t nv = g.vertexNode.size();
  const bool rebuilt = f.surfaceStep < 0 || !sc.built;
  if (rebuilt) {
    // The topology changed (or the surface was never filled, or the body is a copy): the fields that
    // follow from it alone.
    // A vertex off its parent particle (a crack vertex) moves with its parent's mean rotation; each
    // such parent gets one rotation slot. Each particle's vertices listed (a counting sort), for the
    // step's last pass to place them with the particle.
    const int n = static_cast<int>(s.x.size());
    sc.slotOfParticle.assign(n, -1);
    sc.rotationSlot.assign(nv, -1);
    sc.slotParticle.clear();
    for (size_t v = 0; v < nv; ++v) {
      if (g.vertexOffset[v].squaredNorm() == 0) continue;
      int& slot = sc.slotOfParticle[g.vertexParent[v]];
      if (slot < 0) {
        slot = static_cast<int>(sc.slotParticle.size());
        sc.slotParticle.push_back(g.vertexParent[v]);
      }
      sc.rotationSlot[v] = slot;
    }
    sc.particleVertexStart.assign(n + 1, 0);
    for (size_t v = 0; v < nv; ++v) ++sc.particleVertexStart[g.vertexParent[v] + 1];
    for (int i = 0; i < n; ++i) sc.particleVertexStart[i + 1] += sc.particleVertexStart[i];
    sc.particleVertex.resize(nv);
    std::vector<int> fill(sc.particleVertexStart.begin(), sc.particleVertexStart.end() - 1);
    for (size_t v = 0; v < nv; ++v) sc.particleVertex[fill[g.vertexParent[v]]++] = static_cast<int>(v);
    const size_t nt = g.surfaceTriangles.size();
    reserveToOverwrite(out.triangles, nt);
    reserveToOverwrite(out.faceKind, nt);
    reserveToOverwrite(out.triangleFragment, nt);
    reserveToOverwrite(out.vertexFragment, nv);
    out.triangles = g.surfaceTriangles;
    out.faceKind = g.surfaceKind;
    out.triangleFragment = g.surfaceFragment;
    out.fragmentCount = g.fragmentCount;
    out.vertexFragment.assign(nv, -1);
    for (size_t t = 0; t < out.triangles.size(); ++t)
      for (int k : out.triangles[t]) out.vertexFragment[k] = out.triangleFragment[t];
    // Each vertex's triangles in triangle order (a counting sort), for the normals' gather.
    sc.vertexTriangleStart.assign(nv + 1, 0);
    for (const Tri& tr : out.triangles)
      for (int k : tr) ++sc.vertexTriangleStart[k + 1];
    for (size_t v = 0; v < nv; ++v) sc.vertexTriangleStart[v + 1] += sc.vertexTriangleStart[v];
    sc.vertexTriangle.resize(3 * out.triangles.size());
    std::vector<int> next(sc.vertexTriangleStart.begin(), sc.vertexTriangleStart.end() - 1);
    for (size_t t = 0; t < out.triangles.size(); ++t)
      for (int k : out.triangles[t]) sc.vertexTriangle[next[k]++] = static_cast<int>(t);
    sc.built = true;
  }
  // Mean rotation of each slot's particle's clusters, re-orthonormalised (paper eq. 2 averaged) by
  // Newton's polar iteration (the SVD's rotation to rounding, ~7x cheaper; rotationByNewtonPolar).
  // Slots and vertices on the task system (per-index outputs: the same bits on any thread count), unless
  // the step's last pass placed them for this topology. The normals' scatter over triangles stays
  // serial, in triangle order.
  if (!positionsTaken || rebuilt) {
    const int slots = static_cast<int>(sc.slotParticle.size());
    sc.meanRotation.resize(slots);
    tasks.parallelFor(slots, kSurfaceSlotGrain, [&](int b, int e) { takeMeanRotations(s, b, e); });
    reserveToOverwrite(out.positions, nv);  // every vertex is placed below
    out.positions.resize(nv);
    tasks.parallelFor(static_cast<int>(nv), kSurfaceVertexGrain, [&](int b, int e) { takeSurfacePositions(s, b, e); });
  }
  // Area-weighted vertex normals: each triangle's cross product, then each vertex's sum of its triangles'
  // in triangle order (the bits of a scatter over the triangles in order), normalised.
  const int triangles = static_cast<int>(out.triangles.size());
  sc.triangleNormal.resize(out.triangles.size());
  tasks.parallelFor(triangles, kSurfaceTriangleGrain, [&](int b, int e) {
    for (int t = b; t < e; ++t) {
      const Tri& tr = out.triangles[t];
      sc.triangleNormal[t] = (out.positions[tr[1]] - out.positions[tr[0]]).cross(out.positions[tr[2]] - out.positions[tr[0]]);
    }
  });
  reserveToOverwrite(out.normals, nv);
  out.normals.resize(nv);
  tasks.parallelFor(static_cast<int>(nv), kSurfaceVertexGrain, [&](int b, int e) {
    for (int v = b; v < e; ++v) {
      Vec3 n = Vec3::Zero();
      for (int k = sc.vertexTriangleStart[v]; k < sc.vertexTriangleStart[v + 1]; ++k) n += sc.triangleNormal[sc.vertexTriangle[k]];
      const double len = n.norm();
      out.normals[v] = len > 1e-300 ? Vec3(n / len) : Vec3(0, 1, 0);
    }
  });
  f.surfaceStep = s.stepCount;
}

}  // namespace cleave
