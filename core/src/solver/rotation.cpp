// Rotation extraction, principal stretch and thresholded pseudo-inverse (see rotation.h).
#include "cleave/rotation.h"

#include <algorithm>
#include <bit>
#include <cfenv>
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

// out[k] = f(in[k]) for k in [0, count) with the FP environment held once around the whole batch.
// Eigen's 2×2 Jacobi step can overflow internally on tiny off-diagonal remainders (harmlessly: the
// result is still right), which would trip a host's or the tests' FP traps; the SVDs run held.
template <class In, class Out, class F>
void forEachHeld(int count, const In* in, Out* out, F f) {
  if (count <= 0) return;  // fracture detection's blocks mostly have no cluster near its limit
  std::fenv_t env;
  feholdexcept(&env);
  for (int k = 0; k < count; ++k) out[k] = f(in[k]);
  std::fesetenv(&env);
}

// rotationBySvd with the FP environment held by the caller.
Mat3 rotationBySvdHeld(const Mat3& A) {
  if (!allEntriesFinite(A)) return Mat3::Identity();
  const double scale = maxAbsEntry(A);
  if (scale == 0.0) return Mat3::Identity();
  const Eigen::JacobiSVD<Mat3> svd(normalised(A, scale), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 U = svd.matrixU();
  const Mat3& V = svd.matrixV();
  // Reflection fix: the closest proper rotation flips the direction of least stretch (Eigen sorts
  // singular values decreasingly, so that is column 2).
  if ((U * V.transpose()).determinant() < 0.0) U.col(2) = -U.col(2);
  return U * V.transpose();
}

}  // namespace

Mat3 rotationBySvd(const Mat3& A) {
  Mat3 r;
  rotationsBySvd(1, &A, &r);
  return r;
}

void rotationsBySvd(int count, const Mat3* A, Mat3* R) { forEachHeld(count, A, R, rotationBySvdHeld); }

// Higham 1986: X_{k+1} = (X_k + X_k⁻ᵀ)/2 converges to the orthogonal polar factor of X_0; X⁻ᵀ = cof(X)/det X,
// cof(X) = [x1×x2, x2×x0, x0×x1] for columns x0, x1, x2.
Mat3 rotationByNewtonPolar(const Mat3& A) {
  if (!allEntriesFinite(A)) return rotationBySvd(A);
  const double scale = maxAbsEntry(A);
  if (scale == 0.0) return rotationBySvd(A);
  Mat3 x = normalised(A, scale);
  // det > 0 keeps every iterate's singular values positive (σ → (σ + 1/σ)/2), so its polar factor is
  // the proper rotation the SVD gives; the floor keeps 1/det and the iteration count small.
  if (!(x.col(0).dot(x.col(1).cross(x.col(2))) > 1e-6)) return rotationBySvd(A);
  for (int iteration = 0; iteration < 40; ++iteration) {
    Mat3 inverseTranspose;
    inverseTranspose.col(0) = x.col(1).cross(x.col(2));
    inverseTranspose.col(1) = x.col(2).cross(x.col(0));
    inverseTranspose.col(2) = x.col(0).cross(x.col(1));
    inverseTranspose /= x.col(0).dot(inverseTranspose.col(0));
    const Mat3 next = 0.5 * (x + inverseTranspose);
    const double stepSquared = (next - x).squaredNorm();
    x = next;
    // A step under 1e-10 leaves an error of ~its square (quadratic convergence): rounding level.
    if (stepSquared < 1e-20) return x;
  }
  return rotationBySvd(A);
}

void rotationsByNewtonPolar(int count, const Mat3* A, Mat3* R) {
  for (int k = 0; k < count; ++k) R[k] = rotationByNewtonPolar(A[k]);
}

namespace {

// |x| as its bit pattern: for non-negative doubles the integer order is the numeric order, and ±∞ and
// NaN have the patterns from kInfBits up, so an integer max over entries is max|a_ij| and tells at
// once whether all entries are finite — without a floating-point comparison (which would raise
// FE_INVALID on a NaN) and without a branch per entry.
constexpr std::uint64_t kInfBits = 0x7ff0000000000000ULL;
// Thresholds compared as bit patterns too (for non-negative doubles the order of the patterns is the
// order of the values): the lanes compare every lane at once, and a floating-point compare would
// raise FE_INVALID on a NaN lane.
constexpr std::uint64_t kStartFloorBits = std::bit_cast<std::uint64_t>(1e-150);
constexpr std::uint64_t kTinyScaleBits = std::bit_cast<std::uint64_t>(0x1p-1000);
constexpr std::uint64_t kUnitNormSlackBits = std::bit_cast<std::uint64_t>(1e-8);
inline std::uint64_t absBits(double x) { return std::bit_cast<std::uint64_t>(x) & 0x7fffffffffffffffULL; }
inline std::uint64_t maxAbsBits(const double* v, int n) {
  std::uint64_t m = 0;
  for (int i = 0; i < n; ++i) {
    const std::uint64_t b = absBits(v[i]);
    m = b > m ? b : m;
  }
  return m;
}

// Newton's step (rad) below which a lane stops: the error left is of its square, rounding level.
constexpr double kNewtonStop = 1e-7;

}  // namespace

