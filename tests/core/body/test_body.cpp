// Body: the clustered shape-matching step obeys the laws it must (rigid recovery, rest, momentum,
// mass), stiffens with iterations and rings, snapshots continue bit-identically, threads don't matter.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include "body/body_internals.h"
#include "cleave/body.h"
#include "cleave/contact.h"
#include "cleave/mesh_generators.h"
#include "cleave/rotation.h"
#include "cleave/thread_pool.h"
#include "solver/rotation_batch.h"
#include "solver/shape_matching.h"
#include "struck_box.h"

using namespace cleave;

namespace {

std::shared_ptr<const BodyAsset> boxAsset(const Vec3& size, const Eigen::Vector3i& cells, int rings) {
  return cookBody(makeBox(size, cells).value(), CookSettings{.density = 1000, .rings = rings}).value();
}

Eigen::Isometry3d someTransform() {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  t.translation() = Vec3(3, -2, 5);
  return t;
}

// One goal pass as Body::step runs it: the clusters' goal frames from `rotation` and `centre`, then
// every particle moved toward the mean of its clusters' goals.
void moveByFrames(const Body& body, const BodyState& s, const std::vector<Mat3>& rotation,
                  const std::vector<Vec3>& centre, double stiffness, std::vector<Vec3>& p, bool sse2Only = false) {
  const auto& rest = body.asset().mesh.rest;
  std::vector<GoalFrame> frame(s.clusters->count());
  makeGoalFrames(0, s.clusters->count(), s.clusterRest, rest[0], rotation, centre, frame);
  std::optional<Sse2KernelsOnThisThread> sse2;
  if (sse2Only) sse2.emplace();
  moveTowardGoals(0, body.particleCount(), s.memberships, frame, rest, rest[0], stiffness, s.held, p);
}

// The 2 × 1 × 0.5 m box (8 × 4 × 2 cells), rotated and moved by someTransform, with every `every`-th
// cluster given the ductile rest shape Fᵖ = I + amount·(random matrix) (rest offsets Fᵖ q), as
// plasticity would.
Body ductileBox(int rings, int every, double amount) {
  Body body = Body::create(boxAsset(Vec3(2, 1, 0.5), Eigen::Vector3i(8, 4, 2), rings), {}, someTransform()).value();
  BodyState& s = BodyInternals::state(body);
  s.plastic.assign(s.clusters->count(), Mat3::Identity());
  for (int c = 0; c < s.clusters->count(); c += every) s.plastic[c] = Mat3::Identity() + amount * Mat3::Random();
  s.refreshClusterData(body.asset().mesh.rest, body.asset().mass);
  return body;
}

double maxSpeed(const Body& b) {
  double m = 0;
  for (const Vec3& v : b.velocities()) m = std::max(m, v.norm());
  return m;
}

}  // namespace

class RigidRecovery : public ::testing::TestWithParam<std::tuple<RotationSource, RotationMethod, int>> {};

TEST_P(RigidRecovery, GoalEqualsPositionForARigidlyMovedBody) {
  const auto [source, method, rings] = GetParam();
  auto asset = boxAsset(Vec3(2, 1, 0.5), Eigen::Vector3i(6, 3, 2), rings);
  BodySettings settings;
  settings.rotationSource = source;
  settings.rotationMethod = method;
  settings.quaternionIterations = 30;
  Body body = Body::create(asset, settings, someTransform()).value();
  BodyState& s = BodyInternals::state(body);
  s.scratch.p = s.x;
  for (auto& q : s.warmRotation) q = Quat::Identity();  // the quaternion path must find R from scratch
  // From identity the quaternion iteration converges linearly (rate set by the cluster's anisotropy).
  std::vector<GoalFrame> frame(s.clusters->count());
  matchClusters(0, s.clusters->count(), *s.clusters, s.clusterRest, body.asset().mesh.rest[0], s.scratch.p, source, method, 300,
                s.warmRotation, &s.rotation, s.centre, frame);
  std::vector<Vec3> p = s.scratch.p;  // moved as Body::step moves it, with matchClusters' own frames
  moveTowardGoals(0, body.particleCount(), s.memberships, frame, body.asset().mesh.rest, body.asset().mesh.rest[0], 1.0,
                  s.held, p);
  double worst = 0, scale = 0;
  for (int i = 0; i < body.particleCount(); ++i) {
    worst = std::max(worst, (p[i] - s.x[i]).norm());
    scale = std::max(scale, s.x[i].norm());
  }
  EXPECT_LT(worst, 1e-12 * scale);
}

INSTANTIATE_TEST_SUITE_P(
    AllSwitches, RigidRecovery,
    ::testing::Combine(::testing::Values(RotationSource::Apq, RotationSource::DeformationGradient),
                       ::testing::Values(RotationMethod::Svd, RotationMethod::WarmQuaternion, RotationMethod::WarmNewton),
                       ::testing::Values(1, 2)));

// matchClusters accumulates Apq in one pass, Σ w m p qᵀ, relying on Σ w m q = 0; check it against
// the textbook two passes (centre first, then Σ w m (p − c) qᵀ, Müller 2005 eq. 7) on a sheared,
// rotated body far from the origin (harsher than Body::step, which works relative to the body), with
// ductile rest offsets Fᵖ q on some clusters.
TEST(Body, OnePassClusterMatchingEqualsTheTwoPassDefinition) {
  Body body = ductileBox(2, 3, 0.1);
  BodyState& s = BodyInternals::state(body);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  Mat3 shear = Mat3::Identity();
  shear(0, 1) = 0.3;
  shear(2, 0) = -0.2;
  const Vec3 far(1e3, -2e3, 5e2);
  for (int i = 0; i < body.particleCount(); ++i)
    s.scratch.p[i] = far + someTransform().linear() * shear * s.x[i] + 1e-3 * Vec3(u(rng), u(rng), u(rng));
  std::vector<GoalFrame> frame(s.clusters->count());
  matchClusters(0, s.clusters->count(), *s.clusters, s.clusterRest, body.asset().mesh.rest[0], s.scratch.p, RotationSource::Apq,
                RotationMethod::Svd, 0, s.warmRotation, &s.rotation, s.centre, frame);
  const ClusterRest& r = s.clusterRest;
  double worstCentre = 0, worstRotation = 0;
  for (int c = 0; c < s.clusters->count(); ++c) {
    Vec3 sum = Vec3::Zero();
    for (int k = s.clusters->memberOffsets[c]; k < s.clusters->memberOffsets[c + 1]; ++k)
      sum += r.weightedOffset[k].weightedMass() * s.scratch.p[s.clusters->members[k]];
    const Vec3 centre = sum / r.mass[c];
    Mat3 apq = Mat3::Zero();
    for (int k = s.clusters->memberOffsets[c]; k < s.clusters->memberOffsets[c + 1]; ++k)
      apq += r.weightedOffset[k].weightedMass() * (s.scratch.p[s.clusters->members[k]] - centre) * r.weightedOffset[k].offset().transpose();
    worstCentre = std::max(worstCentre, (centre - s.centre[c]).norm());
    worstRotation = std::max(worstRotation, (rotationBySvd(apq) - s.rotation[c]).cwiseAbs().maxCoeff());
  }
  // Both are rounded sums at |p| ~ 2e3: the two-pass reference itself carries ~1e-13 m of rounding.
  EXPECT_LT(worstCentre, 1e-11);
  EXPECT_LT(worstRotation, 1e-9);
}

