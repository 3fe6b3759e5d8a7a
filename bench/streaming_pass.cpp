#include "streaming_pass.h"

#include <algorithm>

#include "harness.h"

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

std::size_t iterationBytes(const Clusters& clusters, const StreamingPassData& d) {
  const std::size_t m = clusters.members.size(), c = static_cast<std::size_t>(clusters.count()),
                    n = d.positions.size();
  const std::size_t pass1 = m * (sizeof(int) + sizeof(std::array<double, 4>)) +
                            c * (sizeof(int) + sizeof(double) + sizeof(Vec3) + sizeof(std::array<double, 12>)) +
                            n * sizeof(Vec3);
  const std::size_t pass2 = (n + 1) * sizeof(int) + m * sizeof(int) + c * sizeof(std::array<double, 12>) +
                            n * (sizeof(Vec3) + 2 * sizeof(Vec3));
  return pass1 + pass2;
}

double triadBytesPerMs(std::size_t bytes, int repeats) {
  const std::size_t n = std::max<std::size_t>(bytes / (3 * sizeof(double)), 1024);
  std::vector<double> a(n, 0.0), b(n, 1.0), c(n, 2.0);
  std::vector<double> ms;
  const double s = 1.000001;
  for (int r = 0; r < repeats + 5; ++r) {
    const double t = nowMs();
    double* __restrict pa = a.data();
    const double* __restrict pb = b.data();
    const double* __restrict pc = c.data();
    for (std::size_t i = 0; i < n; ++i) pa[i] = pb[i] + s * pc[i];
    const double dt = nowMs() - t;
    if (r >= 5) ms.push_back(dt);
    std::swap(a, b);  // the next pass reads what this one wrote
  }
  volatile double sink = a[n / 2] + b[n / 3];
  (void)sink;
  std::sort(ms.begin(), ms.end());
  return static_cast<double>(3 * sizeof(double) * n) / ms[ms.size() / 2];
}

}  // namespace cleave::bench
