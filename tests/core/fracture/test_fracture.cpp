// Fracture in the body: thresholds, tension only, zero cost when off, mass and volume accounting,
// and the paper's dumbbell pull (Fig. 7) separating in its bar, repeatably.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "body/body_internals.h"
#include "crack_plane.h"
#include "dumbbell_pull_setup.h"
#include "pulled_bar.h"
#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "cleave/tasks.h"
#include "cleave/thread_pool.h"
#include "fracture/fracture_step.h"

using namespace cleave;

namespace {

bool sameBits(const Vec3& a, const Vec3& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0; }

std::shared_ptr<const BodyAsset> boxAsset(int rings) {
  return cookBody(makeBox(Vec3(1, 1, 1), Eigen::Vector3i(4, 4, 4)).value(), CookSettings{.rings = rings}).value();
}

// Places the body at its rest shape scaled by `scale` per axis and runs fracture detection alone.
int splitsUnderUniformDeformation(const Vec3& scale, double toughness) {
  auto asset = boxAsset(1);
  BodySettings settings;
  settings.fracture.enabled = true;
  settings.fracture.toughness = toughness;
  settings.fracture.deformationLimit = 10;
  Body body = Body::create(asset, settings).value();
  BodyState& s = BodyInternals::state(body);
  for (int i = 0; i < body.particleCount(); ++i) s.x[i] = asset->mesh.rest[i].cwiseProduct(scale);
  detectAndSplit(s, *asset, settings);
  return s.stats.clustersSplit;
}

// Places the body at its rest shape mapped by `map` and runs fracture detection alone, with compression
// counted (a high tensile toughness, so only a squash can break); returns the step's events.
std::vector<FractureEvent> eventsUnderSquash(const Mat3& map, double compressiveToughness, double toughness = 0.5) {
  auto asset = boxAsset(1);
  BodySettings settings;
  settings.fracture.enabled = true;
  settings.fracture.toughness = toughness;
  settings.fracture.compressiveToughness = compressiveToughness;
  settings.fracture.deformationLimit = 10;
  Body body = Body::create(asset, settings).value();
  BodyState& s = BodyInternals::state(body);
  for (int i = 0; i < body.particleCount(); ++i) s.x[i] = map * asset->mesh.rest[i];
  s.rotation.assign(s.rotation.size(), Mat3::Identity());
  detectAndSplit(s, *asset, settings);
  const auto e = body.fractureEvents();
  return {e.begin(), e.end()};
}

}  // namespace

// compressiveToughness k: a cluster squashed to 1 − σ₃ just above k breaks, just below does not, whatever
// the squash axis (a turned squash makes FᵀF full, so the skip bound is not exact there); the crack plane
// holds the squash axis (the event's normal is ⟂ it), and the event's strain is toughness/k × (1 − σ₃).
TEST(Fracture, CompressiveToughnessJustBelowTheSquashBreaksJustAboveDoesNot) {
  const Mat3 axisSquash = Vec3(1, 0.8, 1).asDiagonal();  // 1 − σ₃ = 0.2 along y
  const Mat3 turn = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  for (const Mat3& turnBy : {Mat3(Mat3::Identity()), turn}) {
    const Mat3 map = turnBy * axisSquash * turnBy.transpose();
    const Vec3 axis = turnBy * Vec3::UnitY();
    const std::vector<FractureEvent> breaks = eventsUnderSquash(map, 0.199);
    ASSERT_FALSE(breaks.empty());
    EXPECT_NEAR(breaks[0].normal.dot(axis), 0, 1e-9);
    EXPECT_NEAR(breaks[0].stretch, 0.5 / 0.199 * 0.2, 1e-9);
    EXPECT_TRUE(eventsUnderSquash(map, 0.201).empty());
    EXPECT_TRUE(eventsUnderSquash(map, 0).empty());  // 0: the paper's criterion, tension only
  }
  // A stretch still breaks by the tensile toughness when compression is counted.
  EXPECT_FALSE(eventsUnderSquash(Vec3(1.3, 1, 1).asDiagonal(), 0.5, 0.299).empty());
  EXPECT_TRUE(eventsUnderSquash(Vec3(1.3, 1, 1).asDiagonal(), 0.5, 0.301).empty());
}

TEST(Fracture, ToughnessJustBelowTheStretchBreaksJustAboveDoesNot) {
  // A uniform 30 % stretch along x gives every cluster σ₁ − 1 = 0.3 exactly.
  EXPECT_GT(splitsUnderUniformDeformation(Vec3(1.3, 1, 1), 0.299), 0);
  EXPECT_EQ(splitsUnderUniformDeformation(Vec3(1.3, 1, 1), 0.301), 0);
}