// The goal pass averages each cluster's goal map as an affine map of the rest position (GoalFrame);
// check it against the textbook mean over the particle's clusters of R_c q + c_c (Müller 2005 eq. 9
// with α = 1), with ductile rest offsets Fᵖ q on some clusters, random rotations, and the body far
// from the origin. A frame that dropped Fᵖ, the centre or a cluster would be off by ~0.1 m.
TEST(Body, GoalFramesGiveTheMeanOfTheClusterGoals) {
  Body body = ductileBox(1, 2, 0.2);
  BodyState& s = BodyInternals::state(body);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const int nc = s.clusters->count();
  std::vector<Mat3> rotation(nc);
  std::vector<Vec3> centre(nc);
  const Vec3 far(1e3, -2e3, 5e2);
  for (int c = 0; c < nc; ++c) {
    rotation[c] = Eigen::AngleAxisd(3 * u(rng), Vec3(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
    centre[c] = far + Vec3(u(rng), u(rng), u(rng));
  }
  s.held[5] = 1;
  std::vector<Vec3> p = s.scratch.p;
  moveByFrames(body, s, rotation, centre, 1.0, p);
  double worst = 0;
  for (int i = 0; i < body.particleCount(); ++i) {
    if (s.held[i]) {
      EXPECT_EQ(p[i], s.scratch.p[i]) << "a pinned particle moved";
      continue;
    }
    Vec3 sum = Vec3::Zero();
    const int e0 = s.memberships.offsets[i], e1 = s.memberships.offsets[i + 1];
    for (int e = e0; e < e1; ++e) {
      const int c = s.memberships.cluster[e];
      sum += rotation[c] * s.clusterRest.weightedOffset[s.memberships.membership[e]].offset() + centre[c];
    }
    worst = std::max(worst, (p[i] - sum / (e1 - e0)).norm());
  }
  // Both sides are rounded at |ḡ| ~ 2e3 m (an ulp is 2e-13 m).
  EXPECT_LT(worst, 1e-11);
}

// Stiffness α in one pass (Müller 2005 eq. 9 with α): after matchClusters, moveTowardGoals moves every
// free particle exactly α of the way from p to its goal ḡ, the mean over its clusters of R_c q + c_c,
// with R_c and c_c computed here from the definition (two-pass centre, Apq, its polar rotation by SVD).
// The body is sheared and noisy so that the goals are ~0.1 m from p; α = 1 lands on the goal.
TEST(Body, OneGoalPassMovesEachParticleAlphaOfTheWayToItsGoal) {
  for (const int rings : {1, 2}) {
    Body body = Body::create(boxAsset(Vec3(2, 1, 0.5), Eigen::Vector3i(8, 4, 2), rings), {}, someTransform()).value();
    BodyState& s = BodyInternals::state(body);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1, 1);
    Mat3 shear = Mat3::Identity();
    shear(0, 1) = 0.3;
    shear(2, 0) = -0.2;
    for (int i = 0; i < body.particleCount(); ++i) s.scratch.p[i] = shear * s.x[i] + 0.05 * Vec3(u(rng), u(rng), u(rng));
    s.held[3] = kHeldByPin;
    const Clusters& cl = *s.clusters;
    const ClusterRest& r = s.clusterRest;
    const auto& rest = body.asset().mesh.rest;
    std::vector<Mat3> rotation(cl.count());
    std::vector<Vec3> centre(cl.count());
    for (int c = 0; c < cl.count(); ++c) {
      Vec3 sum = Vec3::Zero();
      for (int k = cl.memberOffsets[c]; k < cl.memberOffsets[c + 1]; ++k)
        sum += r.weightedOffset[k].weightedMass() * s.scratch.p[cl.members[k]];
      centre[c] = sum / r.mass[c];
      Mat3 apq = Mat3::Zero();
      for (int k = cl.memberOffsets[c]; k < cl.memberOffsets[c + 1]; ++k)
        apq += r.weightedOffset[k].weightedMass() * (s.scratch.p[cl.members[k]] - centre[c]) * r.weightedOffset[k].offset().transpose();
      const Eigen::JacobiSVD<Mat3> svd(apq, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Mat3 d = Mat3::Identity();
      d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
      rotation[c] = svd.matrixU() * d * svd.matrixV().transpose();
    }
    std::vector<Vec3> goal(body.particleCount());
    double meanDistance = 0;
    for (int i = 0; i < body.particleCount(); ++i) {
      Vec3 sum = Vec3::Zero();
      const int e0 = s.memberships.offsets[i], e1 = s.memberships.offsets[i + 1];
      for (int e = e0; e < e1; ++e) {
        const int c = s.memberships.cluster[e];
        sum += rotation[c] * r.weightedOffset[s.memberships.membership[e]].offset() + centre[c];
      }
      goal[i] = sum / (e1 - e0);
      meanDistance += (goal[i] - s.scratch.p[i]).norm() / body.particleCount();
    }
    ASSERT_GT(meanDistance, 0.02) << "the goals must be well away from p for the test to mean anything";
    std::vector<GoalFrame> frame(cl.count());
    std::vector<Quat> warm = s.warmRotation;
    matchClusters(0, cl.count(), cl, r, rest[0], s.scratch.p, RotationSource::Apq, RotationMethod::Svd, 0, warm, nullptr,
                  s.centre, frame);
    for (const double alpha : {0.0, 0.1, 0.37, 0.8, 1.0}) {
      std::vector<Vec3> p = s.scratch.p;
      moveTowardGoals(0, body.particleCount(), s.memberships, frame, rest, rest[0], alpha, s.held, p);
      double worst = 0;
      for (int i = 0; i < body.particleCount(); ++i) {
        if (s.held[i]) {
          EXPECT_EQ(p[i], s.scratch.p[i]) << "a pinned particle moved";
          continue;
        }
        worst = std::max(worst, (p[i] - (s.scratch.p[i] + alpha * (goal[i] - s.scratch.p[i]))).norm());
      }
      EXPECT_LT(worst, 1e-11) << rings << " ring(s), alpha " << alpha;
    }
  }
}

// Where the CPU has AVX the solver's loops run x, y and z in one register; the SSE2 loops (used
// elsewhere) must give the same bits: centres, rotations, warm starts, goal frames and moved positions, for both
// rotation sources and methods, on a sheared, rotated, noisy body far from the origin.
TEST(Body, AvxAndSse2ShapeMatchingGiveTheSameBits) {
  if (rotationLaneWidth() < 4) GTEST_SKIP() << "this CPU or build has only the SSE2 loops";
  auto asset = boxAsset(Vec3(2, 1, 0.5), Eigen::Vector3i(8, 4, 2), 2);
  Body body = Body::create(asset, {}, someTransform()).value();
  BodyState& s = BodyInternals::state(body);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  const Vec3 far(1e3, -2e3, 5e2);
  for (int i = 0; i < body.particleCount(); ++i)
    s.scratch.p[i] = far + someTransform().linear() * (s.x[i] + 0.05 * Vec3(u(rng), u(rng), u(rng)));
  s.held[3] = 1;
  const int nc = s.clusters->count();
  for (RotationSource source : {RotationSource::Apq, RotationSource::DeformationGradient})
    for (RotationMethod method : {RotationMethod::Svd, RotationMethod::WarmQuaternion, RotationMethod::WarmNewton}) {
      std::vector<Quat> warmA = s.warmRotation, warmB = s.warmRotation;
      std::vector<Mat3> rotA(nc), rotB(nc);
      std::vector<Vec3> centreA(nc), centreB(nc);
      std::vector<GoalFrame> frameA(nc), frameB(nc), frameRef(nc);
      const Vec3& restRef = body.asset().mesh.rest[0];
      const Clusters& cl = *s.clusters;
      {
        const Sse2KernelsOnThisThread sse2;
        matchClusters(0, nc, cl, s.clusterRest, restRef, s.scratch.p, source, method, 3, warmA, &rotA, centreA, frameA);
      }
      matchClusters(0, nc, cl, s.clusterRest, restRef, s.scratch.p, source, method, 3, warmB, &rotB, centreB, frameB);
      makeGoalFrames(0, nc, s.clusterRest, restRef, rotA, centreA, frameRef);
      std::vector<Vec3> pA = s.scratch.p, pB = s.scratch.p;
      moveByFrames(body, s, rotA, centreA, 0.7, pA, true);
      moveByFrames(body, s, rotA, centreA, 0.7, pB, false);
      for (int c = 0; c < nc; ++c) {
        ASSERT_EQ(std::memcmp(centreA[c].data(), centreB[c].data(), sizeof(Vec3)), 0) << "centre " << c;
        ASSERT_EQ(std::memcmp(rotA[c].data(), rotB[c].data(), sizeof(Mat3)), 0) << "rotation " << c;
        ASSERT_EQ(std::memcmp(warmA[c].coeffs().data(), warmB[c].coeffs().data(), 4 * sizeof(double)), 0) << c;
        // The solver's frames (lane-wise for rigid clusters) are makeGoalFrames' of its outputs.
        ASSERT_EQ(std::memcmp(frameA[c].v, frameRef[c].v, sizeof(GoalFrame)), 0) << "frame " << c;
        ASSERT_EQ(std::memcmp(frameB[c].v, frameRef[c].v, sizeof(GoalFrame)), 0) << "frame " << c;
      }
      for (int i = 0; i < body.particleCount(); ++i)
        ASSERT_EQ(std::memcmp(pA[i].data(), pB[i].data(), sizeof(Vec3)), 0) << "particle " << i;
    }
}

// A table whose rest offsets take 16 MB or more is summed with the offsets prefetched ahead of the loop;
// the first clusters of such a table, taken as a table of their own (too small to prefetch), must give
// the same bits: centres, rotations, warm starts, goal frames and fracture detection's F.
TEST(Body, PrefetchingTheOffsetsOfALargeTableChangesNoBits) {
  auto asset = boxAsset(Vec3(1.32, 0.66, 0.66), Eigen::Vector3i(66, 33, 33), 2);  // 76k particles
  Body body = Body::create(asset, {}, someTransform()).value();
  BodyState& s = BodyInternals::state(body);
  const Clusters& full = *s.clusters;
  ASSERT_TRUE(prefetchesOffsets(full)) << full.members.size() << " memberships";
  // The first m clusters (their own member range) as a table of their own.
  const int m = 300, k1 = full.memberOffsets[m];
  Clusters part;
  part.memberOffsets.assign(full.memberOffsets.begin(), full.memberOffsets.begin() + m + 1);
  part.members.assign(full.members.begin(), full.members.begin() + k1);
  part.weights.assign(full.weights.begin(), full.weights.begin() + k1);
  part.seeds.assign(full.seeds.begin(), full.seeds.begin() + m);
  ClusterRest partRest;
  partRest.mass.assign(s.clusterRest.mass.begin(), s.clusterRest.mass.begin() + m);
  partRest.centre.assign(s.clusterRest.centre.begin(), s.clusterRest.centre.begin() + m);
  partRest.aqqInverse.assign(s.clusterRest.aqqInverse.begin(), s.clusterRest.aqqInverse.begin() + m);
  partRest.weightedOffset.assign(s.clusterRest.weightedOffset.begin(), s.clusterRest.weightedOffset.begin() + k1);
  ASSERT_FALSE(prefetchesOffsets(part));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < body.particleCount(); ++i) s.scratch.p[i] = s.x[i] + 0.002 * Vec3(u(rng), u(rng), u(rng));
  const int nc = full.count();
  const Vec3& restRef = body.asset().mesh.rest[0];
  for (RotationSource source : {RotationSource::Apq, RotationSource::DeformationGradient})
    for (RotationMethod method : {RotationMethod::Svd, RotationMethod::WarmQuaternion, RotationMethod::WarmNewton}) {
      std::vector<Quat> warmA = s.warmRotation, warmB(s.warmRotation.begin(), s.warmRotation.begin() + m);
      std::vector<Mat3> rotA(nc), rotB(m);
      std::vector<Vec3> centreA(nc), centreB(m);
      std::vector<GoalFrame> frameA(nc), frameB(m);
      matchClusters(0, nc, full, s.clusterRest, restRef, s.scratch.p, source, method, 3, warmA, &rotA, centreA, frameA);
      matchClusters(0, m, part, partRest, restRef, s.scratch.p, source, method, 3, warmB, &rotB, centreB, frameB);
      for (int c = 0; c < m; ++c) {
        ASSERT_EQ(std::memcmp(centreA[c].data(), centreB[c].data(), sizeof(Vec3)), 0) << "centre " << c;
        ASSERT_EQ(std::memcmp(rotA[c].data(), rotB[c].data(), sizeof(Mat3)), 0) << "rotation " << c;
        ASSERT_EQ(std::memcmp(warmA[c].coeffs().data(), warmB[c].coeffs().data(), 4 * sizeof(double)), 0) << c;
        ASSERT_EQ(std::memcmp(frameA[c].v, frameB[c].v, sizeof(GoalFrame)), 0) << "frame " << c;
      }
    }
  for (int c = 0; c < m; ++c) {
    Mat3 fa, fb;
    ASSERT_TRUE(clusterDeformationBySums(c, full, s.clusterRest, s.scratch.p, fa));
    ASSERT_TRUE(clusterDeformationBySums(c, part, partRest, s.scratch.p, fb));
    ASSERT_EQ(std::memcmp(fa.data(), fb.data(), sizeof(Mat3)), 0) << "F of cluster " << c;
  }
}

// Fracture detection's F by the solver's one-pass sums, at positions relative to a particle of the body,
// equals the two-pass F (Σ w m (x − c) qᵀ at world positions) to round-off, on a sheared, rotated, noisy
// body far from the origin; AVX and SSE2 loops give the same bits.
TEST(Body, DeformationBySumsMatchesTheTwoPassDeformation) {
  auto asset = boxAsset(Vec3(2, 1, 0.5), Eigen::Vector3i(8, 4, 2), 2);
  Body body = Body::create(asset, {}).value();
  const BodyState& s = BodyInternals::state(body);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const Vec3 far(1e3, -2e3, 5e2);
  Mat3 shear = Mat3::Identity();
  shear(0, 1) = 0.3;
  shear(2, 0) = -0.2;
  std::vector<Vec3> x(body.particleCount()), relative(x.size());
  for (size_t i = 0; i < x.size(); ++i)
    x[i] = far + someTransform().linear() * (shear * s.x[i] + 0.03 * Vec3(u(rng), u(rng), u(rng)));
  for (size_t i = 0; i < x.size(); ++i) relative[i] = x[i] - x[0];
  double worst = 0;
  for (int c = 0; c < s.clusters->count(); ++c) {
    const Mat3 reference = clusterDeformation(*s.clusters, s.clusterRest, x, c);
    Mat3 avx, sse2;
    ASSERT_TRUE(clusterDeformationBySums(c, *s.clusters, s.clusterRest, relative, avx));
    {
      const Sse2KernelsOnThisThread sse2Only;
      ASSERT_TRUE(clusterDeformationBySums(c, *s.clusters, s.clusterRest, relative, sse2));
    }
    ASSERT_EQ(std::memcmp(avx.data(), sse2.data(), sizeof(Mat3)), 0) << "cluster " << c;
    worst = std::max(worst, (avx - reference).cwiseAbs().maxCoeff());
    ASSERT_GT(reference.cwiseAbs().maxCoeff(), 0.5);
  }
  // Positions ~2e3 m carry an ulp of 2e-13 m over clusters ~0.5 m wide: F to ~1e-12.
  EXPECT_LT(worst, 1e-10);
  EXPECT_GT(worst, 0);  // the two forms round differently: the comparison is not of one computation with itself
}

// Fracture detection's batches (clusterDeformationsBySums) give each cluster's F bit for bit as the
// single-cluster call, on a box (1 and 2 rings), a sphere and the paper dumbbell, for any batch start and
// length, AVX and SSE2; a massless cluster is reported unused and its slot left as it was.
TEST(Body, DeformationBatchesAreTheSingleClusterDeformation) {
  const std::vector<std::pair<const char*, TetMesh>> meshes = {
      {"box", makeBox(Vec3(0.8, 0.6, 0.4), Eigen::Vector3i(8, 6, 4)).value()},
      {"sphere", makeSphere(0.3, 0.07).value()},
      {"dumbbell", makePaperDumbbell().value()}};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (const auto& [name, mesh] : meshes)
    for (int rings : {1, 2}) {
      auto asset = cookBody(mesh, CookSettings{.density = 700, .rings = rings}).value();
      Body body = Body::create(asset, {}, someTransform()).value();
      const BodyState& s = BodyInternals::state(body);
      ClusterRest rest = s.clusterRest;
      const int nc = s.clusters->count();
      ASSERT_GT(nc, 2 * kRotationBatch) << name;
      rest.mass[nc / 2] = 0;  // massless: unused
      Mat3 shear = Mat3::Identity();
      shear(0, 2) = 0.4 * u(rng);
      shear(1, 0) = 0.3 * u(rng);
      std::vector<Vec3> relative(s.x.size());
      for (size_t i = 0; i < s.x.size(); ++i) relative[i] = shear * (s.x[i] - s.x[0]) + 0.02 * Vec3(u(rng), u(rng), u(rng));
      for (bool sse2Only : {false, true}) {
        std::optional<Sse2KernelsOnThisThread> sse2;
        if (sse2Only) sse2.emplace();
        for (int c0 = 0; c0 < nc; c0 += kRotationBatch - 3) {  // starts off the batch grid, a short tail
          const int n = std::min(kRotationBatch, nc - c0);
          Mat3 f[kRotationBatch];
          bool used[kRotationBatch];
          for (Mat3& m : f) m.setConstant(7.0);
          clusterDeformationsBySums(c0, n, *s.clusters, rest, relative, f, used);
          for (int l = 0; l < n; ++l) {
            Mat3 single;
            const bool massive = clusterDeformationBySums(c0 + l, *s.clusters, rest, relative, single);
            ASSERT_EQ(used[l], massive) << name << " cluster " << c0 + l;
            if (!massive) {
              EXPECT_TRUE(f[l].isConstant(7.0)) << name;
              continue;
            }
            ASSERT_EQ(std::memcmp(f[l].data(), single.data(), sizeof(Mat3)), 0)
                << name << " rings " << rings << " cluster " << c0 + l << (sse2Only ? " (SSE2)" : "");
            // A deformation, not a zeroed slot: the 2 cm noise on clusters of a few cm moves |F| off |shear|
            // (to 0.49 |shear| at worst on the mirror-symmetric dumbbell), so only far from 0 is asserted.
            ASSERT_GT(f[l].norm(), 0.25 * shear.norm()) << name << " rings " << rings << " cluster " << c0 + l;
          }
        }
      }
    }
}

// The SVD stays the reference: the warm-started quaternion path must reproduce a simulation with SVD
// rotations, to round-off when given enough iterations, and within a few per cent of the motion with 3 per
// pass; the default warm Newton to round-off.
TEST(Body, WarmQuaternionStepsMatchTheSvdReference) {
  auto asset = boxAsset(Vec3(2, 0.5, 0.5), Eigen::Vector3i(12, 3, 3), 1);
  auto run = [&](RotationMethod method, int quaternionIterations) {
    BodySettings settings;
    settings.iterations = 10;
    settings.rotationMethod = method;
    settings.quaternionIterations = quaternionIterations;
    Body body = Body::create(asset, settings, someTransform()).value();
    for (int i = 0; i < body.particleCount(); ++i)
      if (asset->mesh.rest[i].x() < -0.99) body.pin(i);
    for (int k = 0; k < 60; ++k) body.step(1.0 / 60);
    return std::vector<Vec3>(body.positions().begin(), body.positions().end());
  };
  const std::vector<Vec3> svd = run(RotationMethod::Svd, 3);
  const std::vector<Vec3> exact = run(RotationMethod::WarmQuaternion, 60);
  const std::vector<Vec3> fast = run(RotationMethod::WarmQuaternion, 3);
  const std::vector<Vec3> newton = run(RotationMethod::WarmNewton, 3);  // the default: exact at its cost
  const std::vector<Vec3> start = [&] {
    std::vector<Vec3> x;
    for (const Vec3& r : asset->mesh.rest) x.push_back(someTransform() * r);
    return x;
  }();
  double dExact = 0, dFast = 0, dNewton = 0, moved = 0;
  for (size_t i = 0; i < svd.size(); ++i) {
    dExact = std::max(dExact, (exact[i] - svd[i]).norm());
    dNewton = std::max(dNewton, (newton[i] - svd[i]).norm());
    dFast = std::max(dFast, (fast[i] - svd[i]).norm());
    moved = std::max(moved, (svd[i] - start[i]).norm());
  }
  std::printf("[ svd ref  ] max |x - x_svd| after 60 steps: 60 quaternion it %.2e m, 3 it %.2e m, warm Newton %.2e m "
              "(sag %.3f m)\n", dExact, dFast, dNewton, moved);
  EXPECT_GT(moved, 0.05);  // it really sagged
  EXPECT_LT(dExact, 1e-9);
  EXPECT_LT(dNewton, 1e-10);
  EXPECT_LT(dFast, 0.05 * moved);  // measured 2.6 %: the lag of 3 iterations per pass (rotation.h)
}

TEST(Body, RestStaysAtRest) {
  auto asset = boxAsset(Vec3(1, 1, 1), Eigen::Vector3i(4, 4, 4), 1);
  for (RotationMethod method : {RotationMethod::Svd, RotationMethod::WarmQuaternion, RotationMethod::WarmNewton}) {
    BodySettings settings;
    settings.gravity.setZero();
    settings.rotationMethod = method;
    Body body = Body::create(asset, settings, someTransform()).value();
    const std::vector<Vec3> x0(body.positions().begin(), body.positions().end());
    for (int k = 0; k < 1000; ++k) body.step(1.0 / 60);
    EXPECT_LT(maxSpeed(body), 1e-9);
    double drift = 0;
    for (int i = 0; i < body.particleCount(); ++i) drift = std::max(drift, (body.positions()[i] - x0[i]).norm());
    EXPECT_LT(drift, 1e-9 * someTransform().translation().norm());  // round-off only
  }
}

TEST(Body, FreeFlightConservesLinearAndAngularMomentum) {
  auto asset = boxAsset(Vec3(2, 1, 1), Eigen::Vector3i(6, 3, 3), 1);
  BodySettings settings;
  settings.gravity.setZero();
  settings.iterations = 10;
  Body body = Body::create(asset, settings).value();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < body.particleCount(); ++i) body.setVelocity(i, Vec3(2, 0.5, -1) + 0.3 * Vec3(u(rng), u(rng), u(rng)));
  const Vec3 p0 = body.linearMomentum();
  const Vec3 c0 = body.centreOfMass();
  const Vec3 l0 = body.angularMomentum(c0);
  double worstL = 0;
  for (int k = 0; k < 1000; ++k) {
    body.step(1.0 / 60);
    worstL = std::max(worstL, (body.angularMomentum(body.centreOfMass()) - l0).norm());
  }
  EXPECT_LT((body.linearMomentum() - p0).norm(), 1e-10 * p0.norm());
  // The step gives each free particle group back the angular momentum its passes took (group_motion.h).
  EXPECT_LE(worstL, 1e-9 * l0.norm());
  std::printf("[ momentum ] |ΔP|/|P| = %.2e, max |ΔL|/|L0| = %.2e\n", (body.linearMomentum() - p0).norm() / p0.norm(),
              worstL / l0.norm());
  // The centre of mass moves in a straight line at constant speed.
  const Vec3 expected = c0 + p0 / body.totalMass() * (1000.0 / 60);
  EXPECT_LT((body.centreOfMass() - expected).norm(), 1e-9 * expected.norm());
  EXPECT_DOUBLE_EQ(body.totalMass(), asset->totalMass);
}

