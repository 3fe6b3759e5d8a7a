// Rotation extraction, principal stretch and thresholded pseudo-inverse (see rotation.h).
#include "cleave/rotation.h"

#include <cfenv>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "rotation_batch.h"

namespace cleave {
namespace {

// Entry-wise check with std::isfinite: Eigen's allFinite() computes x − x, which raises FE_INVALID
// on an infinite entry and would trip the test suite's FP traps.
bool allEntriesFinite(const Mat3& A) {
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(A.data()[i])) return false;
  }
  return true;
}

// Largest |entry|; 0 for the zero matrix. Only called on finite matrices.
double maxAbsEntry(const Mat3& A) {
  double m = 0.0;
  for (int i = 0; i < 9; ++i) {
    const double a = std::fabs(A.data()[i]);
    m = a > m ? a : m;
  }
  return m;
}

// A / max|a_ij| (entries in [-1, 1]); divides rather than multiplying by the reciprocal because
// 1/max overflows for subnormal max. Precondition: finite A with scale > 0.
Mat3 normalised(const Mat3& A, double scale) { return A / scale; }

// Eigen's 2×2 Jacobi step can overflow internally on tiny off-diagonal remainders (harmlessly: the
// result is still right), which would trip a host's or the tests' FP traps; hold them for the SVD.
Eigen::JacobiSVD<Mat3> quietSvd(const Mat3& A) {
  std::fenv_t env;
  feholdexcept(&env);
  Eigen::JacobiSVD<Mat3> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  std::fesetenv(&env);
  return svd;
}

}  // namespace

Mat3 rotationBySvd(const Mat3& A) {
  if (!allEntriesFinite(A)) return Mat3::Identity();
  const double scale = maxAbsEntry(A);
  if (scale == 0.0) return Mat3::Identity();
  const Eigen::JacobiSVD<Mat3> svd = quietSvd(normalised(A, scale));
  Mat3 U = svd.matrixU();
  const Mat3& V = svd.matrixV();
  // Reflection fix: the closest proper rotation flips the direction of least stretch (Eigen sorts
  // singular values decreasingly, so that is column 2).
  if ((U * V.transpose()).determinant() < 0.0) U.col(2) = -U.col(2);
  return U * V.transpose();
}


