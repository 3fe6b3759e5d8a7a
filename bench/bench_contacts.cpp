// The particle contacts' share of a substep (BulletCouplingSettings::particleContacts), in the paper's
// falling sphere (Fig. 8) and a pile of boxes on the ground, and what the contact substeps cost while a fast
// small ball is near a wall (and that they cost nothing before it is); results in docs/coupling.md.
// usage: cleave-bench-contacts [--frames N] [--rounds R] [--out DIR] [--verbose]   (N frames of two 1/120 s
// substeps per scene, 180; R rounds of the scenes, 1; DIR/contacts.csv gets one row per round and scene,
// DIR/contacts_fast_ball.csv one per round and ball speed)
// Per substep: the whole stepSimulation (Bullet and every cleave body), the detection
// (FractureBody::contactQueryMs) and the enforcement, timed as Body::step(dt, contacts) − Body::step(dt)
// on two copies of each body's state after the substep with that substep's contacts (paired, same state,
// the order alternating).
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

int argc_ = 0;
char** argv_ = nullptr;

struct World {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};
  btStaticPlaneShape ground{btVector3(0, 1, 0), 0};
  std::unique_ptr<btRigidBody> groundBody;
  std::vector<std::unique_ptr<FractureBody>> bodies;
  World() {
    world.setGravity(btVector3(0, -9.81f, 0));
    groundBody = std::make_unique<btRigidBody>(btRigidBody::btRigidBodyConstructionInfo(0, nullptr, &ground));
    groundBody->setFriction(0.8f);
    world.addRigidBody(groundBody.get());
  }
  ~World() {
    for (auto& b : bodies) b->removeFromWorld();
    world.removeRigidBody(groundBody.get());
  }
  FractureBody& add(std::shared_ptr<const BodyAsset> asset, const BodySettings& s, const btVector3& at) {
    BulletCouplingSettings c;
    c.particleContacts = true;
    c.friction = 0.6;
    btTransform t = btTransform::getIdentity();
    t.setOrigin(at);
    bodies.push_back(std::move(FractureBody::create(std::move(asset), s, c, t)).value());
    bodies.back()->addToWorld(&world);
    return *bodies.back();
  }
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

std::unique_ptr<bench::Csv> csv;
int round_ = 1;

void run(const char* name, World& w, int frames) {
  const btScalar dt = btScalar(1.0 / 120.0);
  std::vector<double> total, detect, enforce;
  double sumTotal = 0, sumContacts = 0, touchTotal = 0, touchContacts = 0;
  for (int s = 0; s < 2 * frames; ++s) {
    const double t0 = bench::nowMs();
    w.world.stepSimulation(dt, 0);
    const double step = bench::nowMs() - t0;
    double d = 0, e = 0;
    bool touching = false;
    for (auto& b : w.bodies) {
      touching = touching || !b->particleContacts().empty();
      d += b->contactQueryMs();
      Body with = b->body(), without = b->body();
      const std::vector<ParticleContact>& contacts = b->particleContacts();
      double withMs = 0, withoutMs = 0;
      for (int k = 0; k < 2; ++k) {
        const double a = bench::nowMs();
        if ((s + k) % 2 == 0) with.step(double(dt), contacts); else without.step(double(dt));
        ((s + k) % 2 == 0 ? withMs : withoutMs) = bench::nowMs() - a;
      }
      e += withMs - withoutMs;
    }
    if (s % 20 == 0 && bench::argFlag(argc_, argv_, "--verbose"))
      for (auto& b : w.bodies)
        std::printf("  substep %d: %d particles, %zu contacts, shape matching %.3f ms, asleep %d, frozen %d\n", s,
                    b->particleCount(), b->particleContacts().size(), b->body().lastStepStats().shapeMatchingMs,
                    int(b->isGroupSleeping(0)), int(b->isFrozen()));
    total.push_back(step);
    detect.push_back(d);
    enforce.push_back(e);
    sumTotal += step;
    sumContacts += d + e;
    if (touching) touchTotal += step, touchContacts += d + e;
  }
  std::printf("%-12s substeps %d: step median %.3f ms; detection median %.3f ms (%.1f %%), enforcement median %.3f ms "
              "(%.1f %%); contact work over the run %.1f %% of the steps, %.1f %% of the substeps with contacts\n",
              name, 2 * frames, median(total), median(detect), 100 * median(detect) / median(total), median(enforce),
              100 * median(enforce) / median(total), 100 * sumContacts / sumTotal,
              touchTotal > 0 ? 100 * touchContacts / touchTotal : 0.0);
  if (csv)
    csv->row(bench::fmt("%d,%s,%d,%.4f,%.4f,%.4f,%.2f,%.2f", round_, name, 2 * frames, median(total), median(detect),
                        median(enforce), 100 * sumContacts / sumTotal,
                        touchTotal > 0 ? 100 * touchContacts / touchTotal : 0.0));
}

// A preset's body settings with fracture on at the given toughness and deformation limit.
BodySettings breakable(Preset preset, double toughness, double deformationLimit) {
  BodySettings s = presetSettings(preset).body;
  s.fracture.enabled = true;
  s.fracture.toughness = toughness;
  s.fracture.deformationLimit = deformationLimit;
  return s;
}

// Fig. 8: radius 0.5 m, 1,398 particles, 5 rings, balanced preset, thrown down at 8 m/s from 2 cm.
bool sphereDrop(int frames) {
  World w;
  const BodySettings s = breakable(Preset::Balanced, 0.05, 0.3);
  auto asset = cookBody(makeSphere(0.5, 0.098).value(), CookSettings{.density = 1000, .rings = 5}).value();
  FractureBody& b = w.add(asset, s, btVector3(0, 0.52f, 0));
  if (!b.setVelocity(btVector3(0, -8, 0))) return false;
  run("sphere drop", w, frames);
  return true;
}

