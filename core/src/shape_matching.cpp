#include "shape_matching.h"

#include <algorithm>
#include <cmath>

#include "cleave/rotation.h"
#include "rotation_batch.h"

#ifdef CLEAVE_AVX_KERNELS
#include <immintrin.h>
#endif

namespace cleave {

void predictParticles(int begin, int end, double h, const Vec3& gravity, const std::vector<double>& mass,
                      const std::vector<Vec3>& x, const std::vector<Vec3>& force,
                      const std::vector<std::uint8_t>& pinned, const std::vector<Vec3>& pinVelocity,
                      std::vector<Vec3>& v, std::vector<Vec3>& p) {
  for (int i = begin; i < end; ++i) {
    if (pinned[i]) {
      v[i] = pinVelocity[i];
    } else {
      v[i] += h * (gravity + force[i] / mass[i]);
    }
    p[i] = x[i] + h * v[i];
  }
}

namespace {

#ifdef CLEAVE_AVX_KERNELS
#pragma GCC push_options
#pragma GCC target("avx")
// x, y, z of a 3-vector in one AVX register, lane 3 zero (a masked load: nothing read past z).
inline __m256d load3(const double* v) { return _mm256_maskload_pd(v, _mm256_set_epi64x(0, -1, -1, -1)); }

// clusterMatrix's sums with x, y and z in one register: per lane the operations of the two-vector and
// scalar code below, in the same order. s = Σ w m (p − r); a[j] = Σ w m (p − r) q_j (column j of Apq).
void clusterSumsAvx(int k0, int k1, const Clusters& clusters, const ClusterRest& rest, const std::vector<Vec3>& p,
                    const Vec3& ref, double (&s)[4], double (&a)[3][4]) {
  const __m256d r = load3(ref.data());
  __m256d S = _mm256_setzero_pd(), A0 = S, A1 = S, A2 = S;
  for (int k = k0; k < k1; ++k) {
    const __m256d pk = load3(p[clusters.members[k]].data());
    const double* q = rest.restOffset[k].data();
    const __m256d d = _mm256_mul_pd(_mm256_broadcast_sd(&rest.weightedMass[k]), _mm256_sub_pd(pk, r));
    S = _mm256_add_pd(S, d);
    A0 = _mm256_add_pd(A0, _mm256_mul_pd(d, _mm256_broadcast_sd(q)));
    A1 = _mm256_add_pd(A1, _mm256_mul_pd(d, _mm256_broadcast_sd(q + 1)));
    A2 = _mm256_add_pd(A2, _mm256_mul_pd(d, _mm256_broadcast_sd(q + 2)));
  }
  _mm256_storeu_pd(s, S);
  _mm256_storeu_pd(a[0], A0);
  _mm256_storeu_pd(a[1], A1);
  _mm256_storeu_pd(a[2], A2);
}

// moveTowardGoals' goal sum with x, y and z in one register (same operations, same order per lane).
void goalSumAvx(int e0, int e1, const ParticleMemberships& memberships, const std::vector<Vec3>& offset,
                const std::vector<Mat3>& rotation, const std::vector<Vec3>& centre, double (&g)[4]) {
  __m256d G = _mm256_setzero_pd();
  for (int e = e0; e < e1; ++e) {
    const int c = memberships.cluster[e];
    const double* R = rotation[c].data();  // column-major: columns at 0, 3, 6
    const double* q = offset[e].data();
    // Lane 3 of the first two columns holds the next column's first entry (|r| ≤ 1): finite, discarded.
    __m256d t = _mm256_add_pd(_mm256_mul_pd(_mm256_loadu_pd(R), _mm256_broadcast_sd(q)),
                              _mm256_mul_pd(_mm256_loadu_pd(R + 3), _mm256_broadcast_sd(q + 1)));
    t = _mm256_add_pd(t, _mm256_mul_pd(load3(R + 6), _mm256_broadcast_sd(q + 2)));
    t = _mm256_add_pd(t, load3(centre[c].data()));
    G = _mm256_add_pd(G, t);
  }
  _mm256_storeu_pd(g, G);
}
#pragma GCC pop_options
#endif

// Centre c and A (Apq, or Apq·Aqq⁻¹) of cluster c at positions p; false for a massless cluster.
bool clusterMatrix(int c, const Clusters& clusters, const ClusterRest& rest, const std::vector<Vec3>& p,
                   RotationSource source, bool avx, Vec3& centre, Mat3& a) {
  const int k0 = clusters.memberOffsets[c], k1 = clusters.memberOffsets[c + 1];
  if (!(rest.mass[c] > 0)) {
    centre = k1 > k0 ? p[clusters.members[k0]] : Vec3::Zero();
    return false;
  }
  // One pass relative to the first member's position r: with Σ w m q = 0 (q are offsets from the
  // rest centre), Apq = Σ w m (p − c) qᵀ = Σ w m (p − r) qᵀ, and c = r + Σ w m (p − r) / Σ w m.
  // Subtracting r keeps the sums at the cluster's size (no cancellation far from the body origin).
  // x and y travel together as a 2-vector (one SIMD register where the target has them; per lane the
  // same operations in the same order as scalar code, so the result does not depend on it).
  const Vec3& ref = p[clusters.members[k0]];
  const double invMass = 1.0 / rest.mass[c];
#ifdef CLEAVE_AVX_KERNELS
  if (avx) {
    double s[4], col[3][4];
    clusterSumsAvx(k0, k1, clusters, rest, p, ref, s, col);
    centre = Vec3(ref.x() + s[0] * invMass, ref.y() + s[1] * invMass, ref.z() + s[2] * invMass);
    Mat3 apq;
    apq << col[0][0], col[1][0], col[2][0], col[0][1], col[1][1], col[2][1], col[0][2], col[1][2], col[2][2];
    a = source == RotationSource::Apq ? apq : Mat3(apq * rest.aqqInverse[c]);
    return true;
  }
#endif
  (void)avx;
  using V2 = Eigen::Vector2d;
  const V2 ref01 = ref.head<2>();
  const double ref2 = ref.z();
  V2 s01 = V2::Zero(), a0 = V2::Zero(), a1 = V2::Zero(), a2 = V2::Zero();  // a_j = (A(0, j), A(1, j))
  double s2 = 0, b0 = 0, b1 = 0, b2 = 0;                                   // b_j = A(2, j)
  for (int k = k0; k < k1; ++k) {
    const Vec3& pk = p[clusters.members[k]];
    const Vec3& q = rest.restOffset[k];
    const double wm = rest.weightedMass[k];
    const V2 d01 = wm * (pk.head<2>() - ref01);
    const double d2 = wm * (pk.z() - ref2);
    s01 += d01;
    s2 += d2;
    a0 += d01 * q.x();
    a1 += d01 * q.y();
    a2 += d01 * q.z();
    b0 += d2 * q.x();
    b1 += d2 * q.y();
    b2 += d2 * q.z();
  }
  centre = Vec3(ref.x() + s01.x() * invMass, ref.y() + s01.y() * invMass, ref2 + s2 * invMass);
  Mat3 apq;
  apq << a0.x(), a1.x(), a2.x(), a0.y(), a1.y(), a2.y(), b0, b1, b2;
  a = source == RotationSource::Apq ? apq : Mat3(apq * rest.aqqInverse[c]);
  return true;
}

}  // namespace

void matchClusters(int begin, int end, const Clusters& clusters, const ClusterRest& rest,
                   const std::vector<Vec3>& p, RotationSource source, RotationMethod method,
                   int quaternionIterations, std::vector<Quat>& warm, std::vector<Mat3>& rotation,
                   std::vector<Vec3>& centre, bool allowAvx) {
  static const bool hasAvx = rotationLaneWidth() == 4;
  const bool avx = allowAvx && hasAvx;
  if (method == RotationMethod::Svd) {
    for (int c = begin; c < end; ++c) {
      Mat3 a;
      if (clusterMatrix(c, clusters, rest, p, source, avx, centre[c], a)) {
        rotation[c] = extractRotation(a, method, warm[c], quaternionIterations);
      } else {
        rotation[c].setIdentity();
      }
    }
    return;
  }
  // Warm quaternion: the matrices of kRotationBatch clusters go straight into the lanes of one batch
  // and the results straight back to the clusters (a lane's result equals the one-at-a-time result bit
  // for bit, see rotation_batch.h; a massless cluster is a padding lane).
  constexpr int L = kRotationBatch;
  for (int c0 = begin; c0 < end; c0 += L) {
    Mat3 a[L];
    const Mat3* in[L];
    Quat* w[L];
    Mat3* r[L];
    for (int l = 0; l < L; ++l) {
      const int c = c0 + l;
      const bool used = c < end && clusterMatrix(c, clusters, rest, p, source, avx, centre[c], a[l]);
      if (c < end && !used) rotation[c].setIdentity();
      in[l] = used ? &a[l] : nullptr;
      w[l] = used ? &warm[c] : nullptr;
      r[l] = used ? &rotation[c] : nullptr;
    }
    warmQuaternionLaneBatch(in, w, r, quaternionIterations);
  }
}

void gatherGoalOffsets(int begin, int end, const ParticleMemberships& memberships, const ClusterRest& rest,
                       std::vector<Vec3>& offset) {
  for (int e = memberships.offsets[begin]; e < memberships.offsets[end]; ++e)
    offset[e] = rest.restOffset[memberships.membership[e]];
}

void moveTowardGoals(int begin, int end, const ParticleMemberships& memberships, const std::vector<Vec3>& offset,
                     const std::vector<Mat3>& rotation, const std::vector<Vec3>& centre, double stiffness,
                     const std::vector<std::uint8_t>& pinned, std::vector<Vec3>& p, bool allowAvx) {
  static const bool hasAvx = rotationLaneWidth() == 4;
  const bool avx = allowAvx && hasAvx;
  for (int i = begin; i < end; ++i) {
    const int e0 = memberships.offsets[i], e1 = memberships.offsets[i + 1];
    if (pinned[i] || e1 == e0) continue;
#ifdef CLEAVE_AVX_KERNELS
    if (avx) {
      double g[4];
      goalSumAvx(e0, e1, memberships, offset, rotation, centre, g);
      const double inv = 1.0 / static_cast<double>(e1 - e0);
      Vec3& pi = p[i];
      pi.x() += stiffness * (g[0] * inv - pi.x());
      pi.y() += stiffness * (g[1] * inv - pi.y());
      pi.z() += stiffness * (g[2] * inv - pi.z());
      continue;
    }
#endif
    (void)avx;
    // Rows 0–1 of a column-major R are contiguous: x and y as a 2-vector, z alone (see clusterMatrix).
    using V2 = Eigen::Vector2d;
    V2 g01 = V2::Zero();
    double g2 = 0;
    for (int e = e0; e < e1; ++e) {
      const int c = memberships.cluster[e];
      const Mat3& R = rotation[c];
      const Vec3& q = offset[e];
      const Vec3& cc = centre[c];
      g01 += R.col(0).head<2>() * q.x() + R.col(1).head<2>() * q.y() + R.col(2).head<2>() * q.z() + cc.head<2>();
      g2 += R(2, 0) * q.x() + R(2, 1) * q.y() + R(2, 2) * q.z() + cc.z();
    }
    const double g0 = g01.x(), g1 = g01.y();
    const double inv = 1.0 / static_cast<double>(e1 - e0);
    Vec3& pi = p[i];
    pi.x() += stiffness * (g0 * inv - pi.x());
    pi.y() += stiffness * (g1 * inv - pi.y());
    pi.z() += stiffness * (g2 * inv - pi.z());
  }
}

Mat3 clusterDeformation(const Clusters& clusters, const ClusterRest& rest, const std::vector<Vec3>& x, int c) {
  const int k0 = clusters.memberOffsets[c], k1 = clusters.memberOffsets[c + 1];
  Vec3 sum = Vec3::Zero();
  for (int k = k0; k < k1; ++k) sum += rest.weightedMass[k] * x[clusters.members[k]];
  const Vec3 cc = sum / rest.mass[c];
  Mat3 apq = Mat3::Zero();
  for (int k = k0; k < k1; ++k)
    apq.noalias() += (rest.weightedMass[k] * (x[clusters.members[k]] - cc)) * rest.restOffset[k].transpose();
  return apq * rest.aqqInverse[c];
}

void updateVelocities(int begin, int end, double h, double damping, double maxSpeed, std::vector<Vec3>& x,
                      const std::vector<Vec3>& p, std::vector<Vec3>& v) {
  const double decay = damping > 0 ? std::exp(-damping * h) : 1.0;
  for (int i = begin; i < end; ++i) {
    Vec3 vi = (p[i] - x[i]) / h;
    if (damping > 0) vi *= decay;
    const double speed2 = vi.squaredNorm();
    if (speed2 > maxSpeed * maxSpeed) vi *= maxSpeed / std::sqrt(speed2);
    v[i] = vi;
    x[i] = p[i];
  }
}

}  // namespace cleave
