// Ductile mode: plastic flow of each cluster's rest shape (Jones, Martin, Levine, Shinar, Bargteil 2016,
// "Ductile fracture for clustered shape matching", I3D).
#pragma once

#include <vector>

#include "cleave/clusters.h"
#include "cleave/settings.h"
#include "clusters/cluster_rest.h"

namespace cleave {

// For every cluster whose elastic stretch ‖σ − 1‖ exceeds yield + hardening·(plastic strain so far),
// moves its rest shape toward the current shape: Fᵖ ← V·diag(σᵢ^φ)·Vᵀ·Fᵖ with
// φ = min(1, flowRate·dt)·(‖σ − 1‖ − yield′)/‖σ − 1‖, rescaled to det Fᵖ = 1 (volume-preserving
// flow); flow stops when ‖Fᵖ − I‖ would exceed maxStrain. Changed clusters get new rest offsets.
// `plastic` (Fᵖ) and `plasticStrain` per cluster start empty and are grown to the cluster count.
void applyPlasticity(const Clusters& clusters, const std::vector<Vec3>& rest, const std::vector<Vec3>& x,
                     const PlasticitySettings& settings, double dt, ClusterRest& clusterRest,
                     std::vector<Mat3>& plastic, std::vector<double>& plasticStrain);

}  // namespace cleave
