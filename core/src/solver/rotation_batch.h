// Warm-started quaternion rotation extraction (Müller et al. 2016, see cleave/rotation.h) for several
// matrices at once: the solver's hot kernel. Lanes are independent and every lane runs exactly the
// scalar steps of rotationByWarmQuaternion (same operations, same order, no fused multiply-add), so a
// matrix's result does not depend on which batch or lane it is computed in — batching changes speed,
// never results (rotationByWarmQuaternion itself is a batch of one).
#pragma once

#include "cleave/rotation.h"
#include "cleave/types.h"

// GCC on x86-64 builds AVX variants of the solver's hot loops next to the SSE2 ones, picked at run
// time where the CPU has AVX (rotationLaneWidth() ≥ 4), and an AVX-512 variant of the rotation lanes
// (rotationLaneWidth() == 8). No FMA anywhere: the same IEEE operations in the same order, so every
// width gives the same bits.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define CLEAVE_AVX_KERNELS 1
#endif

namespace cleave {

// Matrices per batch: independent dependency chains, packed into SIMD registers (two, four or eight
// lanes each, see rotationLaneWidth) that the CPU overlaps (16: two AVX-512 registers; with one, the
// kernel waits on its own division and square-root latencies).
constexpr int kRotationBatch = 16;

// One batch in structure-of-arrays form, as the kernel reads it: row e holds entry e of the
// kRotationBatch matrices (or quaternions), one per lane.
struct RotationLanes {
  alignas(64) double a[9][kRotationBatch];  // in: A, column-major entries; all zero in an unused lane
  alignas(64) double q[4][kRotationBatch];  // in: warm starts (w, x, y, z); out: the results
  alignas(64) double r[9][kRotationBatch];  // out: the rotation matrices of q, column-major entries

  void setStart(int l, const Quat& s) {
    q[0][l] = s.w();
    q[1][l] = s.x();
    q[2][l] = s.y();
    q[3][l] = s.z();
  }
  Quat result(int l) const { return Quat(q[0][l], q[1][l], q[2][l], q[3][l]); }
  Mat3 rotation(int l) const {
    Mat3 m;
    for (int e = 0; e < 9; ++e) m.data()[e] = r[e][l];
    return m;
  }
};

// For each lane: q ← the rotation of A after `iterations` steps from the warm start q, and r its
// rotation matrix (Eigen's toRotationMatrix formula, same operations). A zero or non-finite A keeps
// the (normalised) start. Every lane is computed for every batch; callers ignore the unused ones.
void solveRotationLanes(RotationLanes& lanes, int iterations);

// Most Newton iterations solveRotationLanesNewton takes before a lane falls back to the SVD (from a
// warm start it converges in two or three; from identity, Müller's steps first close to 0.5 rad).
constexpr int kNewtonMaxIterations = 40;

// For each lane: q ← rotationByWarmNewton(A, q) and r its rotation matrix (as solveRotationLanes).
void solveRotationLanesNewton(RotationLanes& lanes);
void solveRotationLanesNewton(int width, RotationLanes& lanes);  // the width chosen as below

// For k in [0, count): warm[k] ← rotationByWarmNewton(A[k], warm[k]) and R[k] its rotation matrix
// (R may be null).
void warmNewtonRotations(int count, const Mat3* A, Quat* warm, Mat3* R);

// Lanes per register the rotation kernel uses on this CPU: 8 (AVX-512F), 4 (AVX; both where the CPU
// has it and the build is GCC on x86-64) or 2 (SSE2). All give the same bits; the width only changes
// speed. The other AVX loops of the solver run where this is at least 4.
int rotationLaneWidth();

// solveRotationLanes with the register width chosen by the caller (2, or 4 or 8 up to
// rotationLaneWidth()): for tests comparing the widths.
void solveRotationLanes(int width, RotationLanes& lanes, int iterations);

// For k in [0, count): warm[k] ← the rotation of A[k] after `iterations` steps from warm[k], and
// R[k] its rotation matrix (R may be null). Same guarantees as rotationByWarmQuaternion.
void warmQuaternionRotations(int count, const Mat3* A, Quat* warm, Mat3* R, int iterations);

// For k in [0, count): R[k] = rotationBySvd(A[k]), bit for bit, with the FP environment held once for
// the batch (as principalStretches below).
void rotationsBySvd(int count, const Mat3* A, Mat3* R);

// For k in [0, count): R[k] = rotationByNewtonPolar(A[k]).
void rotationsByNewtonPolar(int count, const Mat3* A, Mat3* R);

// For k in [0, count): out[k] = principalStretch(F[k]), bit for bit, with the FP environment held once
// for the batch rather than once per matrix (feholdexcept + fesetenv cost a sizeable part of a 3×3
// SVD; fracture detection runs one per cluster per step).
void principalStretches(int count, const Mat3* F, StretchInfo* out);

}  // namespace cleave
