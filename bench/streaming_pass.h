// The bare streaming pass of T7: the memory traffic of one shape-matching iteration without the rotation
// extraction. Pass 1 walks each cluster's membership rows and gathers its centre of mass and Apq; pass 2
// walks each particle's memberships and accumulates its goal A·q + c (Apq standing in for the rotation)
// and moves the particle toward the mean goal. T7 divides a real iteration by this pass.
#pragma once

#include <span>
#include <vector>

#include "cleave/clusters.h"
#include "cleave/types.h"

namespace cleave::bench {

struct StreamingPassData {
  std::vector<Vec3> restOffsets;     // per membership: rest position − the cluster's rest centre
  std::vector<double> weightedMass;  // per membership: w·m
  std::vector<double> clusterMass;   // per cluster: Σ w·m
  ParticleMemberships byParticle;    // particle → memberships, for the goal accumulation
  std::vector<Vec3> offsetByParticle;  // restOffsets in byParticle order (as the solver's goal pass reads them)
  std::vector<Mat3> apq;             // per cluster: output of pass 1
  std::vector<Vec3> centre;          // per cluster: output of pass 1
  std::vector<Vec3> positions;       // per particle: in/out (a copy of the body's)
};

StreamingPassData prepareStreamingPass(const Clusters& clusters, std::span<const Vec3> rest,
                                       std::span<const double> mass, std::span<const Vec3> positions);

// One pass over clusters [0, count); returns a checksum so the compiler cannot drop the work.
double streamingPass(const Clusters& clusters, StreamingPassData& data);

}  // namespace cleave::bench
