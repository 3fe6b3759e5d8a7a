// Substeps (BodySettings::substeps): a step of dt is N solves of dt/N. The laws: with fracture off a
// step of N substeps is N steps of dt/N bit for bit; free motion keeps its momenta and rigid motion,
// rest stays at rest; the results do not depend on the thread count; and N substeps of one pass hold a
// pinned body stiffer than one substep of N passes (Macklin et al. 2019), on several meshes and rings.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "cleave/thread_pool.h"
#include "dumbbell_pull_setup.h"

using namespace cleave;

namespace {

std::shared_ptr<const BodyAsset> cook(Result<TetMesh> mesh, int rings) {
  return cookBody(std::move(mesh).value(), CookSettings{.density = 1000, .rings = rings}).value();
}

const std::shared_ptr<const BodyAsset>& box() {
  static const auto a = cook(makeBox(Vec3(0.6, 0.4, 0.3), Eigen::Vector3i(4, 3, 2)), 1);
  return a;
}

const std::shared_ptr<const BodyAsset>& dumbbell(int rings) {
  static const auto one = cook(makePaperDumbbell(), 1);
  static const auto two = cook(makePaperDumbbell(), 2);
  return rings == 1 ? one : two;
}

// Spin about a skew axis plus a drift, in the box's rest shape.
void spin(Body& body, const Vec3& omega, const Vec3& drift) {
  const Vec3 c = body.centreOfMass();
  for (int i = 0; i < body.particleCount(); ++i) body.setVelocity(i, omega.cross(body.positions()[i] - c) + drift);
}

TEST(Substeps, AreRangeCheckedByName) {
  BodySettings s;
  for (int bad : {0, -3, 1001}) {
    s.substeps = bad;
    const Result<void> r = validateSettings(s);
    ASSERT_FALSE(r) << bad;
    EXPECT_NE(r.error().find("substeps"), std::string::npos) << r.error();
    EXPECT_FALSE(Body::create(box(), s)) << bad;
  }
  s.substeps = 1000;
  EXPECT_TRUE(validateSettings(s));
}

// With fracture, forces and contacts off, a substep is exactly a step of dt/N, so the two runs agree
// to the bit (and with N = 1 the step is the one it always was; the golden traces check that too).
TEST(Substeps, AStepOfNSubstepsIsNStepsOfTheSubstep) {
  for (int rings : {1, 2}) {
    for (int n : {1, 3, 8}) {
      BodySettings a;
      a.iterations = 2;
      a.substeps = n;
      a.rotationMethod = RotationMethod::WarmQuaternion;
      a.linearDamping = 0.3;
      BodySettings b = a;
      b.substeps = 1;
      Body sub = Body::create(dumbbell(rings), a).value();
      Body small = Body::create(dumbbell(rings), b).value();
      demo::pinDumbbellPull(sub);
      demo::pinDumbbellPull(small);
      const double dt = 1.0 / 60;
      for (int k = 0; k < 10; ++k) {
        sub.step(dt);
        for (int j = 0; j < n; ++j) small.step(dt / n);
      }
      EXPECT_EQ(sub.stateHash(), small.stateHash()) << rings << " rings, " << n << " substeps";
      EXPECT_EQ(sub.lastStepStats().clustersMatched, static_cast<std::int64_t>(sub.clusters().count()) * 2 * n);
    }
  }
}

TEST(Substeps, FreeFlightKeepsMomentaAndGainsNoEnergy) {
  for (int n : {2, 10}) {
    BodySettings s;
    s.gravity.setZero();
    s.iterations = 1;
    s.substeps = n;
    Body body = Body::create(box(), s).value();
    spin(body, Vec3(3, 9, -5), Vec3(0.3, -0.2, 0.1));
    const Vec3 c0 = body.centreOfMass();
    const Vec3 l0 = body.angularMomentum(c0), p0 = body.linearMomentum();
    const double ke0 = body.kineticEnergy();
    double ke = ke0;
    for (int k = 0; k < 300; ++k) {
      body.step(1.0 / 60);
      EXPECT_LE(body.kineticEnergy() - ke, 1e-12 * ke0) << n << " substeps, step " << k;
      ke = body.kineticEnergy();
    }
    EXPECT_LE((body.linearMomentum() - p0).norm(), 1e-9 * p0.norm()) << n;
    EXPECT_LE((body.angularMomentum(body.centreOfMass()) - l0).norm(), 1e-3 * l0.norm()) << n;
    std::printf("[ substeps ] %d substeps, 5 s spin: |ΔP|/P = %.1e, |ΔL|/L = %.1e\n", n,
                (body.linearMomentum() - p0).norm() / p0.norm(),
                (body.angularMomentum(body.centreOfMass()) - l0).norm() / l0.norm());
  }
}

// A force acts over the whole step (each of its substeps), and a resting body's contacts carry its
// weight: the step's contact impulses (summed over the substeps) are M·g·dt.
TEST(Substeps, ForcesAndContactImpulsesAddUpOverTheStep) {
  for (int n : {1, 5}) {
    BodySettings s;
    s.gravity.setZero();
    s.substeps = n;
    s.iterations = 2;
    Body body = Body::create(box(), s).value();
    const Vec3 f(2, -1, 0.5), p0 = body.linearMomentum();
    for (int i = 0; i < body.particleCount(); ++i) body.addForce(i, f);
    body.step(1.0 / 60);
    const Vec3 expected = p0 + static_cast<double>(body.particleCount()) * f / 60.0;
    EXPECT_LE((body.linearMomentum() - expected).norm(), 1e-12 * expected.norm()) << n;
    body.step(1.0 / 60);  // and the force is gone after the step
    EXPECT_LE((body.linearMomentum() - expected).norm(), 1e-12 * expected.norm()) << n;
  }
  for (int n : {1, 4}) {
    BodySettings s;
    s.substeps = n;
    s.iterations = 3;
    s.linearDamping = 5;  // to settle
    Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
    start.translation() = Vec3(0, 0.2, 0);  // the box's lowest face on the floor y = 0
    Body body = Body::create(box(), s, start).value();
    std::vector<ParticleContact> floor(body.particleCount());
    for (int i = 0; i < body.particleCount(); ++i) floor[i].particle = i;
    double support = 0;
    for (int k = 0; k < 240; ++k) {
      body.step(1.0 / 60, floor, serialTaskSystem());
      support = 0;
      for (const Vec3& j : body.contactImpulses()) support += j.y();
    }
    const double weight = box()->totalMass * 9.81 / 60;
    EXPECT_NEAR(support, weight, 1e-6 * weight) << n << " substeps";
    EXPECT_LE(body.linearMomentum().norm(), 1e-6 * weight) << n;
    std::printf("[ substeps ] resting box, %d substeps: contact impulses %.9g N·s a step, M·g·dt %.9g\n", n, support, weight);
  }
}

// Body::step's hook between substeps: called after each substep in order with that substep's impulses,
// which add up to the step's contactImpulses(); the contacts it returns are the next substep's (a floor
// raised by it lifts the body); returning a different count freezes the body with an error naming it.
TEST(Substeps, TheHookGetsEachSubstepsImpulsesAndGivesTheNextContacts) {
  BodySettings s;
  s.substeps = 4;
  s.iterations = 3;
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  start.translation() = Vec3(0, 0.2, 0);  // the box's lowest face on the floor y = 0
  Body body = Body::create(box(), s, start).value();
  std::vector<ParticleContact> floor(body.particleCount()), next;
  for (int i = 0; i < body.particleCount(); ++i) floor[i].particle = i;
  std::vector<int> calls;
  std::vector<Vec3> sum;
  const Body::SubstepContacts same = [&](int k, std::span<const Vec3> j) {
    calls.push_back(k);
    if (sum.empty()) sum.assign(j.size(), Vec3::Zero());
    for (std::size_t c = 0; c < j.size(); ++c) sum[c] += j[c];
    return std::span<const ParticleContact>(floor);
  };
  for (int step = 0; step < 30; ++step) {
    calls.clear();
    sum.clear();
    ASSERT_TRUE(body.step(1.0 / 60, floor, same).ok());
    ASSERT_EQ(calls, (std::vector<int>{0, 1, 2, 3}));
    double total = 0;
    for (std::size_t c = 0; c < sum.size(); ++c) {
      EXPECT_EQ(sum[c], body.contactImpulses()[c]) << c;
      total += sum[c].y();
    }
    if (step == 29) {
      EXPECT_NEAR(total, box()->totalMass * 9.81 / 60, 1e-3 * box()->totalMass * 9.81 / 60);
    }
  }
  // A floor raised by 1 mm after each substep: the lowest particle ends on the last one, 3 mm up.
  const auto raised = [&](int k, std::span<const Vec3>) {
    next = floor;
    for (ParticleContact& c : next) c.point.y() = 0.001 * (k + 1);
    return std::span<const ParticleContact>(next);
  };
  ASSERT_TRUE(body.step(1.0 / 60, floor, raised).ok());
  double lowest = 1e300;
  for (const Vec3& x : body.positions()) lowest = std::min(lowest, x.y());
  EXPECT_NEAR(lowest, 0.003, 1e-6);
  const auto fewer = [&](int, std::span<const Vec3>) { return std::span<const ParticleContact>(floor).first(3); };
  const Result<void> r = body.step(1.0 / 60, floor, fewer);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("contacts of substep 2 are 3"), std::string::npos) << r.error();
  EXPECT_TRUE(body.isFrozen());
}

