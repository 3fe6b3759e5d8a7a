#include "streaming_pass.h"

namespace cleave::bench {

StreamingPassData prepareStreamingPass(const Clusters& clusters, std::span<const Vec3> rest,
                                       std::span<const double> mass, std::span<const Vec3> positions) {
  StreamingPassData d;
  const size_t n = clusters.members.size();
  d.restOffsets.resize(n);
  d.weightedMass.resize(n);
  d.clusterMass.assign(static_cast<size_t>(clusters.count()), 0);
  d.apq.resize(static_cast<size_t>(clusters.count()));
  d.centre.resize(static_cast<size_t>(clusters.count()));
  d.byParticle = transposeMemberships(clusters, static_cast<int>(rest.size()));
  d.positions.assign(positions.begin(), positions.end());
  for (int c = 0; c < clusters.count(); ++c) {
    Vec3 centre = Vec3::Zero();
    double m = 0;
    for (int k = clusters.memberOffsets[c]; k < clusters.memberOffsets[c + 1]; ++k) {
      const double wm = clusters.weights[k] * mass[clusters.members[k]];
      d.weightedMass[k] = wm;
      centre += wm * rest[clusters.members[k]];
      m += wm;
    }
    centre /= m;
    d.clusterMass[c] = m;
    for (int k = clusters.memberOffsets[c]; k < clusters.memberOffsets[c + 1]; ++k)
      d.restOffsets[k] = rest[clusters.members[k]] - centre;
  }
  d.offsetByParticle.resize(n);
  for (size_t e = 0; e < n; ++e) d.offsetByParticle[e] = d.restOffsets[d.byParticle.membership[e]];
  return d;
}

double streamingPass(const Clusters& clusters, StreamingPassData& d) {
  const std::vector<Vec3>& x = d.positions;
  double checksum = 0;
  for (int c = 0; c < clusters.count(); ++c) {
    const int begin = clusters.memberOffsets[c], end = clusters.memberOffsets[c + 1];
    Vec3 s = Vec3::Zero();
    for (int k = begin; k < end; ++k) s += d.weightedMass[k] * x[clusters.members[k]];
    const Vec3 centre = s / d.clusterMass[c];
    Mat3 apq = Mat3::Zero();
    for (int k = begin; k < end; ++k)
      apq.noalias() += (d.weightedMass[k] * (x[clusters.members[k]] - centre)) * d.restOffsets[k].transpose();
    d.apq[c] = apq;
    d.centre[c] = centre;
  }
  // Goal accumulation per particle; the tiny step toward the goal keeps positions (nearly) unchanged
  // from pass to pass, so every repetition streams the same data.
  const ParticleMemberships& m = d.byParticle;
  for (size_t i = 0; i + 1 < m.offsets.size(); ++i) {
    const int e0 = m.offsets[i], e1 = m.offsets[i + 1];
    if (e1 == e0) continue;
    Vec3 g = Vec3::Zero();
    for (int e = e0; e < e1; ++e) {
      const int c = m.cluster[e];
      g.noalias() += d.apq[c] * d.offsetByParticle[e] + d.centre[c];
    }
    g /= static_cast<double>(e1 - e0);
    d.positions[i] += 1e-12 * (g - d.positions[i]);
    checksum += g.x();
  }
  return checksum;
}

}  // namespace cleave::bench
