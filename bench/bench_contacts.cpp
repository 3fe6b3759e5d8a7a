// The particle contacts' share of a substep (BulletCouplingSettings::particleContacts), in the paper's
// falling sphere (Fig. 8) and a pile of boxes on the ground, and what the contact substeps cost while a fast
// small ball is near a wall (and that they cost nothing before it is); results in docs/coupling.md.
// usage: cleave-bench-contacts [--frames N] [--rounds R] [--out DIR] [--verbose]   (N frames of two 1/120 s
// substeps per scene, 180; R rounds of the scenes, 1; DIR/contacts.csv gets one row per round and scene,
// DIR/contacts_fast_ball.csv one per round and ball speed)
// Per substep: the whole stepSimulation (Bullet and every cleave body), the detection
// (FractureBody::contactQueryMs) and the enforcement, timed as Body::step(dt, contacts) − Body::step(dt)
// on two copies of each body's state after the substep with that substep's contacts (paired, the order
// alternating; each copy's timed step follows an untimed one that sizes its step scratch). The copies are
// timed in a second run of the scene, which replays the first bit for bit (checked: each substep's contact
// count, and every contact and position at the end): stepped between the substeps they measure, they left
// the next query and step a colder cache (the pile's detection median 0.032 against 0.027 ms without them).
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <functional>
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
  double contactTravel = 0.5;  // BulletCouplingSettings::contactTravel of the bodies added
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
    c.contactTravel = contactTravel;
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

// FNV-1a over the bytes of the values (the last substep's contacts and the positions, to check that a run
// replays; only at the end, so that reading the bodies does not warm the timed run's cache).
void hashBytes(std::uint64_t& h, const void* data, std::size_t size) {
  const auto* b = static_cast<const unsigned char*>(data);
  for (std::size_t k = 0; k < size; ++k) h = (h ^ b[k]) * 1099511628211ull;
}
std::uint64_t stateHash(const World& w) {
  std::uint64_t h = 14695981039346656037ull;
  for (const auto& b : w.bodies) {
    for (const ParticleContact& c : b->particleContacts()) {
      hashBytes(h, &c.particle, sizeof c.particle);
      for (const Vec3* v : {&c.point, &c.normal, &c.velocity}) hashBytes(h, v->data(), 3 * sizeof(double));
      for (const double* d : {&c.friction, &c.rolling, &c.obstacleInverseMass, &c.weight}) hashBytes(h, d, sizeof *d);
      hashBytes(h, &c.face, sizeof c.face);
    }
    for (const Vec3& x : b->body().positions()) hashBytes(h, x.data(), 3 * sizeof(double));
  }
  return h;
}