// A rigid motion of the rest shape is a solution of every pass: the body moves as a rigid body, and
// at rest it stays at rest, under gravity only falling.
TEST(Substeps, RigidMotionIsRecoveredAndRestStaysAtRest) {
  BodySettings s;
  s.gravity.setZero();
  s.substeps = 6;
  s.iterations = 1;
  {
    Body body = Body::create(box(), s).value();
    for (int k = 0; k < 60; ++k) body.step(1.0 / 60);
    for (int i = 0; i < body.particleCount(); ++i) {
      EXPECT_LE((body.positions()[i] - box()->mesh.rest[i]).norm(), 1e-12) << i;
      EXPECT_LE(body.velocities()[i].norm(), 1e-12) << i;
    }
  }
  {
    const Vec3 omega(0, 0, 2), v(0.5, 0, 0);  // 1 s: a turn of 2 rad about z through the centre of mass
    Body body = Body::create(box(), s).value();
    spin(body, omega, v);
    const Vec3 c0 = body.centreOfMass();
    for (int k = 0; k < 60; ++k) body.step(1.0 / 60);
    // Best rigid fit: the centre moved by v·t; the particles keep their distances to the centre of mass.
    EXPECT_LE((body.centreOfMass() - (c0 + v)).norm(), 1e-9);
    double worst = 0;
    for (int i = 0; i < body.particleCount(); ++i)
      for (int j = i + 1; j < body.particleCount(); j += 7) {
        const double now = (body.positions()[i] - body.positions()[j]).norm();
        const double rest = (box()->mesh.rest[i] - box()->mesh.rest[j]).norm();
        worst = std::max(worst, std::fabs(now - rest));
      }
    EXPECT_LE(worst, 1e-9);
  }
  {
    BodySettings g = s;
    g.gravity = Vec3(0, -9.81, 0);
    Body body = Body::create(box(), g).value();
    for (int k = 0; k < 30; ++k) body.step(1.0 / 60);
    const double t = 0.5, drop = 0.5 * 9.81 * t * t;
    for (int i = 0; i < body.particleCount(); ++i)
      EXPECT_NEAR(body.positions()[i].y(), box()->mesh.rest[i].y() - drop, 1e-2 * drop) << i;
    for (int i = 1; i < body.particleCount(); ++i)  // falling as one: no particle moves against another
      EXPECT_LE((body.positions()[i] - body.positions()[0] - (box()->mesh.rest[i] - box()->mesh.rest[0])).norm(), 1e-9);
  }
}

