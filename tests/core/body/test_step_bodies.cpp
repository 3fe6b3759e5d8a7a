// stepBodies: one pass across many bodies equals stepping them one by one, bit for bit, for 1, 2 and
// 4 threads, with a CPU-bound competitor thread taking a core meanwhile.
#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "cleave/step_bodies.h"
#include "cleave/thread_pool.h"
#include "competitor.h"

namespace cleave {
namespace {

using test::Competitor;

// Small boxes (64 and 125 particles, 1 and 2 rings), a sphere and one body above kStepBodiesLargeBody,
// stretched and spinning so that every step turns and deforms them, fracture on (weak: they break).
std::vector<Body> scene() {
  std::vector<std::shared_ptr<const BodyAsset>> assets;
  assets.push_back(cookBody(makeBox(Vec3(0.3, 0.3, 0.3), Eigen::Vector3i(3, 3, 3)).value(), {.density = 1000, .rings = 1}).value());
  assets.push_back(cookBody(makeBox(Vec3(0.4, 0.2, 0.2), Eigen::Vector3i(4, 4, 4)).value(), {.density = 1000, .rings = 2}).value());
  assets.push_back(cookBody(makeSphere(0.15, 0.05).value(), {.density = 1000, .rings = 1}).value());
  assets.push_back(cookBody(makeBox(Vec3(0.8, 0.4, 0.4), Eigen::Vector3i(20, 10, 10)).value(), {.density = 1000, .rings = 1}).value());
  BodySettings s;
  s.fracture.enabled = true;
  s.fracture.toughness = 0.02;
  std::vector<Body> bodies;
  for (int b = 0; b < 13; ++b) {
    const auto& asset = assets[b == 12 ? 3 : b % 3];
    Body body = Body::create(asset, s).value();
    const Vec3 stretch = Vec3(1, 0.3 * b, -0.2).normalized(), axis = Vec3(0.1 * b, 1, 0.5).normalized();
    for (int i = 0; i < body.particleCount(); ++i) {
      const Vec3 x = body.positions()[i];
      body.setPosition(i, x + 0.15 * stretch.dot(x) * stretch);
      body.setVelocity(i, (2.0 + b) * axis.cross(x));
    }
    bodies.push_back(std::move(body));
  }
  return bodies;
}

std::vector<std::uint64_t> hashes(const std::vector<Body>& bodies) {
  std::vector<std::uint64_t> h;
  for (const Body& b : bodies) h.push_back(b.stateHash());
  return h;
}

TEST(StepBodies, TheSceneHasSmallAndLargeBodiesAndBreaks) {
  std::vector<Body> bodies = scene();
  EXPECT_LT(bodies[0].particleCount(), kStepBodiesLargeBody);
  EXPECT_GE(bodies[12].particleCount(), kStepBodiesLargeBody);
  int split = 0;
  for (int k = 0; k < 12; ++k)
    for (Body& b : bodies) {
      b.step(1.0 / 60);
      split += b.lastStepStats().clustersSplit;
    }
  EXPECT_GT(split, 0);  // fracture is part of what must match
}

TEST(StepBodies, OnePassEqualsOneByOneForOneTwoAndFourThreadsWithACompetitor) {
  std::vector<Body> reference = scene();
  for (int k = 0; k < 12; ++k)
    for (Body& b : reference) b.step(1.0 / 60);
  const std::vector<std::uint64_t> expected = hashes(reference);
  const Competitor competitor;
  for (int threads : {1, 2, 4}) {
    ThreadPoolTaskSystem pool(threads);
    std::vector<Body> across = scene(), oneByOne = scene();
    for (int k = 0; k < 12; ++k) {
      stepBodies(across, 1.0 / 60, pool);
      for (Body& b : oneByOne) b.step(1.0 / 60, pool);
    }
    EXPECT_EQ(hashes(across), expected) << threads << " threads, one pass";
    EXPECT_EQ(hashes(oneByOne), expected) << threads << " threads, one by one";
  }
}

TEST(StepBodies, ContactsAndNullEntries) {
  // A floor contact under each body's lowest particle, through BodyStep; null entries are skipped.
  std::vector<Body> a = scene(), b = scene();
  ThreadPoolTaskSystem pool(2);
  for (int k = 0; k < 10; ++k) {
    std::vector<std::vector<ParticleContact>> contacts(a.size());
    std::vector<BodyStep> steps;
    for (std::size_t i = 0; i < a.size(); ++i) {
      int lowest = 0;
      for (int p = 1; p < a[i].particleCount(); ++p)
        if (a[i].positions()[p].y() < a[i].positions()[lowest].y()) lowest = p;
      ParticleContact c;
      c.particle = lowest;
      c.point = a[i].positions()[lowest];
      c.normal = Vec3(0, 1, 0);
      contacts[i].push_back(c);
      steps.push_back({&a[i], contacts[i]});
      steps.push_back({nullptr, {}});
    }
    stepBodies(steps, 1.0 / 60, pool);
    for (std::size_t i = 0; i < b.size(); ++i) b[i].step(1.0 / 60, contacts[i]);
  }
  EXPECT_EQ(hashes(a), hashes(b));
}

}  // namespace
}  // namespace cleave
