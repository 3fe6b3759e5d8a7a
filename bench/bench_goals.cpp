// What BodySettings::linearGoals costs a step, in the paper's falling sphere (Fig. 8) with particle contacts;
// results in docs/coupling.md.
// usage: cleave-bench-goals [--frames N] [--rounds R]   (N frames of two 1/120 s substeps, 30; R rounds)
// Each substep, two copies of the body's state step with that substep's contacts, one with linearGoals 0.75
// (the impact's) and one with 0 (rigid goals), paired, the order alternating; medians over the substeps.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <vector>

#include <btBulletDynamicsCommon.h>

#include "cleave/bullet/fracture_body.h"
#include "cleave/mesh_generators.h"
#include "cleave/presets.h"
#include "harness.h"

using namespace cleave;
using namespace cleave::bullet;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

// Radius 0.5 m, 1,398 particles, 5 rings, balanced preset at 10 passes, thrown down at 8 m/s from 2 cm.
void sphereDrop(int frames, int rings) {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, -9.81f, 0));
  btStaticPlaneShape ground(btVector3(0, 1, 0), 0);
  btRigidBody groundBody(btRigidBody::btRigidBodyConstructionInfo(0, nullptr, &ground));
  groundBody.setFriction(0.8f);
  world.addRigidBody(&groundBody);
  BodySettings s = presetSettings(Preset::Balanced).body;
  s.iterations = 10;
  s.substeps = 1;
  s.linearGoals = 0.75;
  s.fracture.enabled = true;
  s.fracture.toughness = 0.05;
  s.fracture.deformationLimit = 0.3;
  s.fracture.crackSpread = 1;
  BulletCouplingSettings c;
  c.particleContacts = true;
  c.friction = 0.6;
  c.sleeping = false;
  auto asset = cookBody(makeSphere(0.5, 0.098).value(), CookSettings{.density = 1000, .rings = rings}).value();
  btTransform t = btTransform::getIdentity();
  t.setOrigin(btVector3(0, 0.52f, 0));
  std::unique_ptr<FractureBody> body = std::move(FractureBody::create(asset, s, c, t)).value();
  body->addToWorld(&world);
  if (!body->setVelocity(btVector3(0, -8, 0))) return;
  BodySettings rigid = s;
  rigid.linearGoals = 0;
  std::vector<double> linearMs, rigidMs, ratio;
  const double dt = 1.0 / 120.0;
  for (int k = 0; k < 2 * frames; ++k) {
    world.stepSimulation(btScalar(dt), 0);
    Body a = body->body(), b = body->body();
    if (!b.setSettings(rigid)) return;
    const std::vector<ParticleContact>& contacts = body->particleContacts();
    double ms[2] = {0, 0};
    for (int j = 0; j < 2; ++j) {
      const bool linearFirst = (k + j) % 2 == 0;
      const double t0 = bench::nowMs();
      (linearFirst ? a : b).step(dt, contacts);
      ms[linearFirst ? 0 : 1] = bench::nowMs() - t0;
    }
    linearMs.push_back(ms[0]);
    rigidMs.push_back(ms[1]);
    ratio.push_back(ms[0] / ms[1]);
  }
  std::printf("sphere drop, %d rings, %d particles, %d substeps: Body::step median %.3f ms with linearGoals 0.75, "
              "%.3f ms with 0; ratio of medians %.3f, median of the paired ratios %.3f; %d fragments at the end\n",
              rings, body->particleCount(), 2 * frames, median(linearMs), median(rigidMs),
              median(linearMs) / median(rigidMs), median(ratio), body->particleGroupCount());
  body->removeFromWorld();
  world.removeRigidBody(&groundBody);
}

}  // namespace

int main(int argc, char** argv) {
  bench::checkArgs(argc, argv, "what BodySettings::linearGoals costs a step in the paper's falling sphere",
                   {{"--frames", bench::ArgKind::Int, "frames of two 1/120 s substeps (30)"},
                    {"--rounds", bench::ArgKind::Int, "rounds (1)"}});
  const int frames = bench::argInt(argc, argv, "--frames", 30);
  const int rounds = bench::argInt(argc, argv, "--rounds", 1);
  std::printf("%s\n", bench::machineLine().c_str());
  for (int r = 0; r < rounds; ++r)
    for (const int rings : {5, 4}) sphereDrop(frames, rings);
  return 0;
}