// `build` makes the scene (false: it could not). Two runs of it: the first times the steps and the
// detection, the second (the same substeps: checked against the first) the enforcement.
bool run(const char* name, const std::function<bool(World&)>& build, int frames) {
  const btScalar dt = btScalar(1.0 / 120.0);
  std::vector<double> total, detect, enforce;
  std::vector<std::size_t> counts;  // per substep, the bodies' contacts
  std::uint64_t hash = 0;
  std::vector<std::uint8_t> touchingAt;
  {
    World w;
    if (!build(w)) return false;
    for (int s = 0; s < 2 * frames; ++s) {
      const double t0 = bench::nowMs();
      w.world.stepSimulation(dt, 0);
      total.push_back(bench::nowMs() - t0);
      double d = 0;
      std::size_t count = 0;
      for (auto& b : w.bodies) {
        count += b->particleContacts().size();
        d += b->contactQueryMs();
      }
      detect.push_back(d);
      touchingAt.push_back(count > 0);
      counts.push_back(count);
      if (s % 20 == 0 && bench::argFlag(argc_, argv_, "--verbose"))
        for (auto& b : w.bodies)
          std::printf("  substep %d: %d particles, %zu contacts, shape matching %.3f ms, asleep %d, frozen %d\n", s,
                      b->particleCount(), b->particleContacts().size(), b->body().lastStepStats().shapeMatchingMs,
                      int(b->isGroupSleeping(0)), int(b->isFrozen()));
    }
    hash = stateHash(w);
  }
  {
    World w;
    if (!build(w)) return false;
    for (int s = 0; s < 2 * frames; ++s) {
      w.world.stepSimulation(dt, 0);
      double e = 0;
      std::size_t count = 0;
      for (auto& b : w.bodies) {
        count += b->particleContacts().size();
        Body with = b->body(), without = b->body();
        const std::vector<ParticleContact>& contacts = b->particleContacts();
        // A copy starts without the step's scratch, which a body keeps from step to step: each copy takes one
        // untimed step first (sizing it), then the timed one from there on the same contacts.
        with.step(double(dt), contacts);
        without.step(double(dt));
        double withMs = 0, withoutMs = 0;
        for (int k = 0; k < 2; ++k) {
          const double a = bench::nowMs();
          if ((s + k) % 2 == 0) with.step(double(dt), contacts); else without.step(double(dt));
          ((s + k) % 2 == 0 ? withMs : withoutMs) = bench::nowMs() - a;
        }
        e += withMs - withoutMs;
      }
      enforce.push_back(e);
      if (count != counts[std::size_t(s)]) {
        std::fprintf(stderr, "%s: substep %d of the enforcement's run has %zu contacts, the first run %zu\n", name, s,
                     count, counts[std::size_t(s)]);
        return false;
      }
    }
    if (stateHash(w) != hash) {
      std::fprintf(stderr, "%s: the enforcement's run ends in another state than the first run\n", name);
      return false;
    }
  }
  double sumTotal = 0, sumContacts = 0, touchTotal = 0, touchContacts = 0;
  for (std::size_t s = 0; s < total.size(); ++s) {
    sumTotal += total[s];
    sumContacts += detect[s] + enforce[s];
    if (touchingAt[s]) touchTotal += total[s], touchContacts += detect[s] + enforce[s];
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
  return true;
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
  const BodySettings s = breakable(Preset::Balanced, 0.05, 0.3);
  auto asset = cookBody(makeSphere(0.5, 0.098).value(), CookSettings{.density = 1000, .rings = 5}).value();
  return run("sphere drop", [&](World& w) { return bool(w.add(asset, s, btVector3(0, 0.52f, 0)).setVelocity(btVector3(0, -8, 0))); },
             frames);
}

// A column of eight 0.3 m boxes (64 particles, 1 ring, fracture on) dropped onto the ground.
bool pile(int frames) {
  const BodySettings s = breakable(Preset::Fast, 0.4, 1.0);
  auto asset = cookBody(makeBox(Vec3::Constant(0.3), 0.1).value(), CookSettings{.density = 800, .rings = 1}).value();
  return run("pile", [&](World& w) -> bool {
    for (int k = 0; k < 8; ++k) w.add(asset, s, btVector3(btScalar(0.05 * (k % 3)), btScalar(0.2 + 0.4 * k), 0));
    return true;
  }, frames);
}

std::unique_ptr<bench::Csv> fastCsv;

// The 1 × 1 × 0.2 m lattice wall of 100 kg (particles 5 cm apart, 1 ring, the ball_wall wall's fracture
// settings, floating, no gravity) and, unless speed is 0, a 4 kg ball of 0.1 m diameter without CCD thrown
// at it at `speed` from where it takes 30 substeps to arrive, for 45 frames of two 1/120 s substeps: per
// substep the whole stepSimulation and the contact substeps the wall took.
struct FastBall {
  std::vector<double> ms;
  std::vector<int> substeps;
};
FastBall fastBall(double speed, double contactTravel = 0.5) {
  World w;
  w.contactTravel = contactTravel;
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
  info.m_startWorldTransform.setOrigin(btVector3(0.02f, 2.01f, btScalar(0.15 + speed * 30 / 120.0)));
  btRigidBody ball(info);
  ball.setLinearVelocity(btVector3(0, 0, btScalar(-speed)));
  ball.forceActivationState(DISABLE_DEACTIVATION);
  if (speed > 0) w.world.addRigidBody(&ball);
  FastBall out;
  const btScalar dt = btScalar(1.0 / 120.0);
  for (int k = 0; k < 90; ++k) {
    const double t0 = bench::nowMs();
    w.world.stepSimulation(dt, 0);
    out.ms.push_back(bench::nowMs() - t0);
    out.substeps.push_back(wall.contactSubstepCount());
  }
  if (speed > 0) w.world.removeRigidBody(&ball);
  return out;
}

// Per speed: the substeps before the ball is first near (the wall alone's same substeps their peer), those
// with contact substeps, and those after without (the ball near and slow, or gone).
void fastBalls() {
  const FastBall alone = fastBall(0);
  for (const double speed : {20.0, 50.0, 100.0}) {
    const FastBall f = fastBall(speed), off = fastBall(speed, 0);  // off: no contact substeps (the ball passes)
    std::vector<double> before, peer, near, nearOff, after;
    int first = -1, substeps = 0;
    for (std::size_t k = 0; k < f.ms.size(); ++k) {
      if (f.substeps[k] > 1 && first < 0) first = int(k);
      if (first < 0) {
        before.push_back(f.ms[k]);
        peer.push_back(alone.ms[k]);
      } else if (f.substeps[k] > 1) {
        near.push_back(f.ms[k]);
        nearOff.push_back(off.ms[k]);
        substeps += f.substeps[k];
      } else {
        after.push_back(f.ms[k]);
      }
    }
    std::printf("fast ball %3.0f m/s: before it is near (%zu substeps) %.3f ms, the wall alone then %.3f ms (ratio %.3f); "
                "%zu substeps with contact substeps (%d in all) %.3f ms, %.3f ms with contactTravel 0 (ratio %.1f), "
                "%.1f x the wall alone; %zu after %.3f ms\n",
                speed, before.size(), median(before), median(peer), median(before) / median(peer), near.size(),
                substeps, median(near), median(nearOff), median(near) / median(nearOff), median(near) / median(alone.ms),
                after.size(), median(after));
    if (fastCsv)
      fastCsv->row(bench::fmt("%d,%.0f,%zu,%.4f,%.4f,%zu,%d,%.4f,%.4f,%.4f,%zu,%.4f", round_, speed, before.size(),
                              median(before), median(peer), near.size(), substeps, median(near), median(nearOff),
                              median(alone.ms), after.size(), median(after)));
  }
}

}  // namespace