namespace {

// Two lanes in one SSE2 register (GCC/Clang vector extension): element-wise IEEE operations, so each
// lane computes exactly what the scalar expression computes; comparisons give all-ones/zero masks.
using V2 = double __attribute__((vector_size(16)));
using M2 = long long __attribute__((vector_size(16)));
constexpr int kHalves = kRotationBatch / 2;
static_assert(kRotationBatch % 2 == 0, "lanes are processed two per register");

inline V2 pick(M2 mask, V2 a, V2 b) { return (V2)(((M2)a & mask) | ((M2)b & ~mask)); }  // mask ? a : b
inline V2 absolute(V2 x) { return (V2)((M2)x & M2{0x7fffffffffffffffLL, 0x7fffffffffffffffLL}); }
inline bool anyLane(M2 m) { return (m[0] | m[1]) != 0; }

// One batch of kRotationBatch lanes, two per register. Lanes with active = 0 from the start (padding,
// or a zero or non-finite A) hold the identity matrix and keep their quaternion; their arithmetic
// stays finite, so the batch raises no FP exception either.
void warmQuaternionLanes(const V2 (&a)[9][kHalves], V2 (&q)[4][kHalves], M2 (&active)[kHalves], int iterations) {
  constexpr int H = kHalves;
  for (int it = 0; it < iterations; ++it) {
    V2 wx[H], wy[H], wz[H], theta2[H];
    for (int h = 0; h < H; ++h) {
      const V2 w = q[0][h], x = q[1][h], y = q[2][h], z = q[3][h];
      // R = rotation matrix of the unit quaternion (w, x, y, z).
      const V2 tx = 2 * x, ty = 2 * y, tz = 2 * z;
      const V2 twx = tx * w, twy = ty * w, twz = tz * w, txx = tx * x, txy = ty * x, txz = tz * x;
      const V2 tyy = ty * y, tyz = tz * y, tzz = tz * z;
      const V2 r00 = 1 - (tyy + tzz), r01 = txy - twz, r02 = txz + twy;
      const V2 r10 = txy + twz, r11 = 1 - (txx + tzz), r12 = tyz - twx;
      const V2 r20 = txz - twy, r21 = tyz + twx, r22 = 1 - (txx + tyy);
      // Columns of A: (a[3i], a[3i+1], a[3i+2]) (column-major).
      const V2 A00 = a[0][h], A10 = a[1][h], A20 = a[2][h], A01 = a[3][h], A11 = a[4][h], A21 = a[5][h],
               A02 = a[6][h], A12 = a[7][h], A22 = a[8][h];
      // Müller et al. 2016 (MIG): ω = Σ r_i × a_i / (|Σ r_i · a_i| + ε), ε = 1e-9 (relative: |A|max = 1).
      const V2 ox = (r10 * A20 - r20 * A10) + (r11 * A21 - r21 * A11) + (r12 * A22 - r22 * A12);
      const V2 oy = (r20 * A00 - r00 * A20) + (r21 * A01 - r01 * A21) + (r22 * A02 - r02 * A22);
      const V2 oz = (r00 * A10 - r10 * A00) + (r01 * A11 - r11 * A01) + (r02 * A12 - r12 * A02);
      const V2 traceRA = (r00 * A00 + r10 * A10 + r20 * A20) + (r01 * A01 + r11 * A11 + r21 * A21) +
                         (r02 * A02 + r12 * A12 + r22 * A22);
      const V2 inv = 1.0 / (absolute(traceRA) + 1e-9);
      wx[h] = ox * inv;
      wy[h] = oy * inv;
      wz[h] = oz * inv;
      theta2[h] = wx[h] * wx[h] + wy[h] * wy[h] + wz[h] * wz[h];
    }
    // Converged: a step below 1e-15 rad changes nothing in double precision; the lane stops.
    bool any = false, large = false;
    M2 big[H];
    for (int h = 0; h < H; ++h) {
      active[h] = active[h] & ~(M2)(theta2[h] < 1e-30);
      big[h] = active[h] & ~(M2)(theta2[h] < 1.0 / 256.0);
      any = any || anyLane(active[h]);
      large = large || anyLane(big[h]);
    }
    if (!any) break;
    // exp(ω) = (cos(θ/2), sin(θ/2)·ω/θ), θ = |ω|: cos(θ/2) and sin(θ/2)/θ from θ² by the Taylor series
    // in h = θ/2 below θ = 1/16 (first omitted terms below 3e-18 relative, i.e. under an ulp), with no
    // sqrt or division; libm above (rare once warm-started).
    V2 c[H], s[H];
    for (int h = 0; h < H; ++h) {
      const V2 h2 = 0.25 * theta2[h];
      constexpr double k2 = 1.0 / 2, k12 = 1.0 / 12, k30 = 1.0 / 30, k56 = 1.0 / 56;
      constexpr double k6 = 1.0 / 6, k20 = 1.0 / 20, k42 = 1.0 / 42, k72 = 1.0 / 72;
      c[h] = 1.0 - h2 * k2 * (1.0 - h2 * k12 * (1.0 - h2 * k30 * (1.0 - h2 * k56)));
      s[h] = 0.5 * (1.0 - h2 * k6 * (1.0 - h2 * k20 * (1.0 - h2 * k42 * (1.0 - h2 * k72))));
    }
    if (large) {
      for (int h = 0; h < H; ++h)
        for (int l = 0; l < 2; ++l) {
          if (!big[h][l]) continue;
          const double theta = std::sqrt(theta2[h][l]);
          c[h][l] = std::cos(0.5 * theta);
          s[h][l] = std::sin(0.5 * theta) / theta;
        }
    }
    for (int h = 0; h < H; ++h) {
      const V2 w = q[0][h], x = q[1][h], y = q[2][h], z = q[3][h];
      // q ← exp(ω)·q (Hamilton product).
      const V2 ux = s[h] * wx[h], uy = s[h] * wy[h], uz = s[h] * wz[h];
      const V2 rw = c[h] * w - (ux * x + uy * y + uz * z);
      const V2 rx = c[h] * x + w * ux + (uy * z - uz * y);
      const V2 ry = c[h] * y + w * uy + (uz * x - ux * z);
      const V2 rz = c[h] * z + w * uz + (ux * y - uy * x);
      // |exp(ω)| = |q| = 1 to round-off, so |r|² = 1 + δ with δ ~ 1e-16: one Newton step for
      // 1/√(1 + δ), (3 − |r|²)/2, leaves |q| − 1 at O(δ²), without a sqrt or a division.
      const V2 n = 0.5 * (3.0 - (rw * rw + rx * rx + ry * ry + rz * rz));
      q[0][h] = pick(active[h], rw * n, w);
      q[1][h] = pick(active[h], rx * n, x);
      q[2][h] = pick(active[h], ry * n, y);
      q[3][h] = pick(active[h], rz * n, z);
    }
  }
}

}  // namespace