// A cluster holding a pinned particle is gripped: not tested, so it never breaks; every other cluster
// is tested as before. Under a uniform 30 % stretch (every cluster past the toughness) with one corner
// pinned, exactly the clusters without that corner are tested, and with every particle pinned none is
// and nothing splits. The body is moved far from the origin: detection is translation invariant.
TEST(Fracture, AClusterHoldingAPinnedParticleIsGrippedAndNotTested) {
  auto asset = boxAsset(1);
  BodySettings settings;
  settings.fracture.enabled = true;
  settings.fracture.toughness = 0.299;
  settings.fracture.deformationLimit = 10;
  const Vec3 far(1e4, -2e4, 3e4);
  auto detect = [&](const std::vector<int>& pins) {
    Body body = Body::create(asset, settings).value();
    for (int i : pins) body.pin(i);
    BodyState& s = BodyInternals::state(body);
    for (int i = 0; i < body.particleCount(); ++i) s.x[i] = far + asset->mesh.rest[i].cwiseProduct(Vec3(1.3, 1, 1));
    detectAndSplit(s, *asset, settings);
    return s.stats;
  };
  const StepStats free = detect({});
  const int nc = asset->clusters.count();
  ASSERT_EQ(free.clustersTested, nc);
  EXPECT_GT(free.clustersSplit, 0);
  int holding = 0;
  for (int c = 0; c < nc; ++c)
    for (int k = asset->clusters.memberOffsets[c]; k < asset->clusters.memberOffsets[c + 1]; ++k) holding += asset->clusters.members[k] == 0;
  ASSERT_GT(holding, 0);
  EXPECT_EQ(detect({0}).clustersTested, nc - holding);
  std::vector<int> all(static_cast<size_t>(asset->mesh.rest.size()));
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  const StepStats gripped = detect(all);
  EXPECT_EQ(gripped.clustersTested, 0);
  EXPECT_EQ(gripped.clustersSplit, 0);
}

// Detection keeps the gripped marks from step to step and marks afresh only when the held particles or
// the clusters changed. A copy of the body (which marks afresh) must test and split exactly as the body
// does after a split, after a pin moves to another particle and after a particle falls asleep. Fails if
// the marks are kept across a change of the held particles.
TEST(Fracture, GrippedMarksFollowTheHeldParticlesAndTheSplits) {
  auto asset = boxAsset(1);
  BodySettings settings;
  settings.fracture.enabled = true;
  settings.fracture.toughness = 0.299;
  settings.fracture.deformationLimit = 10;
  Body body = Body::create(asset, settings).value();
  BodyState& s = BodyInternals::state(body);
  // Stretched 30 % along x every cluster is past the toughness (a split); at rest none is, so the held
  // particles change between detections with the clusters unchanged.
  auto detectBothAndCompare = [&](const char* when, bool stretched) {
    Body fresh = body;
    BodyState& t = BodyInternals::state(fresh);
    for (BodyState* st : {&s, &t}) {
      for (int i = 0; i < body.particleCount(); ++i)
        st->x[i] = stretched ? Vec3(asset->mesh.rest[i].cwiseProduct(Vec3(1.3, 1, 1))) : asset->mesh.rest[i];
      st->stats = {};
      detectAndSplit(*st, *asset, settings);
    }
    EXPECT_EQ(s.stats.clustersTested, t.stats.clustersTested) << when;
    EXPECT_EQ(s.stats.clustersSplit, t.stats.clustersSplit) << when;
    EXPECT_EQ(s.clusters->members, t.clusters->members) << when;
    return s.stats;
  };
  // Half the box pinned: the crack splits gripped clusters too, whose children are gripped or not.
  std::vector<int> half;
  for (int i = 0; i < body.particleCount(); ++i)
    if (asset->mesh.rest[i].x() < 0) half.push_back(i);
  ASSERT_FALSE(half.empty());
  for (int i : half) ASSERT_TRUE(body.pin(i));
  EXPECT_GT(detectBothAndCompare("first detection", true).clustersSplit, 0);
  const StepStats pinned = detectBothAndCompare("after a split, the same pins", false);
  EXPECT_EQ(pinned.clustersSplit, 0);
  EXPECT_GT(detectBothAndCompare("a second split, the same pins", true).clustersSplit, 0);
  detectBothAndCompare("after the second split", false);
  for (int i : half) ASSERT_TRUE(body.unpin(i));
  ASSERT_TRUE(body.pin(body.particleCount() - 1));
  detectBothAndCompare("after the pin moved", false);
  ASSERT_TRUE(body.setHeld(body.particleCount() / 2, Body::Hold::Asleep, true));
  const StepStats asleep = detectBothAndCompare("after a particle fell asleep", false);
  EXPECT_GT(detectBothAndCompare("a split with the marks kept", true).clustersSplit, 0);
  ASSERT_TRUE(body.unpin(body.particleCount() - 1));
  ASSERT_TRUE(body.setHeld(body.particleCount() / 2, Body::Hold::Asleep, false));
  const StepStats none = detectBothAndCompare("with nothing held", false);
  EXPECT_GT(none.clustersTested, asleep.clustersTested);
}