int main(int argc, char** argv) {
  bench::checkArgs(argc, argv, "the particle contacts' share of a substep in the sphere drop and the pile, and the contact substeps near a fast ball",
                   {{"--frames", bench::ArgKind::Int, "frames of two 1/120 s substeps per scene (180)"},
                    {"--rounds", bench::ArgKind::Int, "rounds of the scenes (1)"},
                    {"--out", bench::ArgKind::Text, "directory for contacts.csv and contacts_fast_ball.csv (none: print only)"},
                    {"--verbose", bench::ArgKind::Flag, "print every 20th substep"}});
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
        "45 frames of two 1/120 s substeps, the ball arriving after 30; stepSimulation medians (ms): before the ball is near and the wall alone's "
        "same substeps, the substeps with contact substeps, the same with contactTravel 0 (no contact substeps: the ball "
        "passes) and the wall alone's over the run, the substeps after",
        "round,speed_mps,before_substeps,before_median_ms,alone_before_median_ms,near_substeps,contact_substeps,"
        "near_median_ms,near_travel0_median_ms,alone_median_ms,after_substeps,after_median_ms");
    if (!fastCsv->ok()) return 1;
  }
  for (round_ = 1; round_ <= rounds; ++round_) {
    if (!sphereDrop(frames) || !pile(frames)) return 1;
    fastBalls();
  }
  return 0;
}