namespace {

// |x| as its bit pattern: for non-negative doubles the integer order is the numeric order, and ±∞ and
// NaN have the patterns from kInfBits up, so an integer max over entries is max|a_ij| and tells at
// once whether all entries are finite — without a floating-point comparison (which would raise
// FE_INVALID on a NaN) and without a branch per entry.
constexpr std::uint64_t kInfBits = 0x7ff0000000000000ULL;
inline std::uint64_t absBits(double x) { return std::bit_cast<std::uint64_t>(x) & 0x7fffffffffffffffULL; }
inline std::uint64_t maxAbsBits(const double* v, int n) {
  std::uint64_t m = 0;
  for (int i = 0; i < n; ++i) {
    const std::uint64_t b = absBits(v[i]);
    m = b > m ? b : m;
  }
  return m;
}

// The start of an extraction: q normalised, or the identity where q is unusable (not finite, or
// max|c| ≤ 1e-150, below which the squared norm underflows and normalising would divide by zero).
Quat startQuaternion(const Quat& q) {
  const std::uint64_t m = maxAbsBits(q.coeffs().data(), 4);
  if (!(m < kInfBits && std::bit_cast<double>(m) > 1e-150)) return Quat::Identity();
  const double n2 = q.squaredNorm();
  // A warm start from the last call is unit to round-off: one Newton step for 1/√n2 (error
  // O((n2 − 1)²)) instead of a sqrt and a division.
  if (std::fabs(n2 - 1.0) < 1e-8) return Quat(q.coeffs() * (0.5 * (3.0 - n2)));
  return q.normalized();
}

// Two lanes' column-major 3×3 matrices from the lane registers r[0..8] (lane 0 and lane 1 of each).
inline void storeLanes(const V2 (&r)[9], double* out0, double* out1) {
  for (int e = 0; e < 8; e += 2) {
    const V2 lo = __builtin_shuffle(r[e], r[e + 1], M2{0, 2});  // (r[e][0], r[e+1][0])
    const V2 hi = __builtin_shuffle(r[e], r[e + 1], M2{1, 3});
    if (out0) std::memcpy(out0 + e, &lo, sizeof lo);
    if (out1) std::memcpy(out1 + e, &hi, sizeof hi);
  }
  if (out0) out0[8] = r[8][0];
  if (out1) out1[8] = r[8][1];
}

}  // namespace

void warmQuaternionLaneBatch(const Mat3* const (&A)[kRotationBatch], Quat* const (&warm)[kRotationBatch],
                             Mat3* const (&R)[kRotationBatch], int iterations) {
  constexpr int L = kRotationBatch, H = kHalves;
  double an[9][L], qs[4][L], inv[L], scale[L];
  bool active[L], anyTiny = false;
  for (int l = 0; l < L; ++l) {
    const Quat start = A[l] ? startQuaternion(*warm[l]) : Quat::Identity();
    qs[0][l] = start.w();
    qs[1][l] = start.x();
    qs[2][l] = start.y();
    qs[3][l] = start.z();
    // scale = max|a_ij| (maxAbsEntry); active where A is finite and non-zero. Inactive lanes hold the
    // identity (scaled by 1).
    const std::uint64_t m = A[l] ? maxAbsBits(A[l]->data(), 9) : 0;
    active[l] = A[l] && m < kInfBits && m != 0;
    scale[l] = std::bit_cast<double>(m);
    for (int e = 0; e < 9; ++e) an[e][l] = active[l] ? A[l]->data()[e] : (e % 4 == 0 ? 1.0 : 0.0);
    // One division instead of nine where 1/scale is finite (scale ≥ 2⁻¹⁰⁰⁰); entries then lie in
    // [-1, 1] up to an ulp, which changes nothing (only the relative ε depends on the scale).
    const bool tiny = active[l] && scale[l] < 0x1p-1000;
    inv[l] = active[l] && !tiny ? 1.0 / scale[l] : 1.0;
    anyTiny = anyTiny || tiny;
  }
  V2 a[9][H], q[4][H];
  M2 act[H];
  for (int h = 0; h < H; ++h) {
    const V2 s = V2{inv[2 * h], inv[2 * h + 1]};
    for (int e = 0; e < 9; ++e) a[e][h] = V2{an[e][2 * h], an[e][2 * h + 1]} * s;
    for (int e = 0; e < 4; ++e) q[e][h] = V2{qs[e][2 * h], qs[e][2 * h + 1]};
    act[h] = M2{active[2 * h] ? -1LL : 0LL, active[2 * h + 1] ? -1LL : 0LL};
  }
  if (anyTiny)  // subnormal scale: 1/scale overflows, divide instead (A / scale, as normalised)
    for (int l = 0; l < L; ++l)
      if (active[l] && scale[l] < 0x1p-1000)
        for (int e = 0; e < 9; ++e) a[e][l / 2][l % 2] = an[e][l] / scale[l];
  warmQuaternionLanes(a, q, act, iterations);
  for (int h = 0; h < H; ++h) {
    for (int k = 0; k < 2; ++k) {
      const int l = 2 * h + k;
      if (A[l]) *warm[l] = Quat(q[0][h][k], q[1][h][k], q[2][h][k], q[3][h][k]);
    }
    if (!R[2 * h] && !R[2 * h + 1]) continue;
    // R = the rotation matrix of q, with Eigen's Quaternion::toRotationMatrix formula (same operations
    // in the same order), column-major entries.
    const V2 w = q[0][h], x = q[1][h], y = q[2][h], z = q[3][h];
    const V2 tx = 2 * x, ty = 2 * y, tz = 2 * z;
    const V2 twx = tx * w, twy = ty * w, twz = tz * w, txx = tx * x, txy = ty * x, txz = tz * x;
    const V2 tyy = ty * y, tyz = tz * y, tzz = tz * z;
    const V2 r[9] = {1 - (tyy + tzz), txy + twz, txz - twy,   // column 0
                     txy - twz, 1 - (txx + tzz), tyz + twx,   // column 1
                     txz + twy, tyz - twx, 1 - (txx + tyy)};  // column 2
    storeLanes(r, R[2 * h] ? R[2 * h]->data() : nullptr, R[2 * h + 1] ? R[2 * h + 1]->data() : nullptr);
  }
}

