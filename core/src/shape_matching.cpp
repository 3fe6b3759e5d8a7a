#include "shape_matching.h"

#include <algorithm>
#include <cmath>
#include <cstring>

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

// Four doubles, element-wise IEEE operations (GCC/Clang vector extension): one AVX register where the
// function is compiled for AVX, two SSE2 registers otherwise; the same bits either way.
// (Internal and always inlined: the psABI note about passing such vectors without AVX does not apply.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
using V4 = double __attribute__((vector_size(32)));

[[gnu::always_inline]] inline V4 loadV4(const double* v) {
  V4 r;
  std::memcpy(&r, v, sizeof r);
  return r;
}

// moveTowardGoals' loop (see shape_matching.h): per particle, the frames of its clusters summed with
// alternate entries into two partial sums (two independent chains of adds) and then their sum, and the
// goal from the sum. Compiled twice (AVX and SSE2) with the same operations.
[[gnu::always_inline]] inline void moveParticles(int begin, int end, const ParticleMemberships& memberships,
                                                 const GoalFrame* frame, const Vec3* rest, const Vec3& restRef,
                                                 double stiffness, const std::uint8_t* pinned, Vec3* p) {
  const int* cluster = memberships.cluster.data();
  const int* offsets = memberships.offsets.data();
  for (int i = begin; i < end; ++i) {
    const int e0 = offsets[i], e1 = offsets[i + 1];
    if (pinned[i] || e1 == e0) continue;
    V4 a0 = {0, 0, 0, 0}, a1 = a0, a2 = a0, b0 = a0, b1 = a0, b2 = a0;
    int e = e0;
    for (; e + 1 < e1; e += 2) {
      const double* fa = frame[cluster[e]].v;
      const double* fb = frame[cluster[e + 1]].v;
      a0 += loadV4(fa);
      a1 += loadV4(fa + 4);
      a2 += loadV4(fa + 8);
      b0 += loadV4(fb);
      b1 += loadV4(fb + 4);
      b2 += loadV4(fb + 8);
    }
    if (e < e1) {
      const double* fa = frame[cluster[e]].v;
      a0 += loadV4(fa);
      a1 += loadV4(fa + 4);
      a2 += loadV4(fa + 8);
    }
    a0 += b0;
    a1 += b1;
    a2 += b2;
    // ḡ = (ΣM·(x⁰ − r⁰) + Σt) / n; the sums' entries: M column-major in a0, a1, a2[0], then t.
    const double rx = rest[i].x() - restRef.x(), ry = rest[i].y() - restRef.y(), rz = rest[i].z() - restRef.z();
    const double inv = 1.0 / static_cast<double>(e1 - e0);
    const double gx = (a0[0] * rx + a0[3] * ry + a1[2] * rz + a2[1]) * inv;
    const double gy = (a0[1] * rx + a1[0] * ry + a1[3] * rz + a2[2]) * inv;
    const double gz = (a0[2] * rx + a1[1] * ry + a2[0] * rz + a2[3]) * inv;
    Vec3& pi = p[i];
    pi.x() += stiffness * (gx - pi.x());
    pi.y() += stiffness * (gy - pi.y());
    pi.z() += stiffness * (gz - pi.z());
  }
}

void moveParticlesSse2(int begin, int end, const ParticleMemberships& memberships, const GoalFrame* frame,
                       const Vec3* rest, const Vec3& restRef, double stiffness, const std::uint8_t* pinned, Vec3* p) {
  moveParticles(begin, end, memberships, frame, rest, restRef, stiffness, pinned, p);
}

#pragma GCC diagnostic pop

#ifdef CLEAVE_AVX_KERNELS
#pragma GCC push_options
#pragma GCC target("avx")
// x, y, z of a 3-vector in one AVX register, lane 3 zero (a masked load: nothing read past z).
inline __m256d load3(const double* v) { return _mm256_maskload_pd(v, _mm256_set_epi64x(0, -1, -1, -1)); }

// clusterMatrix's sums and results with x, y and z in one register: per lane the operations of the
// two-vector and scalar code below, in the same order. S = Σ w m (p − r), A_j = Σ w m (p − r) q_j
// (column j of Apq); centre = r + S·(1/Σ w m), and the columns stored straight into apq.
void clusterApqAvx(int k0, int k1, const Clusters& clusters, const ClusterRest& rest, const Vec3* p, const Vec3& ref,
                   double invMass, Vec3& centre, Mat3& apq) {
  const __m256i xyz = _mm256_set_epi64x(0, -1, -1, -1);
  const __m256d r = load3(ref.data());
  __m256d S = _mm256_setzero_pd(), A0 = S, A1 = S, A2 = S;
  const int* members = clusters.members.data();
  const double* wm = rest.weightedMass.data();
  const Vec3* offset = rest.restOffset.data();
  for (int k = k0; k < k1; ++k) {
    const __m256d pk = _mm256_maskload_pd(p[members[k]].data(), xyz);
    const double* q = offset[k].data();
    const __m256d d = _mm256_mul_pd(_mm256_broadcast_sd(wm + k), _mm256_sub_pd(pk, r));
    S = _mm256_add_pd(S, d);
    A0 = _mm256_add_pd(A0, _mm256_mul_pd(d, _mm256_broadcast_sd(q)));
    A1 = _mm256_add_pd(A1, _mm256_mul_pd(d, _mm256_broadcast_sd(q + 1)));
    A2 = _mm256_add_pd(A2, _mm256_mul_pd(d, _mm256_broadcast_sd(q + 2)));
  }
  _mm256_maskstore_pd(centre.data(), xyz, _mm256_add_pd(r, _mm256_mul_pd(S, _mm256_set1_pd(invMass))));
  double* a = apq.data();  // column-major: column j at 3j; each store's lane 3 is overwritten by the next
  _mm256_storeu_pd(a, A0);
  _mm256_storeu_pd(a + 3, A1);
  _mm256_maskstore_pd(a + 6, xyz, A2);
}