// Past the deformation limit a cluster breaks whatever its history: after a first split (its children
// cooling), a uniform stretch past the limit makes every cooling or sub-floor cluster a candidate whose
// members span the stretch axis (one flat across it has no stretch to measure, and is none). Fails with
// the old skip of cooling clusters. (The pulls of test_separation.cpp break the sub-floor ones.)
TEST(Fracture, PastTheLimitCoolingAndSmallClustersAreCandidatesToo) {
  auto asset = boxAsset(1);
  BodySettings settings;
  settings.fracture.enabled = true;
  settings.fracture.toughness = 0.2;
  settings.fracture.deformationLimit = 0.6;
  settings.fracture.maxSplitsPerStep = 1000000;
  settings.fracture.maxCracksPerStep = 1000000;
  Body body = Body::create(asset, settings).value();
  BodyState& s = BodyInternals::state(body);
  auto stretch = [&](double sx) {
    for (int i = 0; i < body.particleCount(); ++i) s.x[i] = asset->mesh.rest[i].cwiseProduct(Vec3(sx, 1, 1));
    detectAndSplit(s, *asset, settings);
  };
  stretch(1.3);  // past toughness, not the limit: the most stretched cluster and its overlaps split
  ASSERT_GT(s.stats.clustersSplit, 0);
  const Clusters c = *s.clusters;  // a copy: the next split may overwrite the table in place
  const std::vector<std::uint8_t> cooling = s.fracture.cooling;
  int protectedSpanning = 0, small = 0, cooled = 0;
  std::vector<std::uint8_t> spansX(c.count(), 0);
  for (int k = 0; k < c.count(); ++k) {
    for (int m = c.memberOffsets[k]; m < c.memberOffsets[k + 1]; ++m)
      spansX[k] |= std::abs(asset->mesh.rest[c.members[m]].x() - asset->mesh.rest[c.members[c.memberOffsets[k]]].x()) > 1e-9;
    const int size = c.memberOffsets[k + 1] - c.memberOffsets[k];
    const bool isProtected = cooling[k] || (size >= 2 && size < settings.fracture.minClusterSize);
    small += size >= 2 && size < settings.fracture.minClusterSize && spansX[k];
    cooled += cooling[k] && spansX[k];
    protectedSpanning += isProtected && spansX[k];
  }
  ASSERT_GT(protectedSpanning, 0);
  std::printf("[ limit    ] %d cooling or small clusters span the stretch axis (%d cooling, %d small)\n", protectedSpanning, cooled, small);
  stretch(1.9);  // σ₁ − 1 = 0.9 > the limit for every cluster spanning x
  for (int k = 0; k < static_cast<int>(cooling.size()); ++k) {
    const int size = c.memberOffsets[k + 1] - c.memberOffsets[k];
    if ((cooling[k] || size < settings.fracture.minClusterSize) && size >= 2 && spansX[k]) {
      EXPECT_TRUE(s.fracture.detection.candidate[k]) << "cluster " << k << " (" << size << " members, cooling " << int(cooling[k]) << ")";
    }
  }
}

// With the squash counted, a cluster whose members lie on a plane or a line (as splits leave them) has no
// squash across its span: after a first split, the body put back at rest, or turned and moved rigidly, has no
// candidate. Fails when σ₃ is read across the unspanned direction (0 there, a full squash: a flat child past
// the deformation limit broke at rest, and each split made more, which shattered dropped bodies).
TEST(Fracture, FlatClustersAtRestOrMovedRigidlyAreNoSquash) {
  for (const int rings : {1, 2}) {
    SCOPED_TRACE(rings);
    auto asset = boxAsset(rings);
    BodySettings settings;
    settings.fracture.enabled = true;
    settings.fracture.toughness = 0.2;
    settings.fracture.compressiveToughness = 0.3;  // a full squash counts 0.2 / 0.3 > the limit
    settings.fracture.deformationLimit = 0.6;
    settings.fracture.maxSplitsPerStep = 1000000;
    settings.fracture.maxCracksPerStep = 1000000;
    Body body = Body::create(asset, settings).value();
    BodyState& s = BodyInternals::state(body);
    for (int i = 0; i < body.particleCount(); ++i) s.x[i] = asset->mesh.rest[i].cwiseProduct(Vec3(1.3, 1, 1));
    detectAndSplit(s, *asset, settings);
    ASSERT_GT(s.stats.clustersSplit, 0);
    const Clusters& c = *s.clusters;
    int flat = 0;
    for (int k = 0; k < c.count(); ++k) {
      const int b = c.memberOffsets[k], e = c.memberOffsets[k + 1];
      if (e - b < 2) continue;
      Vec3 mean = Vec3::Zero();
      for (int m = b; m < e; ++m) mean += asset->mesh.rest[c.members[m]];
      mean /= double(e - b);
      Mat3 cov = Mat3::Zero();
      for (int m = b; m < e; ++m) cov += (asset->mesh.rest[c.members[m]] - mean) * (asset->mesh.rest[c.members[m]] - mean).transpose();
      const Vec3 ev = Eigen::SelfAdjointEigenSolver<Mat3>(cov).eigenvalues();
      flat += ev[0] < 1e-6 * ev[2];
    }
    std::printf("[ flat     ] %d rings: %d of %d clusters flat or on a line after the split\n", rings, flat, c.count());
    ASSERT_GT(flat, 0);
    const Mat3 turn = Eigen::AngleAxisd(0.9, Vec3(1, -2, 0.5).normalized()).toRotationMatrix();
    for (const Mat3& r : {Mat3(Mat3::Identity()), turn}) {
      for (int i = 0; i < body.particleCount(); ++i) s.x[i] = r * asset->mesh.rest[i] + Vec3(3, -1, 2);
      s.fracture.events.clear();
      s.stats = StepStats{};
      detectAndSplit(s, *asset, settings);
      for (int k = 0; k < s.clusters->count(); ++k) EXPECT_FALSE(s.fracture.detection.candidate[k]) << "cluster " << k;
      EXPECT_EQ(s.stats.clustersSplit, 0);
      EXPECT_TRUE(body.fractureEvents().empty());
    }
  }
}

