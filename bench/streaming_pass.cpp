#include "streaming_pass.h"

namespace cleave::bench {

StreamingPassData prepareStreamingPass(const Clusters& clusters, std::span<const Vec3> rest,
                                       std::span<const double> mass, std::span<const Vec3> positions) {
  StreamingPassData d;
  const size_t n = clusters.members.size();
  const size_t nc = static_cast<size_t>(clusters.count());
  d.weightedOffset.resize(n);
  d.clusterMass.assign(nc, 0);
  d.restCentre.resize(nc);
  d.frame.resize(nc);
  d.byParticle = transposeMemberships(clusters, static_cast<int>(rest.size()));
  d.positions.assign(positions.begin(), positions.end());
  const Vec3 ref = rest.empty() ? Vec3::Zero() : rest[0];
  d.restRelative.resize(rest.size());
  for (size_t i = 0; i < rest.size(); ++i) d.restRelative[i] = rest[i] - ref;
  for (int c = 0; c < clusters.count(); ++c) {
    Vec3 centre = Vec3::Zero();
    double m = 0;
    for (int k = clusters.memberOffsets[c]; k < clusters.memberOffsets[c + 1]; ++k) {
      const double wm = clusters.weights[k] * mass[clusters.members[k]];
      d.weightedOffset[k][3] = wm;
      centre += wm * rest[clusters.members[k]];
      m += wm;
    }
    centre /= m;
    d.clusterMass[c] = m;
    d.restCentre[c] = centre - ref;
    for (int k = clusters.memberOffsets[c]; k < clusters.memberOffsets[c + 1]; ++k) {
      const Vec3 q = rest[clusters.members[k]] - centre;
      for (int j = 0; j < 3; ++j) d.weightedOffset[k][static_cast<size_t>(j)] = d.weightedOffset[k][3] * q[j];
    }
  }
  return d;
}

double streamingPass(const Clusters& clusters, StreamingPassData& d) {
  const std::vector<Vec3>& x = d.positions;
  double checksum = 0;
  for (int c = 0; c < clusters.count(); ++c) {
    const int begin = clusters.memberOffsets[c], end = clusters.memberOffsets[c + 1];
    if (begin == end) continue;
    std::array<double, 4> rows[3] = {};  // row i: Σ p_i (w m q, w m)
    for (int k = begin; k < end; ++k) {
      const Vec3& pk = x[clusters.members[k]];
      const std::array<double, 4>& u = d.weightedOffset[k];
      for (int i = 0; i < 3; ++i)
        for (size_t j = 0; j < 4; ++j) rows[i][j] += pk[i] * u[j];
    }
    Mat3 apq;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) apq(i, j) = rows[i][static_cast<size_t>(j)];
    const Vec3 centre = Vec3(rows[0][3], rows[1][3], rows[2][3]) / d.clusterMass[c];
    const Vec3 t = centre - apq * d.restCentre[c];
    std::array<double, 12>& f = d.frame[static_cast<size_t>(c)];
    for (int e = 0; e < 9; ++e) f[static_cast<size_t>(e)] = apq.data()[e];
    for (int e = 0; e < 3; ++e) f[static_cast<size_t>(9 + e)] = t[e];
  }
  // Goal accumulation per particle; the tiny step toward the goal keeps positions (nearly) unchanged
  // from pass to pass, so every repetition streams the same data.
  const ParticleMemberships& m = d.byParticle;
  for (size_t i = 0; i + 1 < m.offsets.size(); ++i) {
    const int e0 = m.offsets[i], e1 = m.offsets[i + 1];
    if (e1 == e0) continue;
    std::array<double, 12> sum{};
    for (int e = e0; e < e1; ++e) {
      const std::array<double, 12>& f = d.frame[static_cast<size_t>(m.cluster[e])];
      for (size_t j = 0; j < 12; ++j) sum[j] += f[j];
    }
    const Vec3& q = d.restRelative[i];
    Vec3 g;
    for (int j = 0; j < 3; ++j) g[j] = sum[static_cast<size_t>(j)] * q.x() + sum[static_cast<size_t>(3 + j)] * q.y() +
                                       sum[static_cast<size_t>(6 + j)] * q.z() + sum[static_cast<size_t>(9 + j)];
    g /= static_cast<double>(e1 - e0);
    d.positions[i] += 1e-12 * (g - d.positions[i]);
    checksum += g.x();
  }
  return checksum;
}

}  // namespace cleave::bench
