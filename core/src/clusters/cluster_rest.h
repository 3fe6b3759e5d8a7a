// Rest-shape data of each cluster, derived from membership, rest positions and masses.
#pragma once

#include <vector>

#include "cleave/clusters.h"

namespace cleave {

// One membership's rest data, weighted: (w m q, w m), 32 bytes, one AVX register. The solver's sums
// Σ w m p qᵀ and Σ w m p then take one product per member and entry (Müller 2005 eq. 7).
struct alignas(32) WeightedOffset {
  double v[4];  // w m q_x, w m q_y, w m q_z (kg·m), w m (kg)
  double weightedMass() const { return v[3]; }
  Vec3 weightedQ() const { return Vec3(v[0], v[1], v[2]); }
  Vec3 offset() const { return v[3] > 0 ? Vec3(weightedQ() / v[3]) : Vec3::Zero(); }  // q (0 where w m = 0)
};

struct ClusterRest {
  std::vector<double> mass;                      // #C  Σ w·m (kg)
  std::vector<Vec3> centre;                      // #C  rest centre c⁰ = Σ w m x⁰ / Σ w m (m)
  std::vector<Mat3> aqqInverse;                  // #C  pseudo-inverse of Aqq = Σ w m q qᵀ (1/(kg·m²))
  std::vector<WeightedOffset> weightedOffset;    // per membership: q = P·(x⁰ − c⁰) (m), weighted
  std::vector<Mat3> shape;                       // #C  P (Fᵖ in ductile mode, dimensionless); empty while every P is the identity
};

// Aqq⁻¹ uses a pseudo-inverse relative to the cluster's own size (eigenvalues below
// 1e-10 × the largest are dropped), so planar or collinear clusters stay finite.
// With `plastic` (one matrix per cluster, ductile mode) the rest offsets are Fᵖ·(x⁰ − c⁰): the
// cluster's rest shape as plastic flow has left it (Jones et al. 2016 §5).
ClusterRest computeClusterRest(const Clusters& clusters, const std::vector<Vec3>& rest,
                               const std::vector<double>& mass, const std::vector<Mat3>* plastic = nullptr);

// Updates `r`, the rest data of previousClusters, in place to the same values computeClusterRest(clusters,
// rest, mass) gives without plastic shapes, computing only the clusters that are new. Cluster c is
// cluster from[c] of previousClusters, with the same member range (cluster splitting: children replace
// their parent's range in place), or new where from[c] < 0. Returns false, leaving `r` as it was, when
// the tables do not fit that pattern or `r` has plastic shapes. (Splitting replaces a few clusters and
// keeps the rest: this computes an Aqq⁻¹ per new cluster only and writes no new WeightedOffset for a
// carried membership.)
bool carryClusterRest(const Clusters& clusters, const std::vector<int>& from, const Clusters& previousClusters,
                      const std::vector<Vec3>& rest, const std::vector<double>& mass, ClusterRest& r);

// Recomputes the rest offsets and Aqq⁻¹ of cluster c for plastic deformation fp.
void applyPlasticRestShape(const Clusters& clusters, const std::vector<Vec3>& rest, int c, const Mat3& fp,
                           ClusterRest& out);

}  // namespace cleave
