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

// One batch of up to kRotationBatch lanes. Lanes with active[l] = false from the start (padding, or
// a zero or non-finite A) hold the identity matrix and keep their quaternion; their arithmetic stays
// finite, so the batch raises no FP exception either.
void warmQuaternionLanes(const double (&an)[9][kRotationBatch], double (&q)[4][kRotationBatch],
                         bool (&active)[kRotationBatch], int iterations) {
  constexpr int L = kRotationBatch;
  for (int it = 0; it < iterations; ++it) {
    double wx[L], wy[L], wz[L], theta2[L];
    for (int l = 0; l < L; ++l) {
      const double w = q[0][l], x = q[1][l], y = q[2][l], z = q[3][l];
      // R = rotation matrix of the unit quaternion (w, x, y, z).
      const double tx = 2 * x, ty = 2 * y, tz = 2 * z;
      const double twx = tx * w, twy = ty * w, twz = tz * w, txx = tx * x, txy = ty * x, txz = tz * x;
      const double tyy = ty * y, tyz = tz * y, tzz = tz * z;
      const double r00 = 1 - (tyy + tzz), r01 = txy - twz, r02 = txz + twy;
      const double r10 = txy + twz, r11 = 1 - (txx + tzz), r12 = tyz - twx;
      const double r20 = txz - twy, r21 = tyz + twx, r22 = 1 - (txx + tyy);
      // Columns of A: (a[3i], a[3i+1], a[3i+2]) (column-major).
      const double A00 = an[0][l], A10 = an[1][l], A20 = an[2][l], A01 = an[3][l], A11 = an[4][l],
                   A21 = an[5][l], A02 = an[6][l], A12 = an[7][l], A22 = an[8][l];
      // Müller et al. 2016 (MIG): ω = Σ r_i × a_i / (|Σ r_i · a_i| + ε), ε = 1e-9 (relative: |A|max = 1).
      const double ox = (r10 * A20 - r20 * A10) + (r11 * A21 - r21 * A11) + (r12 * A22 - r22 * A12);
      const double oy = (r20 * A00 - r00 * A20) + (r21 * A01 - r01 * A21) + (r22 * A02 - r02 * A22);
      const double oz = (r00 * A10 - r10 * A00) + (r01 * A11 - r11 * A01) + (r02 * A12 - r12 * A02);
      const double traceRA = (r00 * A00 + r10 * A10 + r20 * A20) + (r01 * A01 + r11 * A11 + r21 * A21) +
                             (r02 * A02 + r12 * A12 + r22 * A22);
      const double inv = 1.0 / (std::fabs(traceRA) + 1e-9);
      wx[l] = ox * inv;
      wy[l] = oy * inv;
      wz[l] = oz * inv;
      theta2[l] = wx[l] * wx[l] + wy[l] * wy[l] + wz[l] * wz[l];
    }
    // Converged: a step below 1e-15 rad changes nothing in double precision; the lane stops.
    bool any = false, large = false;
    for (int l = 0; l < L; ++l) {
      active[l] = active[l] && !(theta2[l] < 1e-30);
      any = any || active[l];
      large = large || (active[l] && !(theta2[l] < 1.0 / 256.0));
    }
    if (!any) return;
    // exp(ω) = (cos(θ/2), sin(θ/2)·ω/θ), θ = |ω|: cos(θ/2) and sin(θ/2)/θ from θ² by the Taylor series
    // in h = θ/2 below θ = 1/16 (first omitted terms below 3e-18 relative, i.e. under an ulp), with no
    // sqrt or division; libm above (rare once warm-started).
    double c[L], s[L];
    for (int l = 0; l < L; ++l) {
      const double h2 = 0.25 * theta2[l];
      constexpr double k2 = 1.0 / 2, k12 = 1.0 / 12, k30 = 1.0 / 30, k56 = 1.0 / 56;
      constexpr double k6 = 1.0 / 6, k20 = 1.0 / 20, k42 = 1.0 / 42, k72 = 1.0 / 72;
      c[l] = 1.0 - h2 * k2 * (1.0 - h2 * k12 * (1.0 - h2 * k30 * (1.0 - h2 * k56)));
      s[l] = 0.5 * (1.0 - h2 * k6 * (1.0 - h2 * k20 * (1.0 - h2 * k42 * (1.0 - h2 * k72))));
    }
    if (large) {
      for (int l = 0; l < L; ++l) {
        if (!active[l] || theta2[l] < 1.0 / 256.0) continue;
        const double theta = std::sqrt(theta2[l]);
        c[l] = std::cos(0.5 * theta);
        s[l] = std::sin(0.5 * theta) / theta;
      }
    }
    for (int l = 0; l < L; ++l) {
      const double w = q[0][l], x = q[1][l], y = q[2][l], z = q[3][l];
      // q ← exp(ω)·q (Hamilton product).
      const double ux = s[l] * wx[l], uy = s[l] * wy[l], uz = s[l] * wz[l];
      const double rw = c[l] * w - (ux * x + uy * y + uz * z);
      const double rx = c[l] * x + w * ux + (uy * z - uz * y);
      const double ry = c[l] * y + w * uy + (uz * x - ux * z);
      const double rz = c[l] * z + w * uz + (ux * y - uy * x);
      // |exp(ω)| = |q| = 1 to round-off, so |r|² = 1 + δ with δ ~ 1e-16: one Newton step for
      // 1/√(1 + δ), (3 − |r|²)/2, leaves |q| − 1 at O(δ²), without a sqrt or a division.
      const double n = 0.5 * (3.0 - (rw * rw + rx * rx + ry * ry + rz * rz));
      q[0][l] = active[l] ? rw * n : w;
      q[1][l] = active[l] ? rx * n : x;
      q[2][l] = active[l] ? ry * n : y;
      q[3][l] = active[l] ? rz * n : z;
    }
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
