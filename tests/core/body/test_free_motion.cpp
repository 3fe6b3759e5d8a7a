// Free motion: a body in free flight (no gravity, contacts, pins or damping) keeps its linear and angular
// momentum and gains no kinetic energy, whatever the rotation method and source, iteration count and
// time step; gravity, forces, damping and pins change the momenta as they should, and the step stays
// bit-identical on 1, 2 and 4 threads.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "cleave/thread_pool.h"

using namespace cleave;

namespace {

constexpr double kMomentumTolerance = 1e-3;  // |ΔL|/|L| after the run (the 0.1 %)
constexpr double kLinearTolerance = 1e-9;    // |ΔP|/|P|
constexpr double kEnergyRounding = 1e-12;    // a step may raise the kinetic energy by this × KE₀ (rounding)
const Vec3 kDrift(0.3, -0.2, 0.1);           // m/s: a translation with the spin, so P ≠ 0

std::shared_ptr<const BodyAsset> cook(Result<TetMesh> mesh, int rings) {
  return cookBody(std::move(mesh).value(), CookSettings{.density = 1000, .rings = rings}).value();
}

// A 0.6 m box as in the issue, 2 cells a side (27 particles, so the whole matrix runs in seconds), 1 ring.
const std::shared_ptr<const BodyAsset>& box() {
  static const auto a = cook(makeBox(Vec3(0.6, 0.6, 0.6), Eigen::Vector3i(2, 2, 2)), 1);
  return a;
}

// Principal axes of the body at rest (columns, ascending moments), and a skew axis.
std::vector<Vec3> spinAxes(const BodyAsset& a) {
  Vec3 c = Vec3::Zero();
  for (int i = 0; i < a.mesh.vertexCount(); ++i) c += a.mass[i] * a.mesh.rest[i];
  c /= a.totalMass;
  Mat3 inertia = Mat3::Zero();
  for (int i = 0; i < a.mesh.vertexCount(); ++i) {
    const Vec3 d = a.mesh.rest[i] - c;
    inertia += a.mass[i] * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(inertia);
  return {eig.eigenvectors().col(0), eig.eigenvectors().col(1), eig.eigenvectors().col(2),
          Vec3(1, 2, 3).normalized()};
}

struct SpinResult {
  double angular = 0;         // |L − L₀| / |L₀| at the end
  double linear = 0;          // |P − P₀| / |P₀| at the end
  double energyRise = 0;      // largest rise of the kinetic energy in one step, / KE₀
  double energyEnd = 0;       // KE / KE₀ at the end
};

// Spins the body at rest shape with v = ω × (x − c) + kDrift and steps it for `seconds`.
SpinResult spin(const std::shared_ptr<const BodyAsset>& asset, BodySettings settings, const Vec3& omega, double dt,
                double seconds) {
  settings.gravity.setZero();
  Body body = Body::create(asset, settings).value();
  const Vec3 c0 = body.centreOfMass();
  for (int i = 0; i < body.particleCount(); ++i) body.setVelocity(i, omega.cross(body.positions()[i] - c0) + kDrift);
  const Vec3 l0 = body.angularMomentum(c0);
  const Vec3 p0 = body.linearMomentum();
  const double ke0 = body.kineticEnergy();
  SpinResult r;
  double ke = ke0;
  const int steps = static_cast<int>(std::lround(seconds / dt));
  for (int k = 0; k < steps; ++k) {
    body.step(dt);
    const double next = body.kineticEnergy();
    r.energyRise = std::max(r.energyRise, (next - ke) / ke0);
    ke = next;
  }
  r.angular = (body.angularMomentum(body.centreOfMass()) - l0).norm() / l0.norm();
  r.linear = (body.linearMomentum() - p0).norm() / p0.norm();
  r.energyEnd = ke / ke0;
  return r;
}

void expectKept(const SpinResult& r, const std::string& where) {
  EXPECT_LE(r.angular, kMomentumTolerance) << where;
  EXPECT_LE(r.linear, kLinearTolerance) << where;
  EXPECT_LE(r.energyRise, kEnergyRounding) << where;
}

std::string label(RotationMethod m, RotationSource s) {
  return std::string(m == RotationMethod::Svd ? "svd" : m == RotationMethod::WarmQuaternion ? "warm" : "newton") +
         (s == RotationSource::Apq ? "_apq" : "_F");
}

struct MatrixCase {
  RotationMethod method;
  RotationSource source;
  int iterations;
  double dt;
  double seconds;  // simulated time (see matrix())
};

void PrintTo(const MatrixCase& m, std::ostream* os) {
  *os << label(m.method, m.source) << ", " << m.iterations << " iterations, 1/" << std::lround(1 / m.dt) << " s, "
      << m.seconds << " s";
}

class FreeSpin : public ::testing::TestWithParam<MatrixCase> {};

// Acceptance 1 of issue 25: ω = 2 and 20 rad/s about each principal axis and a skew axis.
TEST_P(FreeSpin, KeepsMomentaAndGainsNoEnergy) {
  const MatrixCase& m = GetParam();
  BodySettings settings;
  settings.rotationMethod = m.method;
  settings.rotationSource = m.source;
  settings.iterations = m.iterations;
  const std::vector<Vec3> axes = spinAxes(*box());
  double worstL = 0, worstP = 0, worstRise = 0, lowestEnergy = 1;
  for (double w : {2.0, 20.0})
    for (int a = 0; a < 4; ++a) {
      const SpinResult r = spin(box(), settings, w * axes[a], m.dt, m.seconds);
      expectKept(r, "ω = " + std::to_string(w) + " rad/s about axis " + std::to_string(a));
      worstL = std::max(worstL, r.angular);
      worstP = std::max(worstP, r.linear);
      worstRise = std::max(worstRise, r.energyRise);
      lowestEnergy = std::min(lowestEnergy, r.energyEnd);
    }
  std::printf("[ free spin ] %s, %d it, 1/%.0f s, %.0f s: |ΔL|/L ≤ %.1e, |ΔP|/P ≤ %.1e, KE rise ≤ %.1e, KE end ≥ %.6f\n",
              label(m.method, m.source).c_str(), m.iterations, 1 / m.dt, m.seconds, worstL, worstP, worstRise,
              lowestEnergy);
}

// 10 s wherever that costs under a few seconds. The Jacobi SVD is the costly method: its cases at
// 240 Hz or 30 iterations run 1 s, and at both 0.25 s; the warm quaternion's and warm Newton's at both 2.5 s.
std::vector<MatrixCase> matrix() {
  std::vector<MatrixCase> cases;
  for (RotationMethod method : {RotationMethod::Svd, RotationMethod::WarmQuaternion, RotationMethod::WarmNewton})
    for (RotationSource source : {RotationSource::Apq, RotationSource::DeformationGradient})
      for (int iterations : {1, 10, 30})
        for (double dt : {1.0 / 60, 1.0 / 240}) {
          const bool costly = iterations == 30 || dt < 1.0 / 60;
          double seconds = 10;
          if (iterations == 30 && dt < 1.0 / 60) seconds = method == RotationMethod::Svd ? 0.25 : 2.5;
          else if (costly && method == RotationMethod::Svd) seconds = 1;
          cases.push_back({method, source, iterations, dt, seconds});
        }
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Matrix, FreeSpin, ::testing::ValuesIn(matrix()), [](const auto& param) {
  const MatrixCase& m = param.param;
  return label(m.method, m.source) + "_" + std::to_string(m.iterations) + "it_" +
         std::to_string(static_cast<int>(std::lround(1 / m.dt))) + "hz";
});

// Not tuned to the box: a sphere, a capsule (a symmetric top: about the skew axis it precesses) and a
// 2-ring box, each method and source, 10 s at 60 Hz (10 iterations; the costly SVD 1).
TEST(FreeSpin, OtherShapesKeepMomentaAndGainNoEnergy) {
  struct Shape {
    const char* name;
    std::shared_ptr<const BodyAsset> asset;
  };
  const Shape shapes[] = {{"sphere", cook(makeSphere(0.3, 0.15), 1)},
                          {"capsule", cook(makeCapsule(0.15, 0.4, 0.1), 1)},
                          {"box, 2 rings", cook(makeBox(Vec3(0.6, 0.4, 0.3), Eigen::Vector3i(3, 2, 2)), 2)}};
  for (const Shape& shape : shapes) {
    const std::vector<Vec3> axes = spinAxes(*shape.asset);
    for (RotationMethod method : {RotationMethod::Svd, RotationMethod::WarmQuaternion, RotationMethod::WarmNewton})
      for (RotationSource source : {RotationSource::Apq, RotationSource::DeformationGradient}) {
        BodySettings settings;
        settings.rotationMethod = method;
        settings.rotationSource = source;
        settings.iterations = method == RotationMethod::Svd ? 1 : 10;
        double worstL = 0;
        for (double w : {2.0, 20.0})
          for (int a : {0, 3}) {
            const SpinResult r = spin(shape.asset, settings, w * axes[a], 1.0 / 60, 10.0);
            expectKept(r, std::string(shape.name) + ", " + label(method, source) + ", ω = " + std::to_string(w) +
                              " rad/s about axis " + std::to_string(a));
            worstL = std::max(worstL, r.angular);
          }
        std::printf("[ free spin ] %s, %s: |ΔL|/L ≤ %.1e\n", shape.name, label(method, source).c_str(), worstL);
      }
  }
}

// Legitimate changes stay: uniform gravity leaves L about the centre of mass and adds M·g·t to P; a
// force couple for one step adds its torque·h to L; damping scales both momenta by exp(−d·t).
TEST(FreeSpin, GravityForcesAndDampingChangeTheMomentaAsTheyShould) {
  const Vec3 omega = 20 * spinAxes(*box())[3];
  const double dt = 1.0 / 60;
  BodySettings settings;
  settings.rotationMethod = RotationMethod::WarmQuaternion;
  const Vec3 gravity(0, -9.81, 0);
  settings.gravity = gravity;
  auto start = [&](const BodySettings& s) {
    Body body = Body::create(box(), s).value();
    const Vec3 c = body.centreOfMass();
    for (int i = 0; i < body.particleCount(); ++i) body.setVelocity(i, omega.cross(body.positions()[i] - c) + kDrift);
    return body;
  };
  {
    Body body = start(settings);
    const Vec3 l0 = body.angularMomentum(body.centreOfMass());
    const Vec3 p0 = body.linearMomentum();
    for (int k = 0; k < 600; ++k) body.step(dt);
    const Vec3 expectedP = p0 + body.totalMass() * gravity * 10.0;
    EXPECT_LE((body.linearMomentum() - expectedP).norm(), kLinearTolerance * expectedP.norm());
    EXPECT_LE((body.angularMomentum(body.centreOfMass()) - l0).norm(), kMomentumTolerance * l0.norm());
  }
  {
    // A couple ±f at two particles: no net force, torque (x_a − x_b) × f for one step.
    BodySettings free = settings;
    free.gravity.setZero();
    Body body = start(free);
    for (int k = 0; k < 30; ++k) body.step(dt);
    const int a = 0, b = body.particleCount() - 1;
    const Vec3 f(0, 0, 50);
    const Vec3 l0 = body.angularMomentum(body.centreOfMass());
    const Vec3 torque = (body.positions()[a] - body.positions()[b]).cross(f);
    body.addForce(a, f);
    body.addForce(b, -f);
    body.step(dt);
    const Vec3 expected = l0 + torque * dt;
    EXPECT_LE((body.angularMomentum(body.centreOfMass()) - expected).norm(), 1e-9 * expected.norm());
  }
  {
    BodySettings damped = settings;
    damped.gravity.setZero();
    damped.linearDamping = 0.5;
    Body body = start(damped);
    const Vec3 l0 = body.angularMomentum(body.centreOfMass());
    const Vec3 p0 = body.linearMomentum();
    for (int k = 0; k < 600; ++k) body.step(dt);
    const double decay = std::exp(-0.5 * 10.0);
    EXPECT_LE((body.linearMomentum() - decay * p0).norm(), kLinearTolerance * decay * p0.norm());
    EXPECT_LE((body.angularMomentum(body.centreOfMass()) - decay * l0).norm(), kMomentumTolerance * decay * l0.norm());
  }
}

// A pin holds its group: the spin about a pinned particle is the pin's business, not restored.
TEST(FreeSpin, APinnedBodyIsNotSpunUp) {
  BodySettings settings;
  settings.gravity.setZero();
  Body body = Body::create(box(), settings).value();
  const Vec3 c = body.centreOfMass();
  for (int i = 0; i < body.particleCount(); ++i) body.setVelocity(i, Vec3(0, 0, 5).cross(body.positions()[i] - c));
  body.pin(0);
  const double l0 = body.angularMomentum(c).norm();
  for (int k = 0; k < 120; ++k) body.step(1.0 / 60);
  EXPECT_LT(body.angularMomentum(body.centreOfMass()).norm(), 0.5 * l0);  // the pin stops the spin
  EXPECT_EQ(body.velocities()[0], Vec3::Zero());
}

// Spinning, exploding and breaking into several free groups: both momenta kept to rounding; every
// step's group sums run in a fixed order, so 1, 2 and 4 threads and a repeated run give the same bits.
TEST(FreeSpin, BreakingSpinIsBitIdenticalOnOneTwoAndFourThreadsAndKeepsMomenta) {
  auto asset = cook(makeBox(Vec3(1.2, 0.6, 0.6), Eigen::Vector3i(8, 4, 4)), 1);
  BodySettings settings;
  settings.gravity.setZero();
  settings.rotationMethod = RotationMethod::WarmQuaternion;
  settings.iterations = 3;
  settings.stiffness = 0.5;
  settings.fracture.enabled = true;
  settings.fracture.toughness = 0.05;
  struct Run {
    std::uint64_t hash;
    int groups;
    double angular, linear;
  };
  auto run = [&](TaskSystem& tasks) {
    Body body = Body::create(asset, settings).value();
    const Vec3 c = body.centreOfMass();
    for (int i = 0; i < body.particleCount(); ++i) {
      const Vec3 d = body.positions()[i] - c;
      body.setVelocity(i, Vec3(1, 4, 2).cross(d) + 3 * d + kDrift);
    }
    const Vec3 l0 = body.angularMomentum(c);
    const Vec3 p0 = body.linearMomentum();
    for (int k = 0; k < 60; ++k) body.step(1.0 / 60, tasks);
    int groups = 0;
    body.particleGroupIds(&groups);
    return Run{body.stateHash(), groups, (body.angularMomentum(body.centreOfMass()) - l0).norm() / l0.norm(),
               (body.linearMomentum() - p0).norm() / p0.norm()};
  };
  const Run serial = run(serialTaskSystem());
  const Run again = run(serialTaskSystem());
  EXPECT_EQ(again.hash, serial.hash);
  EXPECT_GT(serial.groups, 1);
  EXPECT_LE(serial.angular, kLinearTolerance);
  EXPECT_LE(serial.linear, kLinearTolerance);
  std::printf("[ breaking spin ] %d groups, |ΔL|/L = %.1e, |ΔP|/P = %.1e\n", serial.groups, serial.angular,
              serial.linear);
  for (int threads : {1, 2, 4}) {
    ThreadPoolTaskSystem pool(threads);
    EXPECT_EQ(run(pool).hash, serial.hash) << threads << " threads";
  }
}

}  // namespace