void warmQuaternionRotations(int count, const Mat3* A, Quat* warm, Mat3* R, int iterations) {
  constexpr int L = kRotationBatch;
  for (int k0 = 0; k0 < count; k0 += L) {
    const Mat3* a[L];
    Quat* w[L];
    Mat3* r[L];
    for (int l = 0; l < L; ++l) {
      const bool used = k0 + l < count;
      a[l] = used ? A + k0 + l : nullptr;
      w[l] = used ? warm + k0 + l : nullptr;
      r[l] = used && R ? R + k0 + l : nullptr;
    }
    warmQuaternionLaneBatch(a, w, r, iterations);
  }
}

Quat rotationByWarmQuaternion(const Mat3& A, const Quat& warmStart, int iterations) {
  Quat q = warmStart;
  warmQuaternionRotations(1, &A, &q, nullptr, iterations);
  return q;
}

Mat3 extractRotation(const Mat3& A, RotationMethod method, Quat& warmStart, int quaternionIterations) {
  if (method == RotationMethod::Svd) {
    const Mat3 R = rotationBySvd(A);
    warmStart = Quat(R);
    warmStart.normalize();
    return R;
  }
  warmStart = rotationByWarmQuaternion(A, warmStart, quaternionIterations);
  return warmStart.toRotationMatrix();
}

namespace {

// principalStretch without the FP-environment hold (the callers hold it, once per matrix or per batch).
StretchInfo stretchHeld(const Mat3& F) {
  StretchInfo info{Vec3::Zero(), Vec3::UnitX(), Vec3::UnitX()};
  if (!allEntriesFinite(F)) return info;
  const double scale = maxAbsEntry(F);
  if (scale == 0.0) return info;
  const Eigen::JacobiSVD<Mat3> svd(normalised(F, scale), Eigen::ComputeFullU | Eigen::ComputeFullV);
  info.singularValues = svd.singularValues() * scale;
  Vec3 u = svd.matrixU().col(0);
  Vec3 v = svd.matrixV().col(0);
  // (u, v) and (−u, −v) are both valid; pick the one whose largest-|component| of v is positive.
  Eigen::Index k = 0;
  v.cwiseAbs().maxCoeff(&k);
  if (v[k] < 0.0) {
    u = -u;
    v = -v;
  }
  info.worldDirection = u;
  info.restDirection = v;
  return info;
}

}  // namespace

StretchInfo principalStretch(const Mat3& F) {
  StretchInfo info;
  principalStretches(1, &F, &info);
  return info;
}

void principalStretches(int count, const Mat3* F, StretchInfo* out) {
  // Held as in quietSvd (see there), once for the whole batch.
  std::fenv_t env;
  feholdexcept(&env);
  for (int k = 0; k < count; ++k) out[k] = stretchHeld(F[k]);
  std::fesetenv(&env);
}

Mat3 pseudoInverseSymmetric(const Mat3& S, double relativeThreshold) {
  if (!allEntriesFinite(S)) return Mat3::Zero();
  if (maxAbsEntry(S) == 0.0) return Mat3::Zero();
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(S);
  const Vec3& lambda = eig.eigenvalues();  // ascending
  const double lambdaMax = lambda[2];
  Vec3 inverse = Vec3::Zero();
  for (int i = 0; i < 3; ++i) {
    // 1e-300 floor: 1/λ ≤ 1e300 cannot overflow, nor can V diag(1/λ) Vᵀ.
    if (lambda[i] > relativeThreshold * lambdaMax && lambda[i] > 1e-300) inverse[i] = 1.0 / lambda[i];
  }
  const Mat3& V = eig.eigenvectors();
  return V * inverse.asDiagonal() * V.transpose();
}

}  // namespace cleave