// A column of eight 0.3 m boxes (64 particles, 1 ring, fracture on) dropped onto the ground.
void pile(int frames) {
  World w;
  const BodySettings s = breakable(Preset::Fast, 0.4, 1.0);
  auto asset = cookBody(makeBox(Vec3::Constant(0.3), 0.1).value(), CookSettings{.density = 800, .rings = 1}).value();
  for (int k = 0; k < 8; ++k) w.add(asset, s, btVector3(btScalar(0.05 * (k % 3)), btScalar(0.2 + 0.4 * k), 0));
  run("pile", w, frames);
}

std::unique_ptr<bench::Csv> fastCsv;

// The 1 × 1 × 0.2 m lattice wall of 100 kg (particles 5 cm apart, 1 ring, the ball_wall wall's fracture
// settings, floating, no gravity) and, unless speed is 0, a 4 kg ball of 0.1 m diameter without CCD thrown
// at it from 1.5 m at `speed`, for 30 frames of two 1/120 s substeps. Per substep the whole stepSimulation;
// split by whether the wall took contact substeps (the ball near and fast) or not.
struct FastBall {
  std::vector<double> near, far;  // ms per substep
  int substeps = 0;               // contact substeps over the run
};
FastBall fastBall(double speed) {
  World w;
  w.world.setGravity(btVector3(0, 0, 0));
  BodySettings s = breakable(Preset::Balanced, 0.08, 0.4);
  s.iterations = 10;
  s.gravity = Vec3::Zero();
  auto asset = cookBody(makeBox(Vec3(1, 1, 0.2), 0.05).value(), CookSettings{.density = 500, .rings = 1}).value();
  FractureBody& wall = w.add(asset, s, btVector3(0, 2, 0));
  btSphereShape shape(0.05f);
  btVector3 inertia;
  shape.calculateLocalInertia(4, inertia);
  btRigidBody::btRigidBodyConstructionInfo info(4, nullptr, &shape, inertia);
  info.m_startWorldTransform.setOrigin(btVector3(0.02f, 2.01f, 1.5f));
  btRigidBody ball(info);
  ball.setLinearVelocity(btVector3(0, 0, btScalar(-speed)));
  ball.forceActivationState(DISABLE_DEACTIVATION);
  if (speed > 0) w.world.addRigidBody(&ball);
  FastBall out;
  const btScalar dt = btScalar(1.0 / 120.0);
  for (int k = 0; k < 60; ++k) {
    const double t0 = bench::nowMs();
    w.world.stepSimulation(dt, 0);
    const double ms = bench::nowMs() - t0;
    (wall.contactSubstepCount() > 1 ? out.near : out.far).push_back(ms);
    if (wall.contactSubstepCount() > 1) out.substeps += wall.contactSubstepCount();
  }
  if (speed > 0) w.world.removeRigidBody(&ball);
  return out;
}

void fastBalls() {
  const FastBall alone = fastBall(0);  // the peer: the wall with nothing near
  for (const double speed : {20.0, 50.0, 100.0}) {
    const FastBall f = fastBall(speed);
    const double farMs = median(f.far), nearMs = median(f.near), aloneMs = median(alone.far);
    std::printf("fast ball %3.0f m/s: %zu substeps with contact substeps (%d in all), step median %.3f ms there; "
                "%zu substeps without, median %.3f ms; the wall alone %.3f ms (ratio without / alone %.3f, "
                "near / alone %.1f)\n",
                speed, f.near.size(), f.substeps, nearMs, f.far.size(), farMs, aloneMs, farMs / aloneMs,
                nearMs / aloneMs);
    if (fastCsv)
      fastCsv->row(bench::fmt("%d,%.0f,%zu,%d,%.4f,%zu,%.4f,%.4f", round_, speed, f.near.size(), f.substeps, nearMs,
                              f.far.size(), farMs, aloneMs));
  }
}

}  // namespace

int main(int argc, char** argv) {
  argc_ = argc;
  argv_ = argv;
  const int frames = bench::argInt(argc, argv, "--frames", 180);
  const int rounds = bench::argInt(argc, argv, "--rounds", 1);
  const std::string out = bench::argString(argc, argv, "--out", "");
  std::printf("%s\n", bench::machineLine().c_str());
  if (!out.empty()) {
    csv = std::make_unique<bench::Csv>(
        out + "/contacts.csv",
        "issue 23: particle contacts' share of a substep (particleContacts on); medians over the substeps (ms); "
        "enforcement = Body::step(dt, contacts) - Body::step(dt) on paired copies; shares of the summed step time",
        "round,scene,substeps,step_median_ms,detection_median_ms,enforcement_median_ms,contact_share_pct,"
        "contact_share_touching_pct");
    if (!csv->ok()) return 1;
    fastCsv = std::make_unique<bench::Csv>(
        out + "/contacts_fast_ball.csv",
        "issue 23 acceptance 6: a 4 kg, 0.1 m ball without CCD into a floating 1 x 1 x 0.2 m lattice wall (1 ring), "
        "30 frames of two 1/120 s substeps; stepSimulation medians (ms) over the substeps with contact substeps "
        "(near) and without (far), and of the wall alone",
        "round,speed_mps,near_substeps,contact_substeps,near_median_ms,far_substeps,far_median_ms,alone_median_ms");
    if (!fastCsv->ok()) return 1;
  }
  for (round_ = 1; round_ <= rounds; ++round_) {
    if (!sphereDrop(frames)) return 1;
    pile(frames);
    fastBalls();
  }
  return 0;
}