// Breaking with substeps is bit-identical on 1, 2 and 4 threads.
TEST(Substeps, BreakingIsBitIdenticalOnOneTwoAndFourThreads) {
  BodySettings s = demo::dumbbellPullSettings(1);
  s.substeps = 4;
  auto run = [&](TaskSystem& tasks) {
    Body body = Body::create(dumbbell(1), s).value();
    demo::pinDumbbellPull(body);
    for (int k = 0; k < 30; ++k) body.step(1.0 / 60, tasks);
    int groups = 0;
    body.particleGroupIds(&groups);
    EXPECT_GE(groups, 2);
    return body.stateHash();
  };
  const std::uint64_t serial = run(serialTaskSystem());
  for (int threads : {1, 2, 4}) {
    ThreadPoolTaskSystem pool(threads);
    EXPECT_EQ(run(pool), serial) << threads << " threads";
  }
}

// Mean drop (m) of the particles selected by `tip` over the second half of 90 steps at 60 Hz under
// gravity, the particles selected by `held` pinned; damped (1/s) to settle toward the static sag.
template <class Held, class Tip>
double sag(const std::shared_ptr<const BodyAsset>& asset, int substeps, int iterations, const Held& held, const Tip& tip) {
  BodySettings s;
  s.substeps = substeps;
  s.iterations = iterations;
  s.linearDamping = 5;
  Body body = Body::create(asset, s).value();
  const auto& rest = asset->mesh.rest;
  for (int i = 0; i < body.particleCount(); ++i)
    if (held(rest[i])) body.pin(i);
  double sum = 0;
  int count = 0;
  for (int k = 0; k < 90; ++k) {
    body.step(1.0 / 60);
    if (k < 45) continue;
    for (int i = 0; i < body.particleCount(); ++i)
      if (tip(rest[i])) {
        sum += rest[i].y() - body.positions()[i].y();
        ++count;
      }
  }
  return sum / count;
}