TEST(Body, MassIsExactlyDensityTimesVolume) {
  auto asset = boxAsset(Vec3(2, 1, 0.5), Eigen::Vector3i(4, 2, 2), 1);
  double sum = 0;
  for (double m : asset->mass) {
    EXPECT_GT(m, 0);
    sum += m;
  }
  EXPECT_NEAR(sum, 1000.0 * 2 * 1 * 0.5, 1e-12 * 1000);
  EXPECT_EQ(sum, asset->totalMass);
}

namespace {

// Tip sag of a cantilever: box along x, pinned at x = −L/2, gravity −y; returns the steady sag (m)
// and the sag change over the last 100 steps.
std::pair<double, double> cantileverSag(int iterations, int rings, double stiffness = 1.0) {
  auto asset = boxAsset(Vec3(4, 1, 1), Eigen::Vector3i(12, 3, 3), rings);
  BodySettings settings;
  settings.iterations = iterations;
  settings.stiffness = stiffness;
  settings.linearDamping = 2;
  Body body = Body::create(asset, settings).value();
  std::vector<int> tip;
  for (int i = 0; i < body.particleCount(); ++i) {
    if (asset->mesh.rest[i].x() < -2 + 1e-9) body.pin(i);
    if (asset->mesh.rest[i].x() > 2 - 1e-9) tip.push_back(i);
  }
  auto sag = [&] {
    double s = 0;
    for (int i : tip) s += asset->mesh.rest[i].y() - body.positions()[i].y();
    return s / static_cast<double>(tip.size());
  };
  double before = 0;
  for (int k = 0; k < 600; ++k) {
    body.step(1.0 / 60);
    if (k == 499) before = sag();
  }
  return {sag(), std::abs(sag() - before)};
}

}  // namespace