TEST(Fracture, ACompressedClusterNeverBreaks) {
  EXPECT_EQ(splitsUnderUniformDeformation(Vec3(0.5, 0.6, 0.7), 1e-3), 0);
  EXPECT_EQ(splitsUnderUniformDeformation(Vec3(0.9, 0.9, 0.9), 1e-6), 0);
}

TEST(Fracture, SwitchedOffItDoesNoWorkAtAll) {
  auto asset = boxAsset(1);
  BodySettings settings;
  Body off = Body::create(asset, settings).value();
  settings.fracture.enabled = true;
  settings.fracture.toughness = 100;  // on, but nothing can break
  settings.fracture.deformationLimit = 100;
  Body on = Body::create(asset, settings).value();
  for (int k = 0; k < 10; ++k) {
    off.step(1.0 / 60);
    on.step(1.0 / 60);
    EXPECT_EQ(off.lastStepStats().clustersTested, 0);
    EXPECT_EQ(off.lastStepStats().clustersMatched, on.lastStepStats().clustersMatched);
  }
  EXPECT_GT(on.lastStepStats().clustersTested, 0);
  EXPECT_TRUE(BodyInternals::state(off).fracture.geometry.pieces.empty());  // no fracture geometry was ever built
  for (int i = 0; i < off.particleCount(); ++i) ASSERT_EQ(off.positions()[i], on.positions()[i]);  // moves identically
}

// A snapshot carries the surface fragments' ids: a body restored mid-fracture goes on with the same
// surfaces and the same fragment ids as the body it was saved from.
TEST(Fracture, SnapshotRestoreKeepsSurfacesAndFragmentIds) {
  auto asset = test::pulledBarAsset();
  // Whether the ids differ from a numbering by lowest piece (what a restore without them would give).
  auto numberedByLowestPiece = [](const Body& b) {
    const std::vector<int>& ids = BodyInternals::state(b).fracture.geometry.pieceFragment;
    int next = 0;
    std::vector<int> seen(b.surfaceFragmentCount(), 0);
    for (int f : ids)
      if (!seen[f]) {
        if (f != next++) return false;
        seen[f] = 1;
      }
    return true;
  };
  // The middle held, the ends pulled out at different speeds: one side breaks before the other. Which
  // order of the breaks leaves ids unlike that numbering follows the crack paths, so both are tried.
  std::optional<Body> saved;
  int k = 0;
  for (const double leftSpeed : {-1.5, -0.5}) {
    Body body = Body::create(asset, test::pulledBarSettings()).value();
    for (int i = 0; i < body.particleCount(); ++i) {
      const double x = asset->mesh.rest[i].x();
      if (std::abs(x) < 0.01) body.pin(i);
      if (x > 0.99) body.pin(i, Vec3(leftSpeed < -1 ? 0.5 : 1.5, 0, 0));
      if (x < -0.99) body.pin(i, Vec3(leftSpeed, 0, 0));
    }
    for (k = 0; k < 200 && (body.surfaceFragmentCount() < 3 || numberedByLowestPiece(body)); ++k) body.step(1.0 / 60);
    if (body.surfaceFragmentCount() >= 3 && !numberedByLowestPiece(body)) {
      saved.emplace(std::move(body));
      break;
    }
  }
  ASSERT_TRUE(saved) << "neither order of breaks gave three fragments with ids unlike a numbering by lowest piece";
  Body& body = *saved;
  const std::vector<std::uint8_t> snap = body.saveState();
  Body restored = Body::create(asset, test::pulledBarSettings()).value();
  ASSERT_TRUE(restored.restoreState(snap).ok());
  // A version-1 snapshot (without fragment ids: the same bytes less the ids array and count, which come
  // just before the two empty plasticity arrays) still restores; its fragments are numbered afresh.
  std::vector<std::uint8_t> v1 = snap;
  const size_t idsBytes = 8 + 4 * BodyInternals::state(body).fracture.geometry.pieceFragment.size() + 4, tail = 8 + 8;
  v1.erase(v1.end() - static_cast<std::ptrdiff_t>(tail + idsBytes), v1.end() - static_cast<std::ptrdiff_t>(tail));
  const std::uint32_t one = 1;
  std::memcpy(v1.data() + 8, &one, sizeof one);
  Body old = Body::create(asset, test::pulledBarSettings()).value();
  const Result<void> oldRestored = old.restoreState(v1);
  ASSERT_TRUE(oldRestored.ok()) << oldRestored.error();
  EXPECT_EQ(old.stateHash(), restored.stateHash());
  EXPECT_EQ(old.surface().fragmentCount, body.surfaceFragmentCount());
  int maxFragments = 0;
  for (int j = 0; j < 30; ++j) {
    body.step(1.0 / 60);
    restored.step(1.0 / 60);
    const BodySurface& a = body.surface();
    const BodySurface& b = restored.surface();
    ASSERT_EQ(a.fragmentCount, b.fragmentCount) << "step " << j;
    ASSERT_EQ(a.triangles, b.triangles) << "step " << j;
    ASSERT_EQ(a.triangleFragment, b.triangleFragment) << "step " << j;
    // The surface's geometry continues bit-identically too, not only its connectivity and ids.
    ASSERT_EQ(a.positions.size(), b.positions.size()) << "step " << j;
    ASSERT_EQ(std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * sizeof(Vec3)), 0)
        << "surface positions differ at step " << j;
    ASSERT_EQ(std::memcmp(a.normals.data(), b.normals.data(), a.normals.size() * sizeof(Vec3)), 0)
        << "surface normals differ at step " << j;
    ASSERT_EQ(a.faceKind, b.faceKind) << "step " << j;
    ASSERT_EQ(a.vertexFragment, b.vertexFragment) << "step " << j;
    maxFragments = std::max(maxFragments, a.fragmentCount);
  }
  std::printf("[ snapshot ] saved at step %d with %d fragments; %d fragments within 30 more steps\n", k,
              body.surfaceFragmentCount(), maxFragments);
}

