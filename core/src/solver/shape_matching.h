// Shape-matching kernels: pure functions over index ranges [begin, end), called by Body::step.
#pragma once

#include <cstdint>
#include <vector>

#include "cleave/clusters.h"
#include "cleave/settings.h"
#include "clusters/cluster_rest.h"

namespace cleave {

// A particle's held bits: this one for a pin, Body::Hold's for the other reasons (0: free).
constexpr std::uint8_t kHeldByPin = 1;

// Explicit prediction relative to origin o: p = (x − o) + h·v', v' = v + h·(g + f/m) (held: v' = v_pin if
// pinned only, else 0).
// Müller 2005 §4. Writes p only (v' is not kept: updateVelocities derives v from p), so the state is
// untouched until the velocity update.
void predictPositions(int begin, int end, double h, const Vec3& gravity, const Vec3& origin,
                      const std::vector<double>& mass, const std::vector<Vec3>& x, const std::vector<Vec3>& v,
                      const std::vector<Vec3>& force, const std::vector<std::uint8_t>& held,
                      const std::vector<Vec3>& pinVelocity, std::vector<Vec3>& p);

// Cluster c's goal map x⁰ ↦ R_c q + c_c as an affine map of the rest position: with q = P (x⁰ − c⁰),
// R q + c = M (x⁰ − r⁰) + t, M = R·P, t = c − M (c⁰ − r⁰), for a fixed rest point r⁰ of the body.
// Stored as 12 doubles (M column-major, then t): three AVX registers, no spare lane. Averaging the
// maps of a particle's clusters then costs adds only (Müller 2005 eq. 9's mean of the goals, regrouped).
struct alignas(32) GoalFrame {
  double v[12];
};

// Per cluster: centre c = Σ w m p / Σ w m, Apq = Σ w m (p − c) qᵀ, R = rot(Apq) or rot(Apq·Aqq⁻¹).
// Müller 2005 eq. 7–8; F = Apq·Aqq⁻¹ as Jones et al. 2016. Writes centre, warm start and goal frame
// of c (the frame exactly as makeGoalFrames makes it from the rotation and centre, with r⁰ =
// restRef) and, if rotation is not null, its rotation (Body::step asks for it in the last iteration
// only: the frames carry what the goal pass needs).
void matchClusters(int begin, int end, const Clusters& clusters, const ClusterRest& rest, const Vec3& restRef,
                   const std::vector<Vec3>& p, RotationSource source, RotationMethod method,
                   int quaternionIterations, std::vector<Quat>& warm, std::vector<Mat3>* rotation,
                   std::vector<Vec3>& centre, std::vector<GoalFrame>& frame);

// Whether the cluster sums (matchClusters, clusterDeformationBySums) prefetch this table's rest offsets
// ahead of the loop: where the offsets take at least kPrefetchFromBytes (shape_matching.cpp), too much
// to stay in the caches. Changes no result; for the test that checks it.
bool prefetchesOffsets(const Clusters& clusters);

// frame[c] for clusters [begin, end) from rotation and centre.
void makeGoalFrames(int begin, int end, const ClusterRest& rest, const Vec3& restRef,
                    const std::vector<Mat3>& rotation, const std::vector<Vec3>& centre, std::vector<GoalFrame>& frame);

// Per particle: ḡ = (Σ_c M_c (x⁰ − r⁰) + t_c) / #clusters over its clusters (the mean of R_c q + c_c);
// p += α(ḡ − p). The frames are summed in a fixed order (alternate memberships into two partial sums,
// then their sum), so the result does not depend on how the range is split between threads.
void moveTowardGoals(int begin, int end, const ParticleMemberships& memberships, const std::vector<GoalFrame>& frame,
                     const std::vector<Vec3>& rest, const Vec3& restRef, double stiffness,
                     const std::vector<std::uint8_t>& held, std::vector<Vec3>& p);

// While one lives on the calling thread, the kernels above take their SSE2 loops even where the CPU has
// AVX (the AVX loops, used where it has, give the same bits; tests compare the two).
class Sse2KernelsOnThisThread {
 public:
  Sse2KernelsOnThisThread();
  ~Sse2KernelsOnThisThread();
  Sse2KernelsOnThisThread(const Sse2KernelsOnThisThread&) = delete;
  Sse2KernelsOnThisThread& operator=(const Sse2KernelsOnThisThread&) = delete;

 private:
  bool previous_;
};

// Deformation of cluster c at positions x: F = Apq·Aqq⁻¹ (Jones et al. 2016 §4), with the
// cluster's current rest offsets (plastic ones in ductile mode).
Mat3 clusterDeformation(const Clusters& clusters, const ClusterRest& rest, const std::vector<Vec3>& x, int c);

// The same F by matchClusters' one-pass sums (Σ w m p qᵀ, which equals Σ w m (p − c) qᵀ as Σ w m q = 0),
// vectorised like them: p relative to a point near the body (Body::step's reference particle), so the
// rounding of Σ w m q ≈ 0 scales with the body's size, not its distance from the origin. False (f not
// written) for a massless cluster.
bool clusterDeformationBySums(int c, const Clusters& clusters, const ClusterRest& rest, const std::vector<Vec3>& p,
                              Mat3& f);

// clusterDeformationBySums for the clusters [c0, c0 + n), n ≤ kRotationBatch, bit for bit, in one batch
// (matchClusters' lanes): F of cluster c0 + l into f[l] and used[l] = true, or used[l] = false (f[l] not
// written) for a massless cluster.
void clusterDeformationsBySums(int c0, int n, const Clusters& clusters, const ClusterRest& rest,
                               const std::vector<Vec3>& p, Mat3* f, bool* used);

// With p relative to origin o: vOut = (p − (x − o))/h · exp(−d·h), clamped to maxSpeed; xOut = p + o.
// xOut may be x or p, vOut v (each index is read before it is written).
void updateVelocities(int begin, int end, double h, double damping, double maxSpeed, const Vec3& origin,
                      const std::vector<Vec3>& x, const std::vector<Vec3>& p, std::vector<Vec3>& xOut,
                      std::vector<Vec3>& vOut);

}  // namespace cleave