TEST(Body, CantileverSagsLessWithMoreIterationsAndBiggerClustersAndSettles) {
  const auto [i1, d1] = cantileverSag(1, 1);
  const auto [i5, d5] = cantileverSag(5, 1);
  const auto [i30, d30] = cantileverSag(30, 1);
  const auto [r2, dr2] = cantileverSag(5, 2);
  std::printf("[ sag      ] 1-ring: it1 %.4f  it5 %.4f  it30 %.4f m; 2-ring it5 %.4f m\n", i1, i5, i30, r2);
  EXPECT_GT(i1, i5);
  EXPECT_GT(i5, i30);
  EXPECT_GT(i5, r2);
  EXPECT_GT(i30, 0);
  for (double d : {d5, d30, dr2}) EXPECT_LT(d, 1e-3);  // steady: moved < 1 mm in the last 100 steps
}

// Body::step is, with fracture off: the prediction, exactly `iterations` cluster passes each followed by
// a goal pass, then the velocity update. Replayed here with the kernels on a copy of the state (a
// sheared, moving body, stiffness 0.6, so every pass moves it); a step that ran one pass fewer or more,
// or skipped the prediction or the update, is ~1e-3 m off.
TEST(Body, StepRunsTheConfiguredNumberOfPasses) {
  for (const int iterations : {1, 2, 5}) {
    BodySettings settings;
    settings.iterations = iterations;
    settings.stiffness = 0.6;
    settings.linearDamping = 0.5;
    Body body = Body::create(boxAsset(Vec3(2, 1, 0.5), Eigen::Vector3i(8, 4, 2), 1), settings, someTransform()).value();
    BodyState& s = BodyInternals::state(body);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1, 1);
    Mat3 shear = Mat3::Identity();
    shear(0, 1) = 0.2;
    for (int i = 0; i < body.particleCount(); ++i) {
      s.x[i] = shear * s.x[i] + 0.01 * Vec3(u(rng), u(rng), u(rng));
      s.v[i] = Vec3(u(rng), u(rng), u(rng));
    }
    body.pin(0);
    const BodyState before = s;
    const double dt = 1.0 / 60;
    body.step(dt);

    BodyState r = before;
    const auto& rest = body.asset().mesh.rest;
    const Vec3 origin = r.x[r.referenceParticle], restRef = rest[r.referenceParticle];
    const int n = body.particleCount(), nc = r.clusters->count();
    std::vector<Vec3> p(n);  // the step's positions in flight (a copy of the state leaves its scratch out)
    predictPositions(0, n, dt, settings.gravity, origin, body.asset().mass, r.x, r.v, r.force, r.held, r.pinVelocity, p);
    std::vector<GoalFrame> frame(nc);
    for (int it = 0; it < iterations; ++it) {
      matchClusters(0, nc, *r.clusters, r.clusterRest, restRef, p, settings.rotationSource, settings.rotationMethod,
                    settings.quaternionIterations, r.warmRotation, &r.rotation, r.centre, frame);
      moveTowardGoals(0, n, r.memberships, frame, rest, restRef, settings.stiffness, r.held, p);
    }
    updateVelocities(0, n, dt, settings.linearDamping, settings.maxSpeed, origin, r.x, p, r.x, r.v);
    double worstX = 0, worstV = 0, moved = 0;
    for (int i = 0; i < n; ++i) {
      worstX = std::max(worstX, (body.positions()[i] - r.x[i]).norm());
      worstV = std::max(worstV, (body.velocities()[i] - r.v[i]).norm());
      moved = std::max(moved, (r.x[i] - before.x[i]).norm());
    }
    EXPECT_GT(moved, 1e-3);
    EXPECT_LT(worstX, 1e-12) << iterations << " iterations";
    EXPECT_LT(worstV, 1e-10) << iterations << " iterations";
    EXPECT_EQ(body.stepCount(), 1);
  }
}

