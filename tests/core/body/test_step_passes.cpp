// Body::step's passes over the particles and clusters: how many a step runs (each is a barrier between
// the threads of a pool) and that the work fused into a neighbouring pass reads what it read alone.
#include <gtest/gtest.h>

#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "body/body_internals.h"
#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "cleave/rotation.h"
#include "cleave/thread_pool.h"
#include "pulled_bar.h"

namespace cleave {
namespace {

bool sameBits(const Vec3& a, const Vec3& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0; }

// Runs every range inline, as two threads' pool would split it, and counts the passes (a parallelFor,
// or one loop of one round of parallelRounds, over a non-empty range).
class CountingTasks final : public TaskSystem {
 public:
  int passes = 0;
  int workerCount() const override { return 2; }
  void parallelFor(int count, int grainSize, const std::function<void(int, int)>& body) override {
    if (count <= 0) return;
    ++passes;
    SerialTaskSystem().parallelFor(count, chunkSize(count, grainSize, 2), body);
  }
};

struct Scene {
  std::string name;
  std::shared_ptr<const BodyAsset> asset;
  double pullSpeed;  // m/s, each end
};

std::vector<Scene> scenes() {
  std::vector<Scene> out;
  out.push_back({"bar 1-ring", test::pulledBarAsset(), 1.0});
  out.push_back({"bar 2-ring", cookBody(makeBox(Vec3(2, 1, 1), Eigen::Vector3i(8, 4, 4)).value(), CookSettings{.rings = 2}).value(), 1.0});
  out.push_back({"sphere 1-ring", cookBody(makeSphere(0.6, 0.1).value(), CookSettings{.rings = 1}).value(), 0.1});
  return out;
}

// Pulled apart along x at the scene's speed (the bar's end faces, the sphere's caps beyond 80 % of its radius).
Body pulledBody(const Scene& scene, BodySettings settings) {
  Body body = Body::create(scene.asset, settings).value();
  const auto& rest = scene.asset->mesh.rest;
  double reach = 0;
  for (const Vec3& r : rest) reach = std::max(reach, std::abs(r.x()));
  for (int i = 0; i < body.particleCount(); ++i)
    if (std::abs(rest[i].x()) > 0.8 * reach) body.pin(i, Vec3(rest[i].x() > 0 ? scene.pullSpeed : -scene.pullSpeed, 0, 0));
  return body;
}

// A step without contacts runs its iterations' two passes each and six more: the prediction, its rigid
// turn, the momenta (with the velocity update in the last goal pass, and detection's and the surface's
// per-particle inputs in the momenta's pass), detection, and the surface normals' two (the triangles'
// cross products, then each vertex's sum). A step that splits places its surface again (up to two
// passes more); a step with contacts has its velocity update in a pass of its own.
TEST(StepPasses, AStepWithoutContactsRunsTwoPassesAnIterationAndSixMore) {
  for (const Scene& scene : scenes()) {
    for (int iterations : {3, 10}) {
      BodySettings settings = test::pulledBarSettings();
      settings.iterations = iterations;
      Body body = pulledBody(scene, settings);
      ASSERT_GE(BodyInternals::state(body).workBlocks.particleBlocks(), 2) << scene.name << ": steps alone";
      CountingTasks tasks;
      int plain = 0, splits = 0;
      for (int k = 0; k < 30; ++k) {
        tasks.passes = 0;
        ASSERT_TRUE(body.step(1.0 / 60, tasks).ok());
        const bool split = body.lastStepStats().clustersSplit > 0;
        splits += split;
        if (k == 0 || split) {
          EXPECT_LE(tasks.passes, 2 * iterations + 8) << scene.name << ", step " << k;
          continue;
        }
        EXPECT_EQ(tasks.passes, 2 * iterations + 6) << scene.name << ", " << iterations << " iterations, step " << k;
        ++plain;
      }
      EXPECT_GT(plain, 10) << scene.name;
      EXPECT_GT(splits, 0) << scene.name << ": the pull must crack it (the surface is placed again after a split)";
      // With a contact, the friction balance needs every block's last pass: one pass more.
      int free = 0;
      while (body.isHeld(free)) ++free;
      const ParticleContact floor{.particle = free, .point = body.positions()[free], .normal = Vec3(0, 1, 0)};
      tasks.passes = 0;
      ASSERT_TRUE(body.step(1.0 / 60, std::span<const ParticleContact>(&floor, 1), tasks).ok());
      ASSERT_EQ(body.lastStepStats().contactsIgnored, 0) << scene.name;
      if (body.lastStepStats().clustersSplit == 0) {
        EXPECT_EQ(tasks.passes, 2 * iterations + 7) << scene.name;
      }
    }
  }
}

// What the momenta's pass takes for the fracture pass is what that pass would read at the end of the
// step, bit for bit, on one and two threads and over substeps: detection's positions relative to the
// reference particle, and each surface vertex on its parent (eq. 2 with the parent's mean rotation).
TEST(StepPasses, FractureInputsAreTakenAtTheEndPositions) {
  ThreadPoolTaskSystem pool(2);
  for (const Scene& scene : scenes()) {
    for (TaskSystem* tasks : {static_cast<TaskSystem*>(&serialTaskSystem()), static_cast<TaskSystem*>(&pool)}) {
      for (int substeps : {1, 3}) {
        BodySettings settings = test::pulledBarSettings();
        settings.substeps = substeps;
        Body body = pulledBody(scene, settings);
        int cracked = 0;
        for (int k = 0; k < 20; ++k) {
          ASSERT_TRUE(body.step(1.0 / 60, *tasks).ok());
          const BodyState& s = BodyInternals::state(body);
          const std::string where = scene.name + ", " + std::to_string(tasks->workerCount()) + " threads, " +
                                    std::to_string(substeps) + " substeps, step " + std::to_string(k);
          const Vec3 origin = s.x[s.referenceParticle];
          for (int i = 0; i < body.particleCount(); ++i)
            ASSERT_TRUE(sameBits(s.fracture.detection.relative[i], Vec3(s.x[i] - origin))) << where << ", particle " << i;
          const FractureGeometry& g = s.fracture.geometry;
          const BodySurface& surface = s.fracture.surface;
          ASSERT_EQ(s.fracture.surfaceStep, s.stepCount) << where;
          ASSERT_EQ(surface.positions.size(), g.vertexParent.size()) << where;
          for (size_t v = 0; v < g.vertexParent.size(); ++v) {
            const int p = g.vertexParent[v];
            Vec3 expected = s.x[p];
            if (g.vertexOffset[v].squaredNorm() != 0) {
              Mat3 sum = Mat3::Zero();
              for (int e = s.memberships.offsets[p]; e < s.memberships.offsets[p + 1]; ++e) sum += s.rotation[s.memberships.cluster[e]];
              expected = s.x[p] + rotationByNewtonPolar(sum) * g.vertexOffset[v];
              ++cracked;
            }
            ASSERT_TRUE(sameBits(surface.positions[v], expected)) << where << ", vertex " << v;
          }
        }
        EXPECT_GT(cracked, 0) << scene.name << ": no crack vertex was checked";
      }
    }
  }
}

}  // namespace
}  // namespace cleave
