#include "shape_matching.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "cleave/rotation.h"
#include "rotation_batch.h"

namespace cleave {

void predictPositions(int begin, int end, double h, const Vec3& gravity, const Vec3& origin,
                      const std::vector<double>& mass, const std::vector<Vec3>& x, const std::vector<Vec3>& v,
                      const std::vector<Vec3>& force, const std::vector<std::uint8_t>& held,
                      const std::vector<Vec3>& pinVelocity, std::vector<Vec3>& p) {
  for (int i = begin; i < end; ++i) {
    const Vec3 vi = held[i] == 0 ? Vec3(v[i] + h * (gravity + force[i] / mass[i]))
                    : held[i] == kHeldByPin ? pinVelocity[i] : Vec3::Zero();
    p[i] = (x[i] - origin) + h * vi;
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

// clusterMatrix's sums (Müller 2005 eq. 7 in one pass): row i = Σ p_i (w m q, w m) over the members
// k0..k1 of a cluster, i = x, y, z; that is row i of Apq = Σ w m p qᵀ followed by S_i = Σ w m p_i.
// With Σ w m q = 0 (q are offsets from the rest centre) Σ w m p qᵀ = Σ w m (p − c) qᵀ. Alternate
// members go into two partial sums (two chains of adds), then their sum. Writes centre = S·invMass
// and entry e of Apq (column-major) to apq[e·stride]. Compiled twice (AVX and SSE2) with the same
// operations, so both give the same bits; inlined into each, so the rows never go through memory.
//
// With Prefetch (the table has prefetchEnd memberships) the loop also asks for the offset
// kPrefetchAhead memberships on. See prefetchEndFor.
constexpr int kPrefetchAhead = 256;  // memberships (8 KB)

template <bool Prefetch>
[[gnu::always_inline]] inline void clusterSums(int k0, int k1, const int* members, const WeightedOffset* offset,
                                               const Vec3* p, double invMass, Vec3& centre, double* apq, int stride,
                                               int prefetchEnd) {
  V4 x0 = {0, 0, 0, 0}, y0 = x0, z0 = x0, x1 = x0, y1 = x0, z1 = x0;
  int k = k0;
  for (; k + 1 < k1; k += 2) {
    if constexpr (Prefetch) __builtin_prefetch(offset + std::min(k + kPrefetchAhead, prefetchEnd - 1), 0, 0);
    const double* pa = p[members[k]].data();
    const double* pb = p[members[k + 1]].data();
    const V4 ua = loadV4(offset[k].v), ub = loadV4(offset[k + 1].v);
    x0 += pa[0] * ua;
    y0 += pa[1] * ua;
    z0 += pa[2] * ua;
    x1 += pb[0] * ub;
    y1 += pb[1] * ub;
    z1 += pb[2] * ub;
  }
  if (k < k1) {
    const double* pa = p[members[k]].data();
    const V4 ua = loadV4(offset[k].v);
    x0 += pa[0] * ua;
    y0 += pa[1] * ua;
    z0 += pa[2] * ua;
  }
  const V4 row[3] = {x0 + x1, y0 + y1, z0 + z1};
  centre = Vec3(row[0][3] * invMass, row[1][3] * invMass, row[2][3] * invMass);
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) apq[(3 * j + i) * stride] = row[i][j];
}

// clusterSums with the prefetch where prefetchEnd > 0, without it otherwise (two loops, so the loop
// for small tables carries no prefetch test).
[[gnu::always_inline]] inline void clusterSumsFor(int k0, int k1, const int* members, const WeightedOffset* offset,
                                                  const Vec3* p, double invMass, Vec3& centre, double* apq,
                                                  int stride, int prefetchEnd) {
  if (prefetchEnd > 0) {
    clusterSums<true>(k0, k1, members, offset, p, invMass, centre, apq, stride, prefetchEnd);
  } else {
    clusterSums<false>(k0, k1, members, offset, p, invMass, centre, apq, stride, 0);
  }
}

void clusterSumsSse2(int k0, int k1, const int* members, const WeightedOffset* offset, const Vec3* p, double invMass,
                     Vec3& centre, double* apq, int stride, int prefetchEnd) {
  clusterSumsFor(k0, k1, members, offset, p, invMass, centre, apq, stride, prefetchEnd);
}

// matchClusters' batch fill: for lane l < n, cluster c0 + l's centre (into centre[l]) and Apq (clusterSums,
// with its prefetchEnd) straight into lane l of a (entry e in a[e][l]), used[l] = true; a zero matrix in the
// other lanes and for massless clusters (their centre as clusterMatrix gives it). clusterSums inlined
// for all the lanes, compiled twice (AVX and SSE2) with the same operations.
[[gnu::always_inline]] inline void fillLanes(int c0, int n, int prefetchEnd, const int* memberOffsets,
                                             const int* members, const WeightedOffset* offset, const double* mass,
                                             const Vec3* p, Vec3* centre, double (&a)[9][kRotationBatch],
                                             bool (&used)[kRotationBatch]) {
  for (int l = 0; l < kRotationBatch; ++l) {
    const int c = c0 + l;
    used[l] = false;
    if (l < n) {
      const int k0 = memberOffsets[c], k1 = memberOffsets[c + 1];
      if (mass[c] > 0) {
        clusterSumsFor(k0, k1, members, offset, p, 1.0 / mass[c], centre[l], &a[0][l], kRotationBatch, prefetchEnd);
        used[l] = true;
        continue;
      }
      centre[l] = k1 > k0 ? p[members[k0]] : Vec3::Zero();
    }
    for (int e = 0; e < 9; ++e) a[e][l] = 0.0;
  }
}

void fillLanesSse2(int c0, int n, int prefetchEnd, const int* memberOffsets, const int* members,
                   const WeightedOffset* offset, const double* mass, const Vec3* p, Vec3* centre,
                   double (&a)[9][kRotationBatch], bool (&used)[kRotationBatch]) {
  fillLanes(c0, n, prefetchEnd, memberOffsets, members, offset, mass, p, centre, a, used);
}

// matchClusters' goal frames of rigid clusters, lane-wise (goalFrame's operations in its order): for
// l < n, frame[l] = (R_l, t_l), t_j = c_j − ((R_j0 d_x + R_j1 d_y) + R_j2 d_z), from the rows of R
// (column-major entries), the centres c and d = c⁰ − r⁰. Compiled twice (AVX and SSE2).
[[gnu::always_inline]] inline void rigidFrames(int n, const double (&r)[9][kRotationBatch],
                                               const double (&c)[3][kRotationBatch],
                                               const double (&d)[3][kRotationBatch], GoalFrame* frame) {
  double t[3][kRotationBatch];
  for (int l = 0; l < kRotationBatch; l += 4) {
    const V4 dx = loadV4(&d[0][l]), dy = loadV4(&d[1][l]), dz = loadV4(&d[2][l]);
    for (int j = 0; j < 3; ++j) {
      const V4 tj = loadV4(&c[j][l]) - ((loadV4(&r[j][l]) * dx + loadV4(&r[3 + j][l]) * dy) + loadV4(&r[6 + j][l]) * dz);
      std::memcpy(&t[j][l], &tj, sizeof tj);
    }
  }
  for (int l = 0; l < n; ++l) {
    double* f = frame[l].v;
    for (int e = 0; e < 9; ++e) f[e] = r[e][l];
    for (int j = 0; j < 3; ++j) f[9 + j] = t[j][l];
  }
}

void rigidFramesSse2(int n, const double (&r)[9][kRotationBatch], const double (&c)[3][kRotationBatch],
                     const double (&d)[3][kRotationBatch], GoalFrame* frame) {
  rigidFrames(n, r, c, d, frame);
}

// moveTowardGoals' loop (see shape_matching.h): per particle, the frames of its clusters summed with
// alternate entries into two partial sums (two independent chains of adds) and then their sum, and the
// goal from the sum. Compiled twice (AVX and SSE2) with the same operations.
[[gnu::always_inline]] inline void moveParticles(int begin, int end, const ParticleMemberships& memberships,
                                                 const GoalFrame* frame, const Vec3* rest, const Vec3& restRef,
                                                 double stiffness, const std::uint8_t* held, Vec3* p) {
  const int* cluster = memberships.cluster.data();
  const int* offsets = memberships.offsets.data();
  for (int i = begin; i < end; ++i) {
    const int e0 = offsets[i], e1 = offsets[i + 1];
    if (held[i] || e1 == e0) continue;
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
                       const Vec3* rest, const Vec3& restRef, double stiffness, const std::uint8_t* held, Vec3* p) {
  moveParticles(begin, end, memberships, frame, rest, restRef, stiffness, held, p);
}

#pragma GCC diagnostic pop

#ifdef CLEAVE_AVX_KERNELS
#pragma GCC push_options
#pragma GCC target("avx")
// clusterSums compiled for AVX (the same operations, one register per four doubles).
void clusterSumsAvx(int k0, int k1, const int* members, const WeightedOffset* offset, const Vec3* p, double invMass,
                    Vec3& centre, double* apq, int stride, int prefetchEnd) {
  clusterSumsFor(k0, k1, members, offset, p, invMass, centre, apq, stride, prefetchEnd);
}

// fillLanes compiled for AVX.
void fillLanesAvx(int c0, int n, int prefetchEnd, const int* memberOffsets, const int* members,
                  const WeightedOffset* offset, const double* mass, const Vec3* p, Vec3* centre,
                  double (&a)[9][kRotationBatch], bool (&used)[kRotationBatch]) {
  fillLanes(c0, n, prefetchEnd, memberOffsets, members, offset, mass, p, centre, a, used);
}

// rigidFrames compiled for AVX.
void rigidFramesAvx(int n, const double (&r)[9][kRotationBatch], const double (&c)[3][kRotationBatch],
                    const double (&d)[3][kRotationBatch], GoalFrame* frame) {
  rigidFrames(n, r, c, d, frame);
}

// moveParticles compiled for AVX (the same operations, one register per four doubles).
void moveParticlesAvx(int begin, int end, const ParticleMemberships& memberships, const GoalFrame* frame,
                      const Vec3* rest, const Vec3& restRef, double stiffness, const std::uint8_t* held, Vec3* p) {
  moveParticles(begin, end, memberships, frame, rest, restRef, stiffness, held, p);
}
#pragma GCC pop_options
#endif

thread_local bool tlsSse2Only = false;  // see Sse2KernelsOnThisThread

// Whether a kernel takes its AVX loops: where the CPU has AVX and this thread has not asked for SSE2
// (the AVX loops give the same bits as the SSE2 ones).
bool useAvx() {
  static const bool hasAvx = rotationLaneWidth() >= 4;
  return hasAvx && !tlsSse2Only;
}

// clusterSums' prefetchEnd for a table: its membership count where its offsets take at least
// kPrefetchFromBytes, else 0 (no prefetch). A pass over such a table streams the offsets from memory,
// and the hardware's own prefetch ran too short a distance ahead of it. Box, 2 rings, 10 iterations,
// one thread, always prefetching 8 KB ahead against never, alternating runs (ms a step):
//   offsets  2.3 MB (10k particles)   1.84 -> 1.91    17.8 MB (71k)   17.6 -> 15.8
//            7.6 MB (31k)             5.98 -> 6.14    25.3 MB (100k)  26.7 -> 23.0
//           12.0 MB (48k)             9.92 -> 9.96
// (below the threshold the prefetches cost more than they save: the table stays in the caches).
constexpr std::size_t kPrefetchFromBytes = std::size_t{16} << 20;
int prefetchEndFor(const Clusters& clusters) {
  return prefetchesOffsets(clusters) ? static_cast<int>(clusters.members.size()) : 0;
}

// Centre c and A (Apq, or Apq·Aqq⁻¹) of cluster c at positions p, entry e of A (column-major) to
// a[e·stride] (stride 1: a Mat3; kRotationBatch: a lane of RotationLanes::a); false for a massless
// cluster (a not written). Body::step passes positions relative to the body's particle nearest its
// rest centroid: the sums' rounding then scales with the distance from that particle over the cluster's
// size, however far the body is from the world origin.
bool clusterMatrix(int c, const Clusters& clusters, const ClusterRest& rest, const std::vector<Vec3>& p,
                   RotationSource source, bool avx, Vec3& centre, double* a, int stride) {
  const int k0 = clusters.memberOffsets[c], k1 = clusters.memberOffsets[c + 1];
  if (!(rest.mass[c] > 0)) {
    centre = k1 > k0 ? p[clusters.members[k0]] : Vec3::Zero();
    return false;
  }
  // A straight into a (RotationSource::Apq), or Apq into a Mat3 first.
  Mat3 apq;
  const bool direct = source == RotationSource::Apq;
  double* out = direct ? a : apq.data();
  const int outStride = direct ? stride : 1;
  const double invMass = 1.0 / rest.mass[c];
  const int* members = clusters.members.data();
  const WeightedOffset* offset = rest.weightedOffset.data();
  const int prefetchEnd = prefetchEndFor(clusters);
#ifdef CLEAVE_AVX_KERNELS
  if (avx) {
    clusterSumsAvx(k0, k1, members, offset, p.data(), invMass, centre, out, outStride, prefetchEnd);
  } else
#endif
  {
    clusterSumsSse2(k0, k1, members, offset, p.data(), invMass, centre, out, outStride, prefetchEnd);
  }
  (void)avx;
  if (!direct) {
    const Mat3 m = apq * rest.aqqInverse[c];
    for (int e = 0; e < 9; ++e) a[e * stride] = m.data()[e];
  }
  return true;
}

// Cluster c's goal frame from its rotation R and centre (see GoalFrame): M = R, or R·Fᵖ where the
// cluster has a plastic rest shape, and t_j = c_j − ((M_j0 d_x + M_j1 d_y) + M_j2 d_z), d = c⁰ − r⁰.
void goalFrame(int c, const ClusterRest& rest, const Vec3& restRef, const Mat3& rotation, const Vec3& centre,
               GoalFrame& frame) {
  const Vec3 d = rest.centre[c] - restRef;
  const Mat3 m = rest.shape.empty() ? rotation : Mat3(rotation * rest.shape[c]);
  std::memcpy(frame.v, m.data(), 9 * sizeof(double));
  for (int j = 0; j < 3; ++j) frame.v[9 + j] = centre[j] - ((m(j, 0) * d.x() + m(j, 1) * d.y()) + m(j, 2) * d.z());
}

}  // namespace

Sse2KernelsOnThisThread::Sse2KernelsOnThisThread() : previous_(tlsSse2Only) { tlsSse2Only = true; }
Sse2KernelsOnThisThread::~Sse2KernelsOnThisThread() { tlsSse2Only = previous_; }

bool prefetchesOffsets(const Clusters& clusters) {
  return clusters.members.size() * sizeof(WeightedOffset) >= kPrefetchFromBytes;
}

void matchClusters(int begin, int end, const Clusters& clusters, const ClusterRest& rest, const Vec3& restRef,
                   const std::vector<Vec3>& p, RotationSource source, RotationMethod method,
                   int quaternionIterations, std::vector<Quat>& warm, std::vector<Mat3>* rotation,
                   std::vector<Vec3>& centre, std::vector<GoalFrame>& frame) {
  const bool avx = useAvx();
  if (method == RotationMethod::Svd) {
    for (int c = begin; c < end; ++c) {
      Mat3 a;
      const bool used = clusterMatrix(c, clusters, rest, p, source, avx, centre[c], a.data(), 1);
      const Mat3 r = used ? extractRotation(a, method, warm[c], quaternionIterations) : Mat3::Identity();
      if (rotation) (*rotation)[c] = r;
      goalFrame(c, rest, restRef, r, centre[c], frame[c]);
    }
    return;
  }
  // Warm quaternion or warm Newton: the matrices of kRotationBatch clusters go straight into the lanes of one batch
  // and the results straight back to the clusters (a lane's result does not depend on its batch or
  // lane, see rotation_batch.h; a massless cluster is an unused lane, a zero matrix, and gets the
  // identity).
  constexpr int L = kRotationBatch;
  RotationLanes lanes;
  const int* memberOffsets = clusters.memberOffsets.data();
  const int* members = clusters.members.data();
  const WeightedOffset* offset = rest.weightedOffset.data();
  const double* mass = rest.mass.data();
  const int prefetchEnd = prefetchEndFor(clusters);
  for (int c0 = begin; c0 < end; c0 += L) {
    const int n = std::min(L, end - c0);
    bool used[L];
    // Apq of each lane (clusterMatrix's sums; F = Apq·Aqq⁻¹ from them as clusterMatrix does).
#ifdef CLEAVE_AVX_KERNELS
    if (avx) {
      fillLanesAvx(c0, n, prefetchEnd, memberOffsets, members, offset, mass, p.data(), centre.data() + c0, lanes.a, used);
    } else
#endif
    {
      fillLanesSse2(c0, n, prefetchEnd, memberOffsets, members, offset, mass, p.data(), centre.data() + c0, lanes.a, used);
    }
    if (source != RotationSource::Apq)
      for (int l = 0; l < n; ++l) {
        if (!used[l]) continue;
        Mat3 apq;
        for (int e = 0; e < 9; ++e) apq.data()[e] = lanes.a[e][l];
        const Mat3 m = apq * rest.aqqInverse[c0 + l];
        for (int e = 0; e < 9; ++e) lanes.a[e][l] = m.data()[e];
      }
    for (int l = 0; l < L; ++l) lanes.setStart(l, used[l] ? warm[c0 + l] : Quat::Identity());
    if (method == RotationMethod::WarmNewton) {
      solveRotationLanesNewton(lanes);
    } else {
      solveRotationLanes(lanes, quaternionIterations);
    }
    for (int l = 0; l < n; ++l) {
      if (used[l]) {
        warm[c0 + l] = lanes.result(l);
      } else {
        for (int e = 0; e < 9; ++e) lanes.r[e][l] = e % 4 == 0 ? 1.0 : 0.0;
      }
    }
    if (rotation)
      for (int l = 0; l < n; ++l) (*rotation)[c0 + l] = lanes.rotation(l);
    if (!rest.shape.empty()) {
      for (int l = 0; l < n; ++l) goalFrame(c0 + l, rest, restRef, lanes.rotation(l), centre[c0 + l], frame[c0 + l]);
      continue;
    }
    // Rigid clusters' frames lane-wise (rigidFrames: goalFrame's operations in the same order).
    double d[3][L], cl[3][L];
    for (int l = 0; l < L; ++l)
      for (int j = 0; j < 3; ++j) {
        d[j][l] = l < n ? rest.centre[c0 + l][j] - restRef[j] : 0.0;
        cl[j][l] = l < n ? centre[c0 + l][j] : 0.0;
      }
#ifdef CLEAVE_AVX_KERNELS
    if (avx) {
      rigidFramesAvx(n, lanes.r, cl, d, frame.data() + c0);
      continue;
    }
#endif
    rigidFramesSse2(n, lanes.r, cl, d, frame.data() + c0);
  }
}

void makeGoalFrames(int begin, int end, const ClusterRest& rest, const Vec3& restRef,
                    const std::vector<Mat3>& rotation, const std::vector<Vec3>& centre, std::vector<GoalFrame>& frame) {
  for (int c = begin; c < end; ++c) goalFrame(c, rest, restRef, rotation[c], centre[c], frame[c]);
}

void moveTowardGoals(int begin, int end, const ParticleMemberships& memberships, const std::vector<GoalFrame>& frame,
                     const std::vector<Vec3>& rest, const Vec3& restRef, double stiffness,
                     const std::vector<std::uint8_t>& held, std::vector<Vec3>& p) {
#ifdef CLEAVE_AVX_KERNELS
  if (useAvx()) {
    moveParticlesAvx(begin, end, memberships, frame.data(), rest.data(), restRef, stiffness, held.data(), p.data());
    return;
  }
#endif
  moveParticlesSse2(begin, end, memberships, frame.data(), rest.data(), restRef, stiffness, held.data(), p.data());
}

Mat3 clusterDeformation(const Clusters& clusters, const ClusterRest& rest, const std::vector<Vec3>& x, int c) {
  const int k0 = clusters.memberOffsets[c], k1 = clusters.memberOffsets[c + 1];
  Vec3 sum = Vec3::Zero();
  for (int k = k0; k < k1; ++k) sum += rest.weightedOffset[k].weightedMass() * x[clusters.members[k]];
  const Vec3 cc = sum / rest.mass[c];
  Mat3 apq = Mat3::Zero();
  for (int k = k0; k < k1; ++k)
    apq.noalias() += (x[clusters.members[k]] - cc) * rest.weightedOffset[k].weightedQ().transpose();
  return apq * rest.aqqInverse[c];
}

bool clusterDeformationBySums(int c, const Clusters& clusters, const ClusterRest& rest, const std::vector<Vec3>& p,
                              Mat3& f) {
  Vec3 centre;
  return clusterMatrix(c, clusters, rest, p, RotationSource::DeformationGradient, useAvx(), centre, f.data(), 1);
}

void clusterDeformationsBySums(int c0, int n, const Clusters& clusters, const ClusterRest& rest,
                               const std::vector<Vec3>& p, Mat3* f, bool* used) {
  // fillLanes' sums (the same as clusterMatrix's, inlined for all the lanes), then clusterMatrix's product.
  alignas(64) double a[9][kRotationBatch];
  bool lane[kRotationBatch];
  Vec3 centre[kRotationBatch];
  const int* memberOffsets = clusters.memberOffsets.data();
  const int* members = clusters.members.data();
  const WeightedOffset* offset = rest.weightedOffset.data();
  const double* mass = rest.mass.data();
  const int prefetchEnd = prefetchEndFor(clusters);
#ifdef CLEAVE_AVX_KERNELS
  if (useAvx()) {
    fillLanesAvx(c0, n, prefetchEnd, memberOffsets, members, offset, mass, p.data(), centre, a, lane);
  } else
#endif
  {
    fillLanesSse2(c0, n, prefetchEnd, memberOffsets, members, offset, mass, p.data(), centre, a, lane);
  }
  for (int l = 0; l < n; ++l) {
    used[l] = lane[l];
    if (!lane[l]) continue;
    Mat3 apq;
    for (int e = 0; e < 9; ++e) apq.data()[e] = a[e][l];
    f[l] = apq * rest.aqqInverse[c0 + l];
  }
}

void updateVelocities(int begin, int end, double h, double damping, double maxSpeed, const Vec3& origin,
                      const std::vector<Vec3>& x, const std::vector<Vec3>& p, std::vector<Vec3>& xOut,
                      std::vector<Vec3>& vOut) {
  const double decay = damping > 0 ? std::exp(-damping * h) : 1.0;
  for (int i = begin; i < end; ++i) {
    Vec3 vi = (p[i] - (x[i] - origin)) / h;
    if (damping > 0) vi *= decay;
    const double speed2 = vi.squaredNorm();
    if (speed2 > maxSpeed * maxSpeed) vi *= maxSpeed / std::sqrt(speed2);
    vOut[i] = vi;
    xOut[i] = p[i] + origin;
  }
}

}  // namespace cleave