// Stiffness α in the body's step: a softer bar sags more. The steady sag at 5 iterations, 1 ring, for
// α = 0.1, 0.4, 1 must strictly decrease (a step that ignored α, or used 1 − α, would not).
TEST(Body, CantileverSagsLessWithHigherStiffness) {
  const auto [a01, d01] = cantileverSag(5, 1, 0.1);
  const auto [a04, d04] = cantileverSag(5, 1, 0.4);
  const auto [a10, d10] = cantileverSag(5, 1, 1.0);
  std::printf("[ sag      ] 1-ring it5: alpha 0.1 %.4f  0.4 %.4f  1 %.4f m\n", a01, a04, a10);
  EXPECT_GT(a01, a04 * 1.05);
  EXPECT_GT(a04, a10 * 1.05);
  EXPECT_GT(a10, 0);
  for (double d : {d01, d04, d10}) EXPECT_LT(d, 1e-3);
}

TEST(Body, SnapshotRestoreContinuesBitIdentically) {
  auto asset = boxAsset(Vec3(2, 1, 1), Eigen::Vector3i(6, 3, 3), 2);
  BodySettings settings;
  settings.rotationMethod = RotationMethod::WarmQuaternion;
  Body body = Body::create(asset, settings, someTransform()).value();
  body.pin(0, Vec3(0.1, 0, 0));
  for (int k = 0; k < 50; ++k) body.step(1.0 / 60);
  const std::vector<std::uint8_t> snap = body.saveState();
  for (int k = 0; k < 50; ++k) body.step(1.0 / 60);
  const std::uint64_t expected = body.stateHash();

  Body other = Body::create(asset, settings).value();
  ASSERT_TRUE(other.restoreState(snap).ok());
  for (int k = 0; k < 50; ++k) other.step(1.0 / 60);
  EXPECT_EQ(other.stateHash(), expected);
  for (int i = 0; i < body.particleCount(); ++i) ASSERT_EQ(other.positions()[i], body.positions()[i]);
}