// Splitting carries the rest data of the clusters it keeps and computes only the children's; the
// result must be the from-scratch computation's, bit for bit, after every splitting step.
TEST(Fracture, CarriedClusterRestDataEqualTheFromScratchComputationBitForBit) {
  auto asset = test::pulledBarAsset();
  Body body = Body::create(asset, test::pulledBarSettings()).value();
  test::pullBarEnds(body, *asset);
  int splitSteps = 0;
  for (int k = 0; k < 60; ++k) {
    body.step(1.0 / 60);
    if (body.lastStepStats().clustersSplit == 0) continue;
    ++splitSteps;
    const BodyState& s = BodyInternals::state(body);
    const ClusterRest ref = computeClusterRest(*s.clusters, asset->mesh.rest, asset->mass);
    ASSERT_EQ(s.clusterRest.mass.size(), ref.mass.size());
    ASSERT_EQ(s.clusterRest.weightedOffset.size(), ref.weightedOffset.size());
    EXPECT_EQ(std::memcmp(s.clusterRest.mass.data(), ref.mass.data(), ref.mass.size() * sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(s.clusterRest.centre.data(), ref.centre.data(), ref.centre.size() * sizeof(Vec3)), 0);
    EXPECT_EQ(std::memcmp(s.clusterRest.aqqInverse.data(), ref.aqqInverse.data(), ref.aqqInverse.size() * sizeof(Mat3)), 0);
    EXPECT_EQ(std::memcmp(s.clusterRest.weightedOffset.data(), ref.weightedOffset.data(),
                          ref.weightedOffset.size() * sizeof(WeightedOffset)),
              0);
    const ParticleMemberships pm = transposeMemberships(*s.clusters, body.particleCount());
    EXPECT_EQ(s.memberships.offsets, pm.offsets);
    EXPECT_EQ(s.memberships.membership, pm.membership);
    EXPECT_EQ(s.memberships.cluster, pm.cluster);
  }
  EXPECT_GE(splitSteps, 2);  // the carry ran on tables it had itself carried before
}

// A crack vertex moves with its parent particle and the mean rotation of the parent's clusters (the
// sum of their rotations re-orthonormalised, paper eq. 2 averaged: by Newton's polar iteration, the
// SVD's rotation to rounding); every other surface vertex sits on its parent. updateSurface keeps the
// per-vertex parents' rotation slots from one topology change to the next: at every step of a pull
// that cracks, each vertex must be where the formula puts it from this step's state, bit for bit, and
// within rounding of where the SVD's rotation puts it.
TEST(Fracture, CrackVerticesMoveWithTheMeanRotationOfTheirParentsClusters) {
  auto asset = test::pulledBarAsset();
  for (RotationMethod method : {RotationMethod::WarmQuaternion, RotationMethod::Svd, RotationMethod::WarmNewton}) {
    BodySettings settings = test::pulledBarSettings();
    settings.rotationMethod = method;
    Body body = Body::create(asset, settings).value();
    test::pullBarEnds(body, *asset);
    int checked = 0, topologyChanges = 0;
    for (int k = 0; k < 60; ++k) {
      body.step(1.0 / 60);
      topologyChanges += body.lastStepStats().clustersSplit > 0;
      const BodySurface& surface = body.surface();
      const BodyState& s = BodyInternals::state(body);
      const FractureGeometry& g = s.fracture.geometry;
      ASSERT_EQ(surface.positions.size(), g.vertexParent.size());
      for (size_t v = 0; v < g.vertexParent.size(); ++v) {
        const int p = g.vertexParent[v];
        if (g.vertexOffset[v].squaredNorm() == 0) {
          ASSERT_TRUE(sameBits(surface.positions[v], s.x[p])) << "step " << k << " vertex " << v;
          continue;
        }
        Mat3 sum = Mat3::Zero();
        for (int e = s.memberships.offsets[p]; e < s.memberships.offsets[p + 1]; ++e) sum += s.rotation[s.memberships.cluster[e]];
        const Vec3 expected = s.x[p] + rotationByNewtonPolar(sum) * g.vertexOffset[v];
        ASSERT_TRUE(sameBits(surface.positions[v], expected)) << "step " << k << " vertex " << v;
        const Vec3 bySvd = s.x[p] + rotationBySvd(sum) * g.vertexOffset[v];
        ASSERT_LT((surface.positions[v] - bySvd).norm(), 1e-13 * (1 + s.x[p].norm())) << "step " << k << " vertex " << v;
        ++checked;
      }
      // Normals: area-weighted, each the normalised sum of its triangles' cross products added in
      // triangle order (as a serial scatter over the triangles adds them), bit for bit.
      std::vector<Vec3> normals(surface.positions.size(), Vec3::Zero());
      for (const Tri& tr : surface.triangles) {
        const Vec3 n = (surface.positions[tr[1]] - surface.positions[tr[0]]).cross(surface.positions[tr[2]] - surface.positions[tr[0]]);
        for (int c : tr) normals[c] += n;
      }
      for (size_t v = 0; v < normals.size(); ++v) {
        const double len = normals[v].norm();
        const Vec3 expected = len > 1e-300 ? Vec3(normals[v] / len) : Vec3(0, 1, 0);
        ASSERT_TRUE(sameBits(surface.normals[v], expected)) << "step " << k << " normal " << v;
      }
    }
    EXPECT_GT(checked, 100);
    EXPECT_GE(topologyChanges, 2);  // the slots were rebuilt after a crack and used across steps after it
  }
}

// The surface update runs its crack vertices' mean rotations, every vertex's position, the triangles'
// cross products and the vertices' normals on the task system: through a pull that cracks, the surface
// must not depend on the thread count, bit for bit.
TEST(Fracture, SurfaceIsBitIdenticalOnOneTwoAndFourThreads) {
  auto asset = test::pulledBarAsset();
  Body serial = Body::create(asset, test::pulledBarSettings()).value();
  test::pullBarEnds(serial, *asset);
  std::vector<Body> bodies(3, serial);
  std::vector<std::unique_ptr<ThreadPoolTaskSystem>> pools;
  for (int threads : {1, 2, 4}) pools.push_back(std::make_unique<ThreadPoolTaskSystem>(threads));
  int cracked = 0;
  for (int k = 0; k < 60; ++k) {
    serial.step(1.0 / 60);
    cracked += serial.lastStepStats().clustersSplit > 0;
    const BodySurface& a = serial.surface();
    for (size_t j = 0; j < bodies.size(); ++j) {
      bodies[j].step(1.0 / 60, *pools[j]);
      const BodySurface& b = bodies[j].surface();
      ASSERT_EQ(a.triangles, b.triangles) << "step " << k;
      ASSERT_EQ(a.positions.size(), b.positions.size());
      for (size_t v = 0; v < a.positions.size(); ++v) {
        ASSERT_TRUE(sameBits(a.positions[v], b.positions[v])) << "step " << k << " vertex " << v << ", pool " << j;
        ASSERT_TRUE(sameBits(a.normals[v], b.normals[v])) << "step " << k << " normal " << v << ", pool " << j;
      }
    }
  }
  EXPECT_GE(cracked, 2);
}

// A split overwrites the body's own cluster table in place (the split buffers) only while nothing else
// shares it: a copy made between splits keeps its table through the original's later splits, and both
// go on exactly as a body copied before anything split.
TEST(Fracture, ACopyKeepsItsClusterTableThroughTheOriginalsSplits) {
  auto asset = test::pulledBarAsset();
  Body a = Body::create(asset, test::pulledBarSettings()).value();
  test::pullBarEnds(a, *asset);
  a.prepareFracture();
  Body reference = a;
  int splitSteps = 0;
  for (int k = 0; k < 60 && splitSteps < 2; ++k) {
    a.step(1.0 / 60);
    reference.step(1.0 / 60);
    splitSteps += a.lastStepStats().clustersSplit > 0;
  }
  ASSERT_EQ(splitSteps, 2);
  Body b = a;  // shares a's table
  const Clusters before = b.clusters();
  int laterSplits = 0;
  for (int k = 0; k < 30; ++k) {
    a.step(1.0 / 60);
    laterSplits += a.lastStepStats().clustersSplit;
  }
  ASSERT_GT(laterSplits, 0);
  EXPECT_EQ(b.clusters().members, before.members);
  EXPECT_EQ(b.clusters().memberOffsets, before.memberOffsets);
  EXPECT_EQ(b.clusters().tets, before.tets);
  EXPECT_EQ(b.clusters().seeds, before.seeds);
  for (int k = 0; k < 30; ++k) {
    b.step(1.0 / 60);
    reference.step(1.0 / 60);
  }
  EXPECT_EQ(b.stateHash(), reference.stateHash());
  EXPECT_EQ(a.stateHash(), reference.stateHash());
  EXPECT_EQ(a.surface().triangles, reference.surface().triangles);
}

TEST(Fracture, SplittingKeepsMassExactAndEveryParticleClustered) {
  auto asset = test::pulledBarAsset();
  const BodySettings settings = test::pulledBarSettings();
  Body body = Body::create(asset, settings).value();
  test::pullBarEnds(body, *asset);
  int splits = 0;
  for (int k = 0; k < 60; ++k) {
    body.step(1.0 / 60);
    splits += body.lastStepStats().clustersSplit;
  }
  EXPECT_GT(splits, 0);
  const Clusters& c = body.clusters();
  std::vector<double> w(body.particleCount(), 0.0);
  double mass = 0;
  for (size_t k = 0; k < c.members.size(); ++k) {
    w[c.members[k]] += c.weights[k];
    mass += c.weights[k] * asset->mass[c.members[k]];
  }
  for (double wi : w) EXPECT_NEAR(wi, 1.0, 1e-12);  // no particle lost its clusters or its mass
  EXPECT_NEAR(mass, asset->totalMass, 1e-12 * asset->totalMass);
  const FractureGeometry& g = BodyInternals::state(body).fracture.geometry;
  double volume = 0;
  for (int p = 0; p < static_cast<int>(g.pieces.size()); ++p) volume += g.pieceRestVolume(p);
  EXPECT_NEAR(volume, 2.0, 2e-10);
  const BodySurface& surf = body.surface();
  for (const Vec3& x : surf.positions) ASSERT_TRUE(isFinite(x));
  std::vector<std::vector<Tri>> perFragment(surf.fragmentCount);
  for (size_t t = 0; t < surf.triangles.size(); ++t) perFragment[surf.triangleFragment[t]].push_back(surf.triangles[t]);
  for (const auto& tris : perFragment) EXPECT_TRUE(isClosedManifold(tris));
}

namespace {

struct PullResult {
  int groups = 0;
  int fragments = 0;
  bool closed = true;        // every fragment surface closed and 2-manifold
  double crackY = 0;         // rest-space centre of the crack between the two largest pieces (m)
  double crackTilt = 0;      // |normal · y| of the crack's best-fit plane
  double roughness = 0;      // RMS distance of crack vertices from that plane / bar radius
  std::uint64_t hash = 0;
  int step = -1;
};

// The paper's Fig. 7 set-up: the dumbbell held at its top, its lower end pulled down at 0.5 m/s,
// with crack surfaces on. Runs until the particles separate, plus a few steps.
PullResult pullDumbbell(int rings, int iterations, TaskSystem& tasks = serialTaskSystem(),
                        ParticleOrder order = ParticleOrder::AsGiven) {
  auto asset = cookBody(makePaperDumbbell().value(), CookSettings{.density = 1000, .rings = rings, .particleOrder = order}).value();
  const TetMesh& mesh = asset->mesh;
  Body body = Body::create(asset, demo::dumbbellPullSettings(iterations)).value();
  demo::pinDumbbellPull(body);
  PullResult r;
  for (int k = 0; k < 120 && r.groups < 2; ++k) {
    body.step(1.0 / 60, tasks);
    body.particleGroupIds(&r.groups);
    r.step = k;
  }
  for (int k = 0; k < 5; ++k) body.step(1.0 / 60, tasks);
  body.particleGroupIds(&r.groups);
  const BodySurface& surface = body.surface();
  r.fragments = surface.fragmentCount;
  std::vector<std::vector<Tri>> perFragment(surface.fragmentCount);
  for (size_t t = 0; t < surface.triangles.size(); ++t) perFragment[surface.triangleFragment[t]].push_back(surface.triangles[t]);
  for (const auto& tris : perFragment) r.closed = r.closed && isClosedManifold(tris);
  // The crack: of the top fragment (crack_plane.h).
  const int topParticle = static_cast<int>(
      std::max_element(mesh.rest.begin(), mesh.rest.end(), [](const Vec3& a, const Vec3& b) { return a.y() < b.y(); }) -
      mesh.rest.begin());
  const FittedPlane plane = fitCrackPlane(crackRestPoints(body, topParticle));
  if (plane.fitted) {
    r.crackY = plane.centre.y();
    r.crackTilt = std::abs(plane.normal.y());
    r.roughness = plane.rms / DumbbellShape{}.barRadius;
  }
  r.hash = body.stateHash();
  return r;
}

}  // namespace

TEST(Fracture, PulledDumbbellBreaksInTwoInItsBarWithClosedSurfacesRepeatably) {
  const DumbbellShape shape;  // balls of radius 0.1 m joined by a bar over |y| < barLength/2
  const PullResult a = pullDumbbell(1, 30);
  const PullResult b = pullDumbbell(1, 30);
  EXPECT_EQ(a.groups, 2);
  EXPECT_EQ(a.fragments, 2);
  EXPECT_TRUE(a.closed);
  EXPECT_EQ(a.hash, b.hash);  // bit-identical when repeated
  EXPECT_GT(a.crackY, -shape.barLength / 2 - 0.03);  // in the bar, one cell of slack at its ends
  EXPECT_LT(a.crackY, shape.barLength / 2 + 0.03);
  EXPECT_GT(a.crackTilt, 0.9);  // across the pull direction
  EXPECT_NEAR(a.crackY, -0.093, 0.0005);  // the figure docs/testing.md states (deterministic)
}

// Shape matching and fracture detection run on the task system; the split, its crack and the state
// after it must not depend on how many threads ran them.
TEST(Fracture, PulledDumbbellIsBitIdenticalOnOneTwoAndFourThreads) {
  const PullResult serial = pullDumbbell(1, 30);
  ASSERT_EQ(serial.groups, 2);
  for (int threads : {1, 2, 4}) {
    ThreadPoolTaskSystem pool(threads);
    const PullResult r = pullDumbbell(1, 30, pool);
    EXPECT_EQ(r.step, serial.step) << threads << " threads";
    EXPECT_EQ(r.hash, serial.hash) << threads << " threads";
  }
}

// The same with the particles numbered in slabs (what the benchmarks run): it breaks in its bar into
// two closed fragments, and the thread count changes no bit.
TEST(Fracture, PulledDumbbellInSlabOrderBreaksInItsBarBitIdenticallyOnOneTwoAndFourThreads) {
  const DumbbellShape shape;
  const PullResult serial = pullDumbbell(1, 30, serialTaskSystem(), ParticleOrder::Slabs);
  EXPECT_EQ(serial.groups, 2);
  EXPECT_EQ(serial.fragments, 2);
  EXPECT_TRUE(serial.closed);
  EXPECT_GT(serial.crackY, -shape.barLength / 2 - 0.03);
  EXPECT_LT(serial.crackY, shape.barLength / 2 + 0.03);
  for (int threads : {1, 2, 4}) {
    ThreadPoolTaskSystem pool(threads);
    const PullResult r = pullDumbbell(1, 30, pool, ParticleOrder::Slabs);
    EXPECT_EQ(r.step, serial.step) << threads << " threads";
    EXPECT_EQ(r.hash, serial.hash) << threads << " threads";
  }
}

TEST(Fracture, CrackRoughnessOfThePaperConfigurations) {
  const PullResult oneRing30 = pullDumbbell(1, 30);
  const PullResult twoRing30 = pullDumbbell(2, 30);
  const PullResult oneRing5 = pullDumbbell(1, 5);
  for (const auto& [name, r] : {std::pair{"1-ring 30 it", oneRing30}, std::pair{"2-ring 30 it", twoRing30},
                                std::pair{"1-ring  5 it", oneRing5}})
    std::printf("[ crack    ] %s: separated at step %d into %d groups / %d fragments (%s), crack at rest y %.3f m, "
                "|n·y| %.2f, roughness %.3f bar radii\n",
                name, r.step, r.groups, r.fragments, r.closed ? "all closed 2-manifold" : "NOT all 2-manifold",
                r.crackY, r.crackTilt, r.roughness);
  // The paper's trends: fewer iterations give a rougher crack (Fig. 7c), bigger clusters a flatter one
  // that runs through the bar faster (Fig. 7b).
  EXPECT_GT(oneRing5.roughness, oneRing30.roughness);
  EXPECT_LT(twoRing30.roughness, oneRing30.roughness);
  EXPECT_LE(twoRing30.step, oneRing30.step);
  // Each pull separates within half a second (0.25 m of pull). The exact step and roughness follow the
  // mesh's vertices (the mirror-symmetric lattice moved them: steps 8, 7, 25 became 8, 7, 23), so they are
  // printed and stated in docs/testing.md, not pinned.
  for (const PullResult* r : {&oneRing30, &twoRing30, &oneRing5}) EXPECT_LT(r->step, 30);
  for (const PullResult* r : {&oneRing30, &twoRing30, &oneRing5}) EXPECT_GE(r->groups, 2);
  for (const PullResult* r : {&oneRing30, &twoRing30}) {
    EXPECT_EQ(r->groups, 2);  // exactly two fragments, as docs/testing.md says
    EXPECT_TRUE(r->closed);  // every fragment surface closed and 2-manifold
    EXPECT_EQ(r->fragments, r->groups);  // fragments are the particle groups: no particle-free chips
  }
  // The 1-ring 5-iteration pull tears off at its pulled ball first (step 15) and its bar breaks at both
  // ends in the steps after: 3 groups 5 steps on, one fragment's surface not closed (the pinch rounds'
  // defect, docs/limits.md). Printed above, not asserted.
}
