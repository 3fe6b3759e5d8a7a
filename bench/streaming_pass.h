// The bare streaming pass of T7: the memory traffic of one shape-matching iteration without the rotation
// extraction, over the arrays the solver's iteration reads and writes. Pass 1 walks each cluster's
// membership rows once and gathers its centre of mass and Apq from the positions and the weighted rest
// offsets (w m q, w m), as the solver does, and writes the cluster's goal frame with Apq standing in
// for the rotation; pass 2 walks
// each particle's memberships, sums the frames of its clusters and moves the particle toward the mean
// goal. T7 divides a real iteration by this pass.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <vector>

#include "cleave/clusters.h"
#include "cleave/types.h"

namespace cleave::bench {

struct StreamingPassData {
  std::vector<std::array<double, 4>> weightedOffset;  // per membership: (w m q, w m), q = x⁰ − c⁰
  std::vector<double> clusterMass;   // per cluster: Σ w·m
  std::vector<Vec3> restCentre;      // per cluster: rest centre − the first particle's rest position
  ParticleMemberships byParticle;    // particle → memberships, for the goal accumulation
  std::vector<Vec3> restRelative;    // per particle: rest position − the first particle's
  std::vector<std::array<double, 12>> frame;  // per cluster: output of pass 1 (Apq column-major, then t)
  std::vector<Vec3> positions;       // per particle: in/out (a copy of the body's)
};

StreamingPassData prepareStreamingPass(const Clusters& clusters, std::span<const Vec3> rest,
                                       std::span<const double> mass, std::span<const Vec3> positions);

// One pass over clusters [0, count); returns a checksum so the compiler cannot drop the work.
double streamingPass(const Clusters& clusters, StreamingPassData& data);

// The honest floor of T7 (issue 30): the bytes one iteration must move at least, each array it reads
// or writes counted once per pass that touches it (membership rows: index and weighted offset; per
// cluster: offsets, mass, rest centre, frame written then read; per particle: memberships' cluster
// ids and offsets, rest position, position read in pass 1 and read and written in pass 2) ...
std::size_t iterationBytes(const Clusters& clusters, const StreamingPassData& data);
// ... and the bandwidth (bytes/ms) of a STREAM-like triad a[i] = b[i] + s·c[i] over three double
// arrays of `bytes` together (so they sit in the same cache level as the iteration's arrays), counting
// 24 bytes an element as STREAM does; the median of `repeats` passes. bytes / bandwidth is the time
// the iteration cannot beat on this machine.
double triadBytesPerMs(std::size_t bytes, int repeats);

}  // namespace cleave::bench