// The same number of passes per step spent as substeps holds the body stiffer: the pinned dumbbell's
// bottom ball and a cantilever beam's tip sag less than half as far, for 1 and 2 rings.
TEST(Substeps, NSubstepsOfOnePassAreStifferThanOneSubstepOfNPasses) {
  const auto top = [](const Vec3& r) { return demo::dumbbellRole(r) > 0; };
  const auto bottom = [](const Vec3& r) { return demo::dumbbellRole(r) < 0; };
  const auto clamped = [](const Vec3& r) { return r.x() < -0.3 + 1e-9; };
  const auto end = [](const Vec3& r) { return r.x() > 0.3 - 1e-9; };
  for (int rings : {1, 2}) {
    const auto beam = cook(makeBox(Vec3(0.6, 0.15, 0.15), Eigen::Vector3i(8, 2, 2)), rings);
    for (int n : {5, 10}) {
      const double passes = sag(dumbbell(rings), 1, n, top, bottom), substeps = sag(dumbbell(rings), n, 1, top, bottom);
      std::printf("[ substeps ] dumbbell %d-ring: %2d passes sag %.4g m, %2d substeps × 1 pass %.4g m\n", rings, n,
                  passes, n, substeps);
      EXPECT_GT(substeps, 0);
      EXPECT_LT(substeps, 0.5 * passes) << "dumbbell, " << rings << " rings, " << n;
      const double beamPasses = sag(beam, 1, n, clamped, end), beamSubsteps = sag(beam, n, 1, clamped, end);
      std::printf("[ substeps ] beam %d-ring: %2d passes tip sag %.4g m, %2d substeps × 1 pass %.4g m\n", rings, n,
                  beamPasses, n, beamSubsteps);
      EXPECT_LT(beamSubsteps, 0.5 * beamPasses) << "beam, " << rings << " rings, " << n;
    }
  }
}

}  // namespace
