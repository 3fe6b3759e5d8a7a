// Rotation extraction (the rotation factor R of the polar decomposition A = R·S), principal stretch
// and a thresholded pseudo-inverse: the small dense kernels behind shape matching and fracture.
// All functions are pure, never produce NaN/inf (not even transiently: safe under FP traps) and
// always return a proper rotation (det = +1) where a rotation is returned.
#pragma once

#include "cleave/types.h"

namespace cleave {

enum class RotationMethod {
  Svd,             // exact reference: Jacobi SVD
  WarmQuaternion,  // Müller et al. 2016: a few cheap iterations from the previous step's rotation
  WarmNewton,      // default: Newton's method from the previous rotation, to rounding (rotationByWarmNewton)
};

// Closest proper rotation to A in the Frobenius norm: R = U·diag(1, 1, det(U Vᵀ))·Vᵀ from A = U Σ Vᵀ
// (the reflection fix flips the singular vector of the smallest singular value).
//  - A is first divided by its largest |entry|, so scales from 1e-300 to 1e300 neither over- nor
//    underflow and the result does not depend on the scale of A.
//  - rank 2 (planar deformation): the answer is unique and exact.
//  - rank 1 (collinear): some rotation mapping the dominant rest direction onto the dominant world
//    direction (not unique).
//  - det(A) < 0 (inverted element): the closest *proper* rotation, not the reflection.
//  - zero matrix, or any non-finite entry (NaN/inf): identity (no information to extract).
// Orthonormal to ~1e-15 and det = +1 to ~1e-15 on every input.
Mat3 rotationBySvd(const Mat3& A);

// The same rotation as rotationBySvd (to rounding: within ~1e-14 in the Frobenius norm), by Newton's
// iteration for the orthogonal polar factor, X ← (X + X⁻ᵀ)/2 from X = A / max|a_ij| (Higham 1986,
// "Computing the polar decomposition — with applications", SIAM J. Sci. Stat. Comput. 7(4)), X⁻ᵀ from
// the columns' cross products. Quadratic convergence: a few iterations for a sum of rotations a few
// tenths of a radian apart, much cheaper than the Jacobi SVD there. Where the iteration is not the
// answer or not quick, rotationBySvd's result, bit for bit: det(A / max|a_ij|) ≤ 1e-6 (inverted,
// reflected or nearly singular A), a zero or non-finite A, or no convergence within 40 iterations.
// Pure and deterministic; same guarantees as rotationBySvd (proper rotation, never NaN).
Mat3 rotationByNewtonPolar(const Mat3& A);

// Müller, Bender, Chentanez, Macklin 2016, "A Robust Method to Extract the Rotational Part of
// Deformations" (MIG '16): starting from warmStart, `iterations` times
//   ω = Σ_i r_i × a_i / (|Σ_i r_i · a_i| + 1e-9),  R ← exp(ω)·R      (r_i, a_i: columns of R, A)
// which ascends tr(Rᵀ A) (i.e. descends |A − R|_F). A is divided by its largest |entry| first, so
// the 1e-9 is relative and the result is scale invariant. Stops early when |ω| < 1e-15.
// Guarantees on every input (also inverted, degenerate, huge/tiny, non-finite): a unit quaternion,
// never NaN. A zero, non-finite or zero-norm warm start is replaced by identity; a zero or
// non-finite A returns the (normalised) warm start unchanged.
// Convergence is linear, not quadratic: near the answer, the error about the principal axis k of
// S (A = R·S) shrinks per iteration by ρ_k = σ_k / (σ1+σ2+σ3), i.e. 1/3 for isotropic S, up to
// ~2/3 for σ = (2, 0.5, 0.5), → 1 as S approaches rank 1 about a dominant axis. Hence
// (tests/core/solver/test_rotation.cpp: WarmStartAccuracy, SteadyRotationLag):
//  - warm-started from the previous answer, 1–3 iterations are accurate only relative to the
//    per-step change of the answer (rad): the error scales linearly with that change;
//  - a steady rotation by δ per step (rad) with k iterations per step lags by a constant δ·ρᵏ/(1 − ρᵏ);
//  - from identity, matching rotationBySvd to 1e-10 takes tens of iterations, more the more
//    anisotropic S is, so a cold start needs many more iterations than a warm one;
//  - det(A) < 0: converges to a proper rotation that is a local, not necessarily the global,
//    maximiser of tr(Rᵀ A); it may differ from rotationBySvd, but never fits worse than the warm
//    start. Rank-deficient A: a rotation with Rᵀ A symmetric (planar: the SVD answer, at rate
//    σ1/(σ1+σ2); collinear: the dominant direction is matched after ~1 iteration, the spin about
//    it is left as in the warm start).
Quat rotationByWarmQuaternion(const Mat3& A, const Quat& warmStart, int iterations);

// The rotation of rotationBySvd (to ~1e-13 in the Frobenius norm on well-separated singular values),
// found from warmStart by Newton's method for the maximum of tr(Rᵀ A) over rotations: the step of
// Müller et al. 2016 (above) with its Hessian approximation |tr(A Rᵀ)|·I replaced by the Hessian
//   ω = H⁻¹ Σ_i r_i × a_i,  H = tr(M)·I − (M + Mᵀ)/2,  M = A Rᵀ,  R ← exp(ω)·R
// (Newton's method on a Lie group: Absil, Mahony, Sepulchre 2008, "Optimization Algorithms on Matrix
// Manifolds", §6). Quadratic convergence: from the previous step's rotation two or three steps. Where
// H is not safely positive definite or its step exceeds 0.5 rad, Müller's step instead; it stops
// when a Newton step is below 1e-7 rad. A lane not converged after 40 steps (A near rank 1, or
// det(A) < 0 with σ2 ≈ σ3: the maximiser is not unique there) returns rotationBySvd's result.
// Same input handling as rotationByWarmQuaternion (zero or non-finite A: the warm start unchanged).
// A unit quaternion, never NaN.
Quat rotationByWarmNewton(const Mat3& A, const Quat& warmStart);

// Dispatcher used by the solver: returns the rotation of A by `method` and stores it in warmStart
// (also after the SVD path, so switching methods keeps a good warm start).
Mat3 extractRotation(const Mat3& A, RotationMethod method, Quat& warmStart, int quaternionIterations);

struct StretchInfo {
  Vec3 singularValues;   // σ1 ≥ σ2 ≥ σ3 ≥ 0
  Vec3 worldDirection;   // u1: unit left singular vector of σ1 (deformed/world space)
  Vec3 restDirection;    // v1: unit right singular vector of σ1 (rest space); F·v1 = σ1·u1
};

// Principal stretch of a deformation gradient F (for fracture: σ1 − 1 is the largest principal
// strain, v1 the rest-space normal of the crack plane). The sign of (u1, v1) is fixed so that the
// largest-|component| of v1 is positive (deterministic across platforms). Zero or non-finite F:
// σ = 0, u1 = v1 = unit x. Scale robust like rotationBySvd.
StretchInfo principalStretch(const Mat3& F);

// Moore–Penrose pseudo-inverse of a symmetric positive semidefinite S (e.g. the shape-matching
// moment matrix Aqq): S = V Λ Vᵀ, invert λ_i > relativeThreshold·λ_max, zero the others (negative
// round-off eigenvalues included). Zero or non-finite S → zero matrix. Eigenvalues below 1e-300
// absolute are treated as zero so that 1/λ cannot overflow.
Mat3 pseudoInverseSymmetric(const Mat3& S, double relativeThreshold);

}  // namespace cleave