// A body's per-step arrays (positions in flight, velocities before the momenta's pass, goal frames,
// contact tables) stay out of its copies, and a copy steps on, on 2 threads, as the original does, with
// contacts on the floor each step (so the contact scratch is filled and then rebuilt by the copy).
TEST(Body, ACopyLeavesTheStepScratchOutAndStepsAsTheOriginal) {
  auto asset = boxAsset(Vec3(2, 1, 1), Eigen::Vector3i(8, 4, 4), 1);
  Body body = Body::create(asset, {}).value();  // the box's bottom at y = −0.5, resting on the floor there
  ThreadPoolTaskSystem pool(2);
  auto floorContacts = [](const Body& b) {
    std::vector<ParticleContact> contacts;
    for (int i = 0; i < b.particleCount(); ++i)
      if (b.positions()[i].y() < -0.45) contacts.push_back(ParticleContact{.particle = i, .point = Vec3(b.positions()[i].x(), -0.5, b.positions()[i].z())});
    return contacts;
  };
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(body.step(1.0 / 60, floorContacts(body), pool).ok());
  const StepScratch& used = BodyInternals::state(body).scratch;
  ASSERT_EQ(used.vNext.size(), static_cast<size_t>(body.particleCount()));
  ASSERT_FALSE(used.contactShift.empty());

  Body copy = body;
  const StepScratch& dropped = BodyInternals::state(copy).scratch;
  EXPECT_TRUE(dropped.p.empty() && dropped.vNext.empty() && dropped.goalFrame.empty() && dropped.contactShift.empty() &&
              dropped.contactTable.index.empty() && dropped.groupMotion.held.empty());
  EXPECT_EQ(copy.stateHash(), body.stateHash());
  for (int k = 0; k < 20; ++k) {
    const std::vector<ParticleContact> contacts = floorContacts(body);
    ASSERT_TRUE(body.step(1.0 / 60, contacts, pool).ok());
    ASSERT_TRUE(copy.step(1.0 / 60, contacts, pool).ok());
    ASSERT_EQ(copy.stateHash(), body.stateHash()) << "step " << k;
  }
  for (int i = 0; i < body.particleCount(); ++i) {
    ASSERT_EQ(copy.positions()[i], body.positions()[i]);
    ASSERT_EQ(copy.velocities()[i], body.velocities()[i]);
  }
  for (size_t k = 0; k < body.contactImpulses().size(); ++k) ASSERT_EQ(copy.contactImpulses()[k], body.contactImpulses()[k]);
}

