// Rotation extraction, principal stretch and thresholded pseudo-inverse (see rotation.h).
#include "cleave/rotation.h"

#include <cfenv>
#include <cmath>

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

bool isUsableQuaternion(const Quat& q) {
  const Eigen::Vector4d& c = q.coeffs();
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(c[i])) return false;
  }
  // Below this the squared norm underflows and normalising would divide by zero.
  return c.cwiseAbs().maxCoeff() > 1e-150;
}

Quat normalisedOrIdentity(const Quat& q) {
  if (!isUsableQuaternion(q)) return Quat::Identity();
  const double n2 = q.squaredNorm();
  // A warm start from the last call is unit to round-off: one Newton step for 1/√n2 (error
  // O((n2 − 1)²)) instead of a sqrt and a division.
  if (std::fabs(n2 - 1.0) < 1e-8) return Quat(q.coeffs() * (0.5 * (3.0 - n2)));
  return q.normalized();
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

// One batch of up to kRotationBatch lanes. Lanes with active[l] = false from the start (padding, or
// a zero or non-finite A) hold the identity matrix and keep their quaternion; their arithmetic stays
// finite, so the batch raises no FP exception either.
void warmQuaternionLanes(const double (&an)[9][kRotationBatch], double (&qs)[4][kRotationBatch],
                         bool (&activeLane)[kRotationBatch], int iterations) {
  constexpr int H = kHalves;
  V2 a[9][H], q[4][H];
  M2 active[H];
  for (int h = 0; h < H; ++h) {
    for (int e = 0; e < 9; ++e) a[e][h] = V2{an[e][2 * h], an[e][2 * h + 1]};
    for (int e = 0; e < 4; ++e) q[e][h] = V2{qs[e][2 * h], qs[e][2 * h + 1]};
    active[h] = M2{activeLane[2 * h] ? -1LL : 0LL, activeLane[2 * h + 1] ? -1LL : 0LL};
  }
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
  for (int h = 0; h < H; ++h)
    for (int e = 0; e < 4; ++e) {
      qs[e][2 * h] = q[e][h][0];
      qs[e][2 * h + 1] = q[e][h][1];
    }
}

}  // namespace

void warmQuaternionRotations(int count, const Mat3* A, Quat* warm, Mat3* R, int iterations) {
  constexpr int L = kRotationBatch;
  for (int k0 = 0; k0 < count; k0 += L) {
    double an[9][L], q[4][L];
    bool active[L];
    for (int l = 0; l < L; ++l) {
      const int k = k0 + l;
      Quat start = Quat::Identity();
      Mat3 a = Mat3::Identity();
      active[l] = false;
      if (k < count) {
        start = normalisedOrIdentity(warm[k]);
        if (allEntriesFinite(A[k])) {
          const double scale = maxAbsEntry(A[k]);
          if (scale > 0.0) {
            // One division instead of nine where 1/scale is finite (scale ≥ 2⁻¹⁰⁰⁰); entries then lie
            // in [-1, 1] up to an ulp, which changes nothing (only the relative ε depends on the scale).
            a = scale >= 0x1p-1000 ? Mat3(A[k] * (1.0 / scale)) : normalised(A[k], scale);
            active[l] = true;
          }
        }
      }
      for (int e = 0; e < 9; ++e) an[e][l] = a.data()[e];
      q[0][l] = start.w();
      q[1][l] = start.x();
      q[2][l] = start.y();
      q[3][l] = start.z();
    }
    warmQuaternionLanes(an, q, active, iterations);
    for (int l = 0; l < L && k0 + l < count; ++l) {
      warm[k0 + l] = Quat(q[0][l], q[1][l], q[2][l], q[3][l]);
      if (R) R[k0 + l] = warm[k0 + l].toRotationMatrix();
    }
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
