// Stacking with particle contacts (issue 23, acceptance 4): a body resting on a cleave body stays where it
// settled. A 100 kg Bullet crate on a cleave box, and cleave bodies on cleave boxes (one body's particles
// against the other's proxy): after 10 s more the top's centre has moved less than 1 cm. Before cleave
// bodies met at the particles, the upper body of two met the lower one's proxy, which Bullet's solve took
// as unsupported (the ground is the particles'), and slid off within seconds.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bunny_asset.h"
#include "plugin_test_world.h"
#include "tetgen_box.h"

namespace cleave::bullet::test {
namespace {

Vec3 centreOf(const FractureBody& body) {
  Vec3 c = Vec3::Zero();
  for (const Vec3& x : body.positions()) c += x;
  return c / double(body.positions().size());
}

double lowestOf(const BodyAsset& asset) {
  double lo = 1e300;
  for (const Vec3& x : asset.mesh.rest) lo = std::min(lo, x.y());
  return lo;
}

double highestOf(const FractureBody& body) {
  double hi = -1e300;
  for (const Vec3& x : body.positions()) hi = std::max(hi, x.y());
  return hi;
}

// Bodies stacked bottom up, each 5 mm above the one below, on the plane y = 0; 1 s to settle at 60 Hz in
// two 1/120 s substeps, then 10 s: how far the top's centre moves (m).
struct Stack {
  std::vector<std::shared_ptr<const BodyAsset>> cleave;  // bottom up
  double crateMass = 0;                                  // kg: a 0.4 m Bullet box on top, if > 0
  int coreSubsteps = 1;                                  // the cleave bodies' BodySettings::substeps
};

double topDrift(const Stack& stack) {
  TestWorld w;
  w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
  BulletCouplingSettings coupling;
  coupling.particleContacts = true;
  coupling.sleeping = false;
  std::vector<std::unique_ptr<FractureBody>> bodies;
  BodySettings settings;
  settings.substeps = stack.coreSubsteps;
  double floor = 0.005;
  for (const auto& asset : stack.cleave) {
    bodies.push_back(makeBody(asset, btVector3(0, btScalar(floor - lowestOf(*asset)), 0), settings, coupling));
    bodies.back()->addToWorld(w.world.get());
    floor = highestOf(*bodies.back()) + 0.005;
  }
  btRigidBody* crate = nullptr;
  if (stack.crateMass > 0) {
    crate = w.addRigid(w.own(std::make_unique<btBoxShape>(btVector3(0.2f, 0.2f, 0.2f))), btScalar(stack.crateMass),
                       btVector3(0, btScalar(floor + 0.2), 0));
    crate->setActivationState(DISABLE_DEACTIVATION);
  }
  const auto top = [&] { return crate ? toVec3(crate->getCenterOfMassPosition()) : centreOf(*bodies.back()); };
  Vec3 settled = Vec3::Zero();
  double drift = 0;
  for (int frame = 0; frame < 660; ++frame) {
    w.world->stepSimulation(1.0f / 60, 2, 1.0f / 120);
    if (frame == 59) settled = top();
    if (frame > 59) drift = std::max(drift, (top() - settled).norm());
  }
  for (auto& b : bodies) b->removeFromWorld();
  return drift;
}

TEST(Stacking, ABulletCrateRestsOnACleaveBody) {
  for (const int rings : {1, 2})
    for (const double size : {0.4, 0.6}) {
      const double drift = topDrift({{boxAsset(size, int(size / 0.1 + 0.5), rings)}, 100});
      std::printf("[stacking] 100 kg crate on a %.1f m %d-ring box: top moved %.2e m in 10 s\n", size, rings, drift);
      EXPECT_LT(drift, 0.01) << size << " m box, " << rings << " rings";
    }
}

// The same crate on boxes stepped in 1, 2 and 4 core substeps per Bullet substep (BodySettings::substeps):
// each core substep must see the crate where the earlier ones' pushes moved it. Before, each started from
// Bullet's end pose, and at 4 substeps the crate walked 8 cm in 10 s on the 0.4 m 1-ring box.
TEST(Stacking, ABulletCrateRestsAtAnyCoreSubsteps) {
  const Result<TetMesh> tetgen = cleave::test::tetgenBox(Vec3::Constant(0.4), 0.0004, "crate");
  ASSERT_TRUE(tetgen) << tetgen.error();
  const struct {
    const char* name;
    std::shared_ptr<const BodyAsset> asset;
  } boxes[] = {
      {"0.4 m box, 1 ring", boxAsset(0.4, 4, 1)},
      {"0.4 m box, 2 rings", boxAsset(0.4, 4, 2)},
      {"tetgen 0.4 m box, 1 ring", cookBody(tetgen.value(), CookSettings{.density = 1000, .rings = 1}).value()},
  };
  for (const auto& box : boxes)
    for (const int substeps : {1, 2, 4}) {
      const double drift = topDrift({{box.asset}, 100, substeps});
      std::printf("[stacking] 100 kg crate on a %s, %d core substeps: top moved %.2e m in 10 s\n", box.name, substeps,
                  drift);
      EXPECT_LT(drift, 0.001) << box.name << ", " << substeps << " core substeps";
    }
}

TEST(Stacking, CleaveBodiesRestOnCleaveBoxes) {
  const struct {
    const char* name;
    Stack stack;
  } stacks[] = {
      {"0.4 m box on a 0.4 m box, 1 ring", {{boxAsset(0.4, 4, 1), boxAsset(0.4, 4, 1)}}},
      {"0.4 m box on a 0.4 m box, 2 rings", {{boxAsset(0.4, 4, 2), boxAsset(0.4, 4, 2)}}},
      {"0.3 m box (1 ring) on a 0.6 m box (2 rings)", {{boxAsset(0.6, 6, 2), boxAsset(0.3, 3, 1)}}},
      {"the bunny on a 0.6 m box (2 rings)", {{boxAsset(0.6, 6, 2), bunnyAsset()}}},
  };
  for (const auto& s : stacks) {
    const double drift = topDrift(s.stack);
    std::printf("[stacking] %s: top moved %.2e m in 10 s\n", s.name, drift);
    EXPECT_LT(drift, 0.01) << s.name;
  }
}

}  // namespace
}  // namespace cleave::bullet::test