// A cracked body's fracture scratch (detection's arrays, the split buffers, the surface's vertex and
// triangle lists) stays out of its copies, and a copy steps on, on 2 threads, as the original does: the
// same state and the same surface bit for bit, in a step that cracks again and in one that does not.
TEST(Body, ACrackedCopyLeavesTheFractureScratchOutAndStepsAsTheOriginal) {
  Body body = test::struckBox();
  ThreadPoolTaskSystem pool(2);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(body.step(1.0 / 60, {}, pool).ok());
  const auto& used = BodyInternals::state(body).fracture;
  ASSERT_GT(used.cracks.size(), 0u) << "the struck box did not crack";
  bool cracked = false, quiet = false;
  for (int k = 0; k < 40 && !(cracked && quiet); ++k) {
    ASSERT_TRUE(used.surfaceScratch.built && !used.surfaceScratch.particleVertex.empty() && !used.detection.tested.empty());
    Body copy = body;
    const auto& dropped = BodyInternals::state(copy).fracture;
    ASSERT_TRUE(!dropped.surfaceScratch.built && dropped.surfaceScratch.particleVertex.empty() &&
                dropped.surfaceScratch.vertexTriangle.empty() && dropped.surfaceScratch.slotParticle.empty());
    ASSERT_TRUE(dropped.detection.relative.empty() && dropped.detection.tested.empty() && dropped.detection.probes.empty());
    ASSERT_TRUE(!dropped.split.owned && dropped.split.spare.count() == 0 && dropped.split.rotation.empty());
    const size_t cracksBefore = used.cracks.size();
    ASSERT_TRUE(body.step(1.0 / 60, {}, pool).ok());
    bool& seen = used.cracks.size() > cracksBefore ? cracked : quiet;
    if (seen) continue;  // this kind of step was compared already
    seen = true;
    ASSERT_TRUE(copy.step(1.0 / 60, {}, pool).ok());
    ASSERT_EQ(copy.stateHash(), body.stateHash()) << "step " << k;
    const BodySurface& a = body.surface();
    const BodySurface& b = copy.surface();
    ASSERT_EQ(a.triangles, b.triangles) << "step " << k;
    ASSERT_EQ(a.positions.size(), b.positions.size()) << "step " << k;
    for (size_t v = 0; v < a.positions.size(); ++v) {
      ASSERT_EQ(a.positions[v], b.positions[v]) << "step " << k << ", vertex " << v;
      ASSERT_EQ(a.normals[v], b.normals[v]) << "step " << k << ", vertex " << v;
    }
  }
  EXPECT_TRUE(cracked) << "no copy cracked again: the split buffers went untested";
  EXPECT_TRUE(quiet) << "every copy cracked again: the kept surface lists went untested";
}

TEST(Body, CorruptOrForeignSnapshotsAreRejectedWithoutDamage) {
  auto asset = boxAsset(Vec3(1, 1, 1), Eigen::Vector3i(2, 2, 2), 1);
  Body body = Body::create(asset, {}).value();
  body.step(1.0 / 60);
  const std::vector<std::uint8_t> snap = body.saveState();
  const std::uint64_t before = body.stateHash();

  auto other = boxAsset(Vec3(1, 1, 1), Eigen::Vector3i(3, 2, 2), 1);
  Body foreign = Body::create(other, {}).value();
  const auto r1 = foreign.restoreState(snap);
  EXPECT_FALSE(r1.ok());
  EXPECT_NE(r1.error().find("different asset"), std::string::npos) << r1.error();

  for (size_t cut : {size_t{0}, size_t{5}, size_t{20}, snap.size() / 2, snap.size() - 1}) {
    const auto r = body.restoreState(std::span(snap.data(), cut));
    EXPECT_FALSE(r.ok()) << cut;
  }
  std::vector<std::uint8_t> extra = snap;
  extra.push_back(0);
  EXPECT_FALSE(body.restoreState(extra).ok());
  // Random corruption: never a crash; either rejected or a valid finite state.
  std::mt19937 rng(3);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<std::uint8_t> bad = snap;
    for (int k = 0; k < 4; ++k) bad[rng() % bad.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
    Body b = Body::create(asset, {}).value();
    if (b.restoreState(bad).ok()) {
      b.step(1.0 / 60);
      for (const Vec3& x : b.positions()) ASSERT_TRUE(isFinite(x));
    }
  }
  EXPECT_EQ(body.stateHash(), before);
}

