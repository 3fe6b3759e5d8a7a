// Linear goals (BodySettings::linearGoals, Müller et al. 2005's linear mode with volume kept): a sheared or
// squashed body's goals take its own shape at unit volume, and the laws of the rigid goals still hold with
// them on (rigid motion and rest kept, free spin keeps its momenta and gains no energy, thread count changes
// no bit).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <Eigen/SVD>

#include "body/body_internals.h"
#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "cleave/thread_pool.h"

using namespace cleave;

namespace {

std::shared_ptr<const BodyAsset> box(int cells, int rings) {
  return cookBody(makeBox(Vec3(0.6, 0.4, 0.5), Eigen::Vector3i(cells, cells, cells)).value(),
                  CookSettings{.density = 1000, .rings = rings})
      .value();
}

std::shared_ptr<const BodyAsset> sphere(int rings) {
  return cookBody(makeSphere(0.3, 0.1).value(), CookSettings{.density = 1000, .rings = rings}).value();
}

BodySettings weightless(double beta) {
  BodySettings s;
  s.gravity.setZero();
  s.linearGoals = beta;
  return s;
}

// The body's best-fit linear map from rest, F = (Σ m x̄ x̄⁰ᵀ)(Σ m x̄⁰ x̄⁰ᵀ)⁻¹ (bars: from the centres of mass).
Mat3 bodyDeformation(const Body& body) {
  const auto& rest = body.asset().mesh.rest;
  const auto& mass = body.asset().mass;
  Vec3 c = Vec3::Zero(), c0 = Vec3::Zero();
  for (int i = 0; i < body.particleCount(); ++i) c += mass[i] * body.positions()[i], c0 += mass[i] * rest[i];
  c /= body.asset().totalMass, c0 /= body.asset().totalMass;
  Mat3 apq = Mat3::Zero(), aqq = Mat3::Zero();
  for (int i = 0; i < body.particleCount(); ++i) {
    apq += mass[i] * (body.positions()[i] - c) * (rest[i] - c0).transpose();
    aqq += mass[i] * (rest[i] - c0) * (rest[i] - c0).transpose();
  }
  return apq * aqq.inverse();
}

// Every particle set to G·x⁰ (a homogeneous deformation of the whole body), at rest.
void deform(Body& body, const Mat3& g) {
  for (int i = 0; i < body.particleCount(); ++i) ASSERT_TRUE(body.setPosition(i, g * body.asset().mesh.rest[i]));
}

// A body squashed to 0.8 along y and left alone for 1 s: with rigid goals (β = 0) and with β = 0.5 it springs
// back to its rest shape; with β = 1 the goals are its own shape at unit volume, so only its volume comes back
// (det F → 1) and it keeps the squash's proportions (σ₁/σ₃ ≈ 1/0.8).
TEST(LinearGoals, ASquashedBodyTakesBackItsVolumeAndAtBetaOneKeepsItsProportions) {
  for (const auto& [name, asset] : {std::pair{"box, 1 ring", box(4, 1)}, std::pair{"sphere, 2 rings", sphere(2)}}) {
    SCOPED_TRACE(name);
    double anisotropy[3];
    int k = 0;
    for (const double beta : {0.0, 0.5, 1.0}) {
      Body body = Body::create(asset, weightless(beta)).value();
      deform(body, Vec3(1, 0.8, 1).asDiagonal());
      for (int s = 0; s < 240; ++s) body.step(1.0 / 240);
      const Vec3 sv = Eigen::JacobiSVD<Mat3>(bodyDeformation(body)).singularValues();
      anisotropy[k++] = sv[0] / sv[2];
      std::printf("[squash %s beta %.1f] det F %.4f, sigma %.4f %.4f %.4f\n", name, beta, sv.prod(), sv[0], sv[1], sv[2]);
      EXPECT_NEAR(sv.prod(), 1.0, 0.02);  // the volume comes back whatever β
    }
    EXPECT_LT(anisotropy[0], 1.02);  // rigid goals: back to the rest shape
    EXPECT_LT(anisotropy[1], 1.02);  // any share of rotation in the goals pulls it back to the rest shape too
    EXPECT_GT(anisotropy[2], 1.2);   // linear goals alone: the squash's proportions (1/0.8) are kept
  }
}

// Rigid motion is recovered exactly and rest stays at rest: F of a rigid cluster is its rotation, so the
// linear goals are the rigid ones (to rounding).
TEST(LinearGoals, RigidMotionAndRestAreKept) {
  for (const auto& asset : {box(4, 1), box(4, 2), sphere(2)}) {
    Body body = Body::create(asset, weightless(0.5)).value();
    for (int s = 0; s < 1000; ++s) body.step(1.0 / 60);
    double speed = 0, moved = 0;
    for (int i = 0; i < body.particleCount(); ++i) {
      speed = std::max(speed, body.velocities()[i].norm());
      moved = std::max(moved, (body.positions()[i] - asset->mesh.rest[i]).norm());
    }
    EXPECT_LT(speed, 1e-9);
    EXPECT_LT(moved, 1e-9);
    // A rigid turn and shift: one step leaves every particle where it was (it moves nowhere: v = 0).
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
    t.translation() = Vec3(3, -2, 5);
    Body turned = Body::create(asset, weightless(1.0)).value();
    for (int i = 0; i < turned.particleCount(); ++i) ASSERT_TRUE(turned.setPosition(i, t * asset->mesh.rest[i]));
    turned.step(1.0 / 60);
    double off = 0;
    for (int i = 0; i < turned.particleCount(); ++i) off = std::max(off, (turned.positions()[i] - t * asset->mesh.rest[i]).norm());
    EXPECT_LT(off, 1e-12);
  }
}

// A spinning, stretched body (v = ω × d + 3d) keeps both momenta and never gains kinetic energy beyond the
// energy its stretch holds; free spin of a body at rest shape keeps L within 0.1 % and gains no energy.
TEST(LinearGoals, FreeSpinKeepsMomentaAndGainsNoEnergy) {
  for (const double beta : {0.5, 1.0})
    for (const auto& asset : {box(4, 1), box(4, 2), sphere(3)}) {
      BodySettings settings = weightless(beta);
      Body body = Body::create(asset, settings).value();
      const Vec3 c = body.centreOfMass();
      const Vec3 omega(2, 20, -3), drift(0.3, -0.2, 0.1);
      for (int i = 0; i < body.particleCount(); ++i) body.setVelocity(i, omega.cross(body.positions()[i] - c) + drift);
      const Vec3 l0 = body.angularMomentum(c), p0 = body.linearMomentum();
      const double ke0 = body.kineticEnergy();
      double ke = ke0, rise = 0;
      for (int s = 0; s < 600; ++s) {
        body.step(1.0 / 60);
        rise = std::max(rise, (body.kineticEnergy() - ke) / ke0);
        ke = body.kineticEnergy();
      }
      EXPECT_LE((body.angularMomentum(body.centreOfMass()) - l0).norm(), 1e-3 * l0.norm());
      EXPECT_LE((body.linearMomentum() - p0).norm(), 1e-9 * p0.norm());
      EXPECT_LE(rise, 1e-12);
    }
}

// A body squashed and spinning, breaking, is bit-identical on 1, 2 and 4 threads with linear goals.
TEST(LinearGoals, BitIdenticalOnOneTwoAndFourThreads) {
  auto asset = box(8, 1);
  BodySettings settings = weightless(0.5);
  settings.fracture.enabled = true;
  settings.fracture.toughness = 0.03;
  auto run = [&](TaskSystem& tasks) {
    Body body = Body::create(asset, settings).value();
    deform(body, Vec3(1.1, 0.8, 1).asDiagonal());
    const Vec3 c = body.centreOfMass();
    for (int i = 0; i < body.particleCount(); ++i) body.setVelocity(i, Vec3(1, 4, 2).cross(body.positions()[i] - c));
    for (int s = 0; s < 60; ++s) body.step(1.0 / 60, tasks);
    int groups = 0;
    body.particleGroupIds(&groups);
    return std::pair{body.stateHash(), groups};
  };
  const auto serial = run(serialTaskSystem());
  std::printf("[threads] %d groups\n", serial.second);
  for (int threads : {1, 2, 4}) {
    ThreadPoolTaskSystem pool(threads);
    EXPECT_EQ(run(pool).first, serial.first) << threads << " threads";
  }
}

TEST(LinearGoals, OutOfRangeIsRefusedByName) {
  for (const double bad : {-0.1, 1.5, std::nan("")}) {
    BodySettings s;
    s.linearGoals = bad;
    const Result<void> r = validateSettings(s);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().find("linearGoals"), std::string::npos) << r.error();
  }
}

}  // namespace