// makeGoalFrames' frame of one cluster, M = R (no plastic shape): t = c − R d, d = c⁰ − r⁰, with the
// columns of R in registers (lane 3 of the first two holds the next column's first entry, |r| ≤ 1:
// finite, discarded).
void rigidFrameAvx(const Mat3& rotation, const Vec3& centre, const Vec3& d, GoalFrame& frame) {
  const double* R = rotation.data();
  const __m256d r0 = _mm256_loadu_pd(R), r1 = _mm256_loadu_pd(R + 3), r2 = load3(R + 6);
  __m256d rd = _mm256_add_pd(_mm256_mul_pd(r0, _mm256_broadcast_sd(&d.x())), _mm256_mul_pd(r1, _mm256_broadcast_sd(&d.y())));
  rd = _mm256_add_pd(rd, _mm256_mul_pd(r2, _mm256_broadcast_sd(&d.z())));
  double t[4];
  _mm256_storeu_pd(t, _mm256_sub_pd(load3(centre.data()), rd));
  double* f = frame.v;
  _mm256_store_pd(f, r0);
  _mm256_store_pd(f + 4, _mm256_loadu_pd(R + 4));
  f[8] = R[8];
  f[9] = t[0];
  f[10] = t[1];
  f[11] = t[2];
}

// moveParticles compiled for AVX (the same operations, one register per four doubles).
void moveParticlesAvx(int begin, int end, const ParticleMemberships& memberships, const GoalFrame* frame,
                      const Vec3* rest, const Vec3& restRef, double stiffness, const std::uint8_t* pinned, Vec3* p) {
  moveParticles(begin, end, memberships, frame, rest, restRef, stiffness, pinned, p);
}
#pragma GCC pop_options
#endif

// Whether a kernel takes its AVX loops: where the caller allows them and the CPU has AVX (the AVX
// loops give the same bits as the SSE2 ones; allowAvx = false is for the test that checks it).
bool useAvx(bool allowAvx) {
  static const bool hasAvx = rotationLaneWidth() >= 4;
  return allowAvx && hasAvx;
}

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
    clusterApqAvx(k0, k1, clusters, rest, p.data(), ref, invMass, centre, a);
    if (source != RotationSource::Apq) a = Mat3(a * rest.aqqInverse[c]);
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
  const bool avx = useAvx(allowAvx);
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

void makeGoalFrames(int begin, int end, const ClusterRest& rest, const Vec3& restRef,
                    const std::vector<Mat3>& rotation, const std::vector<Vec3>& centre, std::vector<GoalFrame>& frame,
                    bool allowAvx) {
  const bool avx = useAvx(allowAvx);
  (void)avx;
  for (int c = begin; c < end; ++c) {
    const Vec3 d = rest.centre[c] - restRef;
#ifdef CLEAVE_AVX_KERNELS
    if (avx && rest.shape.empty()) {
      rigidFrameAvx(rotation[c], centre[c], d, frame[c]);
      continue;
    }
#endif
    const Mat3 m = rest.shape.empty() ? rotation[c] : Mat3(rotation[c] * rest.shape[c]);
    double* f = frame[c].v;
    std::memcpy(f, m.data(), 9 * sizeof(double));
    for (int j = 0; j < 3; ++j) f[9 + j] = centre[c][j] - ((m(j, 0) * d.x() + m(j, 1) * d.y()) + m(j, 2) * d.z());
  }
}

void moveTowardGoals(int begin, int end, const ParticleMemberships& memberships, const std::vector<GoalFrame>& frame,
                     const std::vector<Vec3>& rest, const Vec3& restRef, double stiffness,
                     const std::vector<std::uint8_t>& pinned, std::vector<Vec3>& p, bool allowAvx) {
#ifdef CLEAVE_AVX_KERNELS
  if (useAvx(allowAvx)) {
    moveParticlesAvx(begin, end, memberships, frame.data(), rest.data(), restRef, stiffness, pinned.data(), p.data());
    return;
  }
#endif
  (void)allowAvx;
  moveParticlesSse2(begin, end, memberships, frame.data(), rest.data(), restRef, stiffness, pinned.data(), p.data());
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