TEST(Body, SnapshotsKeepEveryHoldAndThePinVelocity) {
  auto asset = boxAsset(Vec3(1, 1, 1), Eigen::Vector3i(2, 2, 2), 1);
  Body body = Body::create(asset, {}).value();
  ASSERT_TRUE(body.pin(0, Vec3(0.3, 0, 0)).ok());
  ASSERT_TRUE(body.setHeld(0, Body::Hold::Asleep, true).ok());
  ASSERT_TRUE(body.setHeld(2, Body::Hold::Carried, true).ok());
  const std::vector<std::uint8_t> snap = body.saveState();
  Body restored = Body::create(asset, {}).value();
  ASSERT_TRUE(restored.restoreState(snap).ok());
  EXPECT_TRUE(restored.isPinned(0) && restored.isHeld(0) && restored.isHeld(2) && !restored.isPinned(2));
  EXPECT_FALSE(restored.isHeld(1));
  // Waking particle 0 in both: the pin's velocity came through the snapshot.
  ASSERT_TRUE(body.setHeld(0, Body::Hold::Asleep, false).ok());
  ASSERT_TRUE(restored.setHeld(0, Body::Hold::Asleep, false).ok());
  body.step(1.0 / 60);
  restored.step(1.0 / 60);
  EXPECT_EQ(restored.stateHash(), body.stateHash());
}

TEST(Body, ThreadCountDoesNotChangeTheResult) {
  auto asset = boxAsset(Vec3(2, 1, 1), Eigen::Vector3i(10, 5, 5), 1);
  std::uint64_t hashes[3];
  int idx = 0;
  for (int threads : {1, 2, 4}) {
    ThreadPoolTaskSystem pool(threads);
    Body body = Body::create(asset, {}, someTransform()).value();
    body.pin(0);
    for (int k = 0; k < 100; ++k) body.step(1.0 / 60, pool);
    hashes[idx++] = body.stateHash();
  }
  EXPECT_EQ(hashes[0], hashes[1]);
  EXPECT_EQ(hashes[0], hashes[2]);
}

TEST(Body, BadSettingsAndInputsAreRejected) {
  auto asset = boxAsset(Vec3(1, 1, 1), Eigen::Vector3i(2, 2, 2), 1);
  BodySettings bad;
  bad.iterations = 0;
  auto r = Body::create(asset, bad);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("iterations"), std::string::npos);
  bad = {};
  bad.stiffness = std::nan("");
  EXPECT_FALSE(Body::create(asset, bad).ok());
  bad = {};
  bad.gravity = Vec3(0, INFINITY, 0);
  EXPECT_FALSE(Body::create(asset, bad).ok());
  Eigen::Isometry3d scaled = Eigen::Isometry3d::Identity();
  scaled.linear() *= 2;
  EXPECT_FALSE(Body::create(asset, {}, scaled).ok());
  EXPECT_FALSE(cookBody(makeBox(Vec3(1, 1, 1), Eigen::Vector3i(1, 1, 1)).value(), CookSettings{.density = -1}).ok());

  Body body = Body::create(asset, {}).value();
  const std::uint64_t h = body.stateHash();
  const int n = body.particleCount();
  // Every setter refuses a bad index or value with a message naming it, and changes nothing.
  auto refused = [](const Result<void>& result, const char* names) {
    EXPECT_FALSE(result.ok()) << names << " was accepted";
    EXPECT_NE(result.error().find(names), std::string::npos) << "\"" << result.error() << "\" does not name " << names;
  };
  refused(body.setVelocity(0, Vec3(NAN, 0, 0)), "velocity");
  refused(body.setVelocity(n, Vec3::Zero()), "particle");
  refused(body.setPosition(0, Vec3(0, 2 * kMaxCoordinate, 0)), "position");
  refused(body.setPosition(-1, Vec3::Zero()), "particle");
  refused(body.addVelocity(0, Vec3(0, 0, INFINITY)), "velocity");
  refused(body.setAllVelocities(Vec3(2 * kMaxSpeed, 0, 0)), "velocity");
  refused(body.addForce(-1, Vec3(1, 0, 0)), "particle");
  refused(body.addForce(100000, Vec3(1, 0, 0)), "particle");
  refused(body.addForce(0, Vec3(NAN, 0, 0)), "force");
  refused(body.pin(n, Vec3::Zero()), "particle");
  refused(body.pin(0, Vec3(NAN, 0, 0)), "velocity");
  refused(body.unpin(-3), "particle");
  refused(body.setHeld(n, Body::Hold::Asleep, true), "particle");
  EXPECT_FALSE(body.isPinned(0));
  body.step(-1);
  body.step(NAN);
  EXPECT_EQ(body.stateHash(), h);
  EXPECT_TRUE(body.setVelocity(0, Vec3(1, 0, 0)).ok());
  EXPECT_NE(body.stateHash(), h);
}

// Pins, sleep and carrying hold a particle each on its own: releasing one reason keeps the others, and
// a held particle stays where it is unless it is held by a pin alone, which moves it at its velocity.
TEST(Body, HoldsAreIndependentAndOnlyAPinAloneMovesTheParticle) {
  auto asset = boxAsset(Vec3(1, 1, 1), Eigen::Vector3i(2, 2, 2), 1);
  Body body = Body::create(asset, {}).value();
  const Vec3 v(0.5, 0, 0);
  ASSERT_TRUE(body.pin(0, v).ok());
  ASSERT_TRUE(body.setHeld(0, Body::Hold::Asleep, true).ok());
  ASSERT_TRUE(body.setHeld(1, Body::Hold::Carried, true).ok());
  EXPECT_TRUE(body.isPinned(0) && body.isHeld(0) && body.isHeld(1) && !body.isPinned(1) && !body.isHeld(2));
  const Vec3 x0 = body.positions()[0], x1 = body.positions()[1], x2 = body.positions()[2];
  body.step(0.1);
  EXPECT_EQ(body.positions()[0], x0) << "asleep overrides the pin's velocity";
  EXPECT_EQ(body.positions()[1], x1) << "a carried particle stays put in the step";
  EXPECT_NE(body.positions()[2], x2) << "a free particle falls";
  ASSERT_TRUE(body.setHeld(0, Body::Hold::Asleep, false).ok());
  EXPECT_TRUE(body.isPinned(0)) << "waking keeps the pin";
  body.step(0.1);
  EXPECT_NEAR((body.positions()[0] - (x0 + 0.1 * v)).norm(), 0, 1e-12) << "pinned alone: moves at its velocity";
  ASSERT_TRUE(body.unpin(0).ok());
  ASSERT_TRUE(body.setHeld(1, Body::Hold::Carried, false).ok());
  EXPECT_FALSE(body.isHeld(0) || body.isHeld(1));
}
