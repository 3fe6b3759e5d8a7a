// Ductile mode: a stretched bar keeps a permanent set only with plasticity on; plastic flow keeps
// momentum, preserves volume, and snapshots continue bit-identically.
#include <gtest/gtest.h>

#include <random>

#include "body/body_internals.h"
#include "cleave/body.h"
#include "cleave/mesh_generators.h"

using namespace cleave;

namespace {

std::shared_ptr<const BodyAsset> barAsset() {
  return cookBody(makeBox(Vec3(2, 0.5, 0.5), Eigen::Vector3i(8, 2, 2)).value(), CookSettings{.rings = 2}).value();
}

// Pulls the bar's ends apart for 0.5 s, releases it, lets it relax for 3 s; returns its length (m).
double lengthAfterStretchAndRelease(bool plastic) {
  auto asset = barAsset();
  BodySettings settings;
  settings.gravity.setZero();
  settings.linearDamping = 3;
  settings.plasticity.enabled = plastic;
  Body body = Body::create(asset, settings).value();
  std::vector<int> left, right;
  for (int i = 0; i < body.particleCount(); ++i) {
    if (asset->mesh.rest[i].x() < -0.99) left.push_back(i);
    if (asset->mesh.rest[i].x() > 0.99) right.push_back(i);
  }
  for (int i : left) body.pin(i, Vec3(-0.4, 0, 0));
  for (int i : right) body.pin(i, Vec3(0.4, 0, 0));
  for (int k = 0; k < 30; ++k) body.step(1.0 / 60);
  for (int i : left) body.unpin(i);
  for (int i : right) body.unpin(i);
  body.setAllVelocities(Vec3::Zero());
  for (int k = 0; k < 180; ++k) body.step(1.0 / 60);
  auto meanX = [&](const std::vector<int>& ids) {
    double x = 0;
    for (int i : ids) x += body.positions()[i].x();
    return x / static_cast<double>(ids.size());
  };
  return meanX(right) - meanX(left);
}

}  // namespace

TEST(Plasticity, AStretchedBarKeepsAPermanentSetOnlyWhenDuctile) {
  const double elastic = lengthAfterStretchAndRelease(false);
  const double ductile = lengthAfterStretchAndRelease(true);
  std::printf("[ set      ] rest length 2 m; after a 0.4 m pull and release: elastic %.4f m, ductile %.4f m\n", elastic,
              ductile);
  EXPECT_NEAR(elastic, 2.0, 0.02);  // springs back
  EXPECT_GT(ductile, 2.03);         // keeps part of the 0.4 m stretch
  EXPECT_LT(ductile, 2.4 + 0.02);
}

TEST(Plasticity, FlowConservesMomentumAndVolume) {
  auto asset = barAsset();
  BodySettings settings;
  settings.gravity.setZero();
  settings.plasticity.enabled = true;
  settings.plasticity.yield = 0.01;
  settings.iterations = 1;  // soft, so the random velocities really deform it
  settings.stiffness = 0.3;
  Body body = Body::create(asset, settings).value();
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < body.particleCount(); ++i) body.setVelocity(i, Vec3(1, 0, 0) + 0.5 * Vec3(u(rng), u(rng), u(rng)));
  const Vec3 p0 = body.linearMomentum();
  for (int k = 0; k < 300; ++k) body.step(1.0 / 60);
  EXPECT_LT((body.linearMomentum() - p0).norm(), 1e-10 * p0.norm());
  const BodyState& s = BodyInternals::state(body);
  ASSERT_EQ(static_cast<int>(s.plastic.size()), body.clusters().count());
  int flowed = 0;
  for (const Mat3& fp : s.plastic) {
    EXPECT_NEAR(fp.determinant(), 1.0, 1e-9);
    flowed += !fp.isIdentity(1e-12);
  }
  EXPECT_GT(flowed, 0);
}

TEST(Plasticity, SnapshotContinuesBitIdentically) {
  auto asset = barAsset();
  BodySettings settings;
  settings.plasticity.enabled = true;
  settings.plasticity.yield = 0.01;
  Body body = Body::create(asset, settings).value();
  body.pin(0);
  for (int k = 0; k < 40; ++k) body.step(1.0 / 60);
  const auto snap = body.saveState();
  for (int k = 0; k < 40; ++k) body.step(1.0 / 60);
  Body other = Body::create(asset, settings).value();
  ASSERT_TRUE(other.restoreState(snap).ok());
  for (int k = 0; k < 40; ++k) other.step(1.0 / 60);
  EXPECT_EQ(other.stateHash(), body.stateHash());
  for (int i = 0; i < body.particleCount(); ++i) ASSERT_EQ(other.positions()[i], body.positions()[i]);
}

TEST(Plasticity, OffItLeavesNoState) {
  auto asset = barAsset();
  Body body = Body::create(asset, {}).value();
  for (int k = 0; k < 10; ++k) body.step(1.0 / 60);
  EXPECT_TRUE(BodyInternals::state(body).plastic.empty());
  EXPECT_EQ(body.lastStepStats().plasticityMs, 0.0);
}
