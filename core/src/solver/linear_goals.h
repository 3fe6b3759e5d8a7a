// Linear goals with volume conservation: the goal map of each cluster blended from its rotation toward its
// best-fit linear map, so a squashed cluster's goals bulge sideways (Müller et al. 2005 §4.3).
#pragma once

#include <vector>

#include "cleave/clusters.h"
#include "clusters/cluster_rest.h"
#include "shape_matching.h"

namespace cleave {

// For clusters [begin, end) with frames made by matchClusters from positions p (relative to the same
// origin) and centres: M ← (1 − β)·M + β·(F/∛det F)·S, t = c − M (c⁰ − r⁰), with F = Apq·Aqq⁻¹ at p and S
// the plastic rest shape (I without). Müller et al. 2005 eq. 10–11 (goal (β·A/∛det A + (1 − β)·R)q + c).
// The step from M toward (F/∛det F)·S is cut to Frobenius norm 0.5; a cluster with det F ≤ 1e-6 (flat or
// inverted) or no mass keeps its rigid frame.
void blendLinearGoals(int begin, int end, const Clusters& clusters, const ClusterRest& rest, const Vec3& restRef,
                      const std::vector<Vec3>& p, const std::vector<Vec3>& centre, double beta,
                      std::vector<GoalFrame>& frame);

}  // namespace cleave