// The lane kernels, compiled once per register width (rotation_lanes.inc): SSE2 (two lanes, every
// x86-64) and, with GCC on x86-64, AVX (four lanes, chosen at run time where the CPU has it; AVX
// only, no FMA, so every lane runs the same IEEE operations as the scalar code and both widths give
// the same bits).
namespace lanes2 {
#define CLEAVE_LANE_WIDTH 2
#include "rotation_lanes.inc"
#undef CLEAVE_LANE_WIDTH
}  // namespace lanes2

#ifdef CLEAVE_AVX_KERNELS
#pragma GCC push_options
#pragma GCC target("avx")
namespace lanes4 {
#define CLEAVE_LANE_WIDTH 4
#include "rotation_lanes.inc"
#undef CLEAVE_LANE_WIDTH
}  // namespace lanes4
#pragma GCC pop_options

// AVX-512 (eight lanes per register), where the CPU has it. AVX-512F has fused multiply-add, so
// contraction is switched off here: each lane keeps the separate IEEE multiply and add of the other
// widths (objdump of this object shows no vfmadd).
#pragma GCC push_options
#pragma GCC target("avx512f")
#pragma GCC optimize("fp-contract=off")
namespace lanes8 {
#define CLEAVE_LANE_WIDTH 8
#include "rotation_lanes.inc"
#undef CLEAVE_LANE_WIDTH
}  // namespace lanes8
#pragma GCC pop_options
#endif

int rotationLaneWidth() {
#ifdef CLEAVE_AVX_KERNELS
  static const int width = __builtin_cpu_supports("avx512f") ? 8 : __builtin_cpu_supports("avx") ? 4 : 2;
  return width;
#else
  return 2;
#endif
}

void solveRotationLanes(int width, RotationLanes& lanes, int iterations) {
#ifdef CLEAVE_AVX_KERNELS
  if (width == 8) {
    lanes8::solve(lanes, iterations);
    return;
  }
  if (width == 4) {
    lanes4::solve(lanes, iterations);
    return;
  }
#endif
  (void)width;
  lanes2::solve(lanes, iterations);
}

void solveRotationLanes(RotationLanes& lanes, int iterations) {
  static const int width = rotationLaneWidth();
  solveRotationLanes(width, lanes, iterations);
}

void solveRotationLanesNewton(int width, RotationLanes& lanes) {
#ifdef CLEAVE_AVX_KERNELS
  if (width == 8) {
    lanes8::solveNewton(lanes, kNewtonMaxIterations);
    return;
  }
  if (width == 4) {
    lanes4::solveNewton(lanes, kNewtonMaxIterations);
    return;
  }
#endif
  (void)width;
  lanes2::solveNewton(lanes, kNewtonMaxIterations);
}

void solveRotationLanesNewton(RotationLanes& lanes) {
  static const int width = rotationLaneWidth();
  solveRotationLanesNewton(width, lanes);
}

namespace {

// The batches of warmQuaternionRotations and warmNewtonRotations: A and the warm starts into the lanes,
// solve(lanes), the results back.
template <class Solve>
void laneBatches(int count, const Mat3* A, Quat* warm, Mat3* R, Solve solve) {
  constexpr int L = kRotationBatch;
  RotationLanes lanes;
  for (int k0 = 0; k0 < count; k0 += L) {
    const int n = std::min(L, count - k0);
    for (int l = 0; l < L; ++l) {
      const bool used = l < n;
      for (int e = 0; e < 9; ++e) lanes.a[e][l] = used ? A[k0 + l].data()[e] : 0.0;
      lanes.setStart(l, used ? warm[k0 + l] : Quat::Identity());
    }
    solve(lanes);
    for (int l = 0; l < n; ++l) {
      warm[k0 + l] = lanes.result(l);
      if (R) R[k0 + l] = lanes.rotation(l);
    }
  }
}

}  // namespace

void warmQuaternionRotations(int count, const Mat3* A, Quat* warm, Mat3* R, int iterations) {
  laneBatches(count, A, warm, R, [iterations](RotationLanes& lanes) { solveRotationLanes(lanes, iterations); });
}

void warmNewtonRotations(int count, const Mat3* A, Quat* warm, Mat3* R) {
  laneBatches(count, A, warm, R, [](RotationLanes& lanes) { solveRotationLanesNewton(lanes); });
}

Quat rotationByWarmNewton(const Mat3& A, const Quat& warmStart) {
  Quat q = warmStart;
  warmNewtonRotations(1, &A, &q, nullptr);
  return q;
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
  warmStart = method == RotationMethod::WarmNewton ? rotationByWarmNewton(A, warmStart)
                                                   : rotationByWarmQuaternion(A, warmStart, quaternionIterations);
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
  forEachHeld(count, F, out, stretchHeld);  // held as for rotationsBySvd (see rotationBySvdHeld)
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
