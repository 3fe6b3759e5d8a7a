// Rest-shape data of each cluster, derived from membership, rest positions and masses.
#pragma once

#include <vector>

#include "cleave/clusters.h"

namespace cleave {

struct ClusterRest {
  std::vector<double> mass;        // #C  Σ w·m (kg)
  std::vector<Vec3> centre;        // #C  rest centre c⁰ = Σ w m x⁰ / Σ w m
  std::vector<Mat3> aqqInverse;    // #C  pseudo-inverse of Aqq = Σ w m q qᵀ
  std::vector<double> weightedMass;  // per membership: w·m (kg)
  std::vector<Vec3> restOffset;      // per membership: q = P·(x⁰ − c⁰) (m)
  std::vector<Mat3> shape;           // #C  P (Fᵖ in ductile mode); empty while every P is the identity
};

// Aqq⁻¹ uses a pseudo-inverse relative to the cluster's own size (eigenvalues below
// 1e-10 × the largest are dropped), so planar or collinear clusters stay finite.
// With `plastic` (one matrix per cluster, ductile mode) the rest offsets are Fᵖ·(x⁰ − c⁰): the
// cluster's rest shape as plastic flow has left it (Jones et al. 2016 §5).
ClusterRest computeClusterRest(const Clusters& clusters, const std::vector<Vec3>& rest,
                               const std::vector<double>& mass, const std::vector<Mat3>* plastic = nullptr);

// Recomputes the rest offsets and Aqq⁻¹ of cluster c for plastic deformation fp.
void applyPlasticRestShape(const Clusters& clusters, const std::vector<Vec3>& rest, int c, const Mat3& fp,
                           ClusterRest& out);

}  // namespace cleave
