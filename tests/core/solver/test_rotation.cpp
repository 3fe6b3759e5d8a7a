// Rotation extraction (SVD reference, Newton polar, warm quaternion, warm Newton), principal stretch,
// pseudo-inverse.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "cleave/rotation.h"
#include "solver/rotation_batch.h"

namespace cleave {
namespace {

std::mt19937_64& rng() {
  static std::mt19937_64 engine(12345);
  return engine;
}

double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng()); }

// Uniformly distributed rotation: a normalised 4D Gaussian quaternion.
Mat3 randomRotation() {
  std::normal_distribution<double> n(0.0, 1.0);
  Quat q(n(rng()), n(rng()), n(rng()), n(rng()));
  q.normalize();
  return q.toRotationMatrix();
}

// Symmetric positive definite with eigenvalues in [lo, hi] along random axes.
Mat3 randomSpd(double lo, double hi) {
  const Mat3 Q = randomRotation();
  const Vec3 d(uniform(lo, hi), uniform(lo, hi), uniform(lo, hi));
  return Q * d.asDiagonal() * Q.transpose();
}

Mat3 uniformMatrix() {
  Mat3 A;
  for (int i = 0; i < 9; ++i) A.data()[i] = uniform(-1.0, 1.0);
  return A;
}

// Angle (rad) of R1ᵀ R2, well conditioned also near 0.
double rotationDistance(const Mat3& R1, const Mat3& R2) {
  const Mat3 D = R1.transpose() * R2;
  const Vec3 axisSin(D(2, 1) - D(1, 2), D(0, 2) - D(2, 0), D(1, 0) - D(0, 1));
  return std::atan2(0.5 * axisSin.norm(), 0.5 * (D.trace() - 1.0));
}

bool allFiniteSafe(const Mat3& A) {
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(A.data()[i])) return false;
  }
  return true;
}

void expectProperRotation(const Mat3& R, double tol = 1e-12) {
  ASSERT_TRUE(allFiniteSafe(R));
  EXPECT_NEAR(R.determinant(), 1.0, tol);
  EXPECT_LT((R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff(), tol);
}

Mat3 warmRotation(const Mat3& A, int iterations, const Quat& start = Quat::Identity()) {
  return rotationByWarmQuaternion(A, start, iterations).toRotationMatrix();
}

void expectUnitQuaternion(const Quat& q) {
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(std::isfinite(q.coeffs()[i]));
  EXPECT_NEAR(q.norm(), 1.0, 1e-12);
}

// ---------------------------------------------------------------- SVD path

TEST(RotationBySvd, Identity) {
  const Mat3 R = rotationBySvd(Mat3::Identity());
  expectProperRotation(R);
  EXPECT_LT((R - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(RotationBySvd, RandomRotationsAreReturnedUnchanged) {
  for (int k = 0; k < 1000; ++k) {
    const Mat3 R0 = randomRotation();
    const Mat3 R = rotationBySvd(R0);
    expectProperRotation(R);
    EXPECT_LT((R - R0).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(RotationBySvd, ShearRecoversRotationFactor) {
  for (int k = 0; k < 1000; ++k) {
    const Mat3 R0 = randomRotation();
    const Mat3 R = rotationBySvd(R0 * randomSpd(0.2, 3.0));
    expectProperRotation(R);
    EXPECT_LT((R - R0).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(RotationBySvd, ScaleInvariant) {
  for (double s : {1e-300, 1e-6, 1e6, 1e300}) {
    for (int k = 0; k < 100; ++k) {
      const Mat3 R0 = randomRotation();
      const Mat3 S = randomSpd(0.5, 2.0);
      const Mat3 R = rotationBySvd(R0 * S * s);
      expectProperRotation(R);
      EXPECT_LT((R - R0).cwiseAbs().maxCoeff(), 1e-12) << "scale " << s;
    }
  }
}

TEST(RotationBySvd, RankTwoIsExact) {
  for (int k = 0; k < 1000; ++k) {
    const Mat3 R0 = randomRotation();
    const Mat3 Q = randomRotation();  // planar in an arbitrary rest frame
    const Mat3 A = R0 * Q * Vec3(uniform(0.1, 2.0), uniform(0.1, 2.0), 0.0).asDiagonal() * Q.transpose();
    const Mat3 R = rotationBySvd(A);
    expectProperRotation(R);
    EXPECT_LT((R - R0).cwiseAbs().maxCoeff(), 1e-10);
  }
  // Axis aligned: R·diag(a, b, 0).
  const Mat3 R0 = randomRotation();
  EXPECT_LT((rotationBySvd(R0 * Vec3(2.0, 0.5, 0.0).asDiagonal()) - R0).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(RotationBySvd, RankOneMapsDominantDirection) {
  for (int k = 0; k < 1000; ++k) {
    const Mat3 R0 = randomRotation();
    const Mat3 R = rotationBySvd(R0 * Vec3(uniform(0.1, 3.0), 0.0, 0.0).asDiagonal());
    expectProperRotation(R);
    EXPECT_LT((R * Vec3::UnitX() - R0 * Vec3::UnitX()).norm(), 1e-12);
  }
}

TEST(RotationBySvd, ZeroAndNonFiniteGiveIdentity) {
  EXPECT_EQ(rotationBySvd(Mat3::Zero()), Mat3::Identity());
  Mat3 A = randomRotation();
  A(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(rotationBySvd(A), Mat3::Identity());
  A(1, 2) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(rotationBySvd(A), Mat3::Identity());
  A(1, 2) = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(rotationBySvd(A), Mat3::Identity());
  // Subnormal scale still gives a rotation.
  expectProperRotation(rotationBySvd(randomRotation() * 1e-310));
}

// |A − R|_F² of the result must not be beaten by nearby or random proper rotations.
void expectClosestProperRotation(const Mat3& A, const Mat3& R) {
  const double best = (A - R).squaredNorm();
  for (int k = 0; k < 200; ++k) {
    const Vec3 axis = Vec3(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)).normalized();
    const double angle = std::pow(10.0, uniform(-6.0, 0.0));
    const Mat3 nearby = Eigen::AngleAxisd(angle, axis).toRotationMatrix() * R;
    EXPECT_GE((A - nearby).squaredNorm(), best - 1e-12);
    EXPECT_GE((A - randomRotation()).squaredNorm(), best - 1e-12);
  }
}

TEST(RotationBySvd, InvertedGivesClosestProperRotation) {
  const Mat3 R0 = randomRotation();
  const Mat3 flips[] = {Vec3(1, 1, -1).asDiagonal(), Vec3(2, 1, -0.5).asDiagonal(), Vec3(-1, -1, -1).asDiagonal(),
                        Vec3(-3, 1, 1).asDiagonal()};
  for (const Mat3& D : flips) {
    const Mat3 A = R0 * D;
    const Mat3 R = rotationBySvd(A);
    expectProperRotation(R);
    expectClosestProperRotation(A, R);
  }
  // Inverted along the least stretched axis: the answer keeps R0 (flip of the smallest direction).
  EXPECT_LT((rotationBySvd(R0 * Vec3(2, 1, -0.5).asDiagonal()) - R0).cwiseAbs().maxCoeff(), 1e-12);
  for (int k = 0; k < 200; ++k) {
    Mat3 A = uniformMatrix();
    if (A.determinant() > 0) A.col(0) = -A.col(0);
    const Mat3 R = rotationBySvd(A);
    expectProperRotation(R);
    expectClosestProperRotation(A, R);
  }
}

// Uniform entries, random scales in 1e-300 … 1e300 and structured degenerate matrices.
Mat3 fuzzMatrix(int k) {
  Mat3 A = uniformMatrix();
  switch (k % 6) {
    case 0: break;
    case 1: A *= std::pow(10.0, uniform(-300.0, 300.0)); break;
    case 2: A.col(2) = 0.3 * A.col(0) - 0.7 * A.col(1); break;         // rank 2
    case 3: A = A.col(0) * A.row(1); break;                            // rank 1
    case 4: A.row(k % 3) *= 1e-12; break;                              // nearly planar
    default: A(k % 9 / 3, k % 3) *= 1e150; break;                      // one dominant entry
  }
  return A;
}

TEST(RotationBySvd, RandomMatricesAlwaysGiveRotations) {
  for (int k = 0; k < 10000; ++k) {
    const Mat3 A = fuzzMatrix(k);
    const Mat3 R = rotationBySvd(A);
    expectProperRotation(R);
    if (::testing::Test::HasFailure()) {
      ADD_FAILURE() << "input " << k << ":\n" << A;
      return;
    }
  }
}

// ---------------------------------------------------------------- Newton polar path

// Sum of `count` rotations within about `spread` rad of a random one (a crack vertex's parent: the
// sum of its clusters' rotations).
Mat3 rotationSum(int count, double spread) {
  const Mat3 base = randomRotation();
  Mat3 sum = Mat3::Zero();
  for (int k = 0; k < count; ++k) {
    const Vec3 axis = Vec3(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)).normalized();
    sum += base * Eigen::AngleAxisd(uniform(-spread, spread), axis).toRotationMatrix();
  }
  return sum;
}

bool sameMatrixBits(const Mat3& a, const Mat3& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 9) == 0; }

// Where it iterates, it must give the SVD's rotation to rounding: sums of rotations as the surface
// update meets them (up to 1.5 rad apart, i.e. far beyond a shape-matching step) and SPD × rotation
// with stretches up to 100:1.
TEST(RotationByNewtonPolar, AgreesWithSvdToRounding) {
  double worst = 0;
  for (double spread : {0.0, 0.01, 0.3, 1.0, 1.5})
    for (int k = 0; k < 2000; ++k) {
      const Mat3 A = rotationSum(1 + k % 12, spread);
      const Mat3 R = rotationByNewtonPolar(A);
      expectProperRotation(R, 1e-14);
      worst = std::max(worst, (R - rotationBySvd(A)).norm());
    }
  for (auto [lo, hi] : {std::pair{0.9, 1.1}, std::pair{0.5, 2.0}, std::pair{0.1, 10.0}})
    for (int k = 0; k < 2000; ++k) {
      const Mat3 A = randomRotation() * randomSpd(lo, hi);
      const Mat3 R = rotationByNewtonPolar(A);
      expectProperRotation(R, 1e-14);
      worst = std::max(worst, (R - rotationBySvd(A)).norm());
    }
  EXPECT_LT(worst, 1e-13);
  std::printf("[ rotation ] Newton polar vs SVD: worst Frobenius difference %.3g\n", worst);
}

// A rotation is its own polar factor: returned to rounding. Scaling A by a power of two changes
// nothing, bit for bit (A is divided by its largest entry first, exactly).
TEST(RotationByNewtonPolar, RotationsAndScaleInvariance) {
  for (int k = 0; k < 200; ++k) {
    const Mat3 R0 = randomRotation();
    EXPECT_LT((rotationByNewtonPolar(R0) - R0).cwiseAbs().maxCoeff(), 1e-15);
    const Mat3 A = rotationSum(8, 0.4);
    const Mat3 R = rotationByNewtonPolar(A);
    for (double s : {0x1p-900, 0x1p-20, 0x1p30, 0x1p900}) EXPECT_TRUE(sameMatrixBits(rotationByNewtonPolar(A * s), R));
  }
}

// Inputs where it does not iterate give the SVD's result bit for bit: det ≤ 0 (inverted or reflected),
// nearly singular, rank 1 and 2, zero and non-finite, and random matrices of both signs of det.
TEST(RotationByNewtonPolar, FallsBackToTheSvdBitForBit) {
  const Mat3 R0 = randomRotation();
  std::vector<Mat3> inputs = {Mat3::Zero(), R0 * Vec3(1, 1, -1).asDiagonal(), R0 * Vec3(2, 1, -0.5).asDiagonal(),
                              -Mat3::Identity(), R0 * Vec3(1, 1, 1e-7).asDiagonal(), R0 * Vec3(1, 0, 0).asDiagonal(),
                              R0 * Vec3(1, 0.5, 0).asDiagonal()};
  Mat3 nan = R0, inf = R0;
  nan(1, 2) = std::numeric_limits<double>::quiet_NaN();
  inf(0, 1) = -std::numeric_limits<double>::infinity();
  inputs.push_back(nan);
  inputs.push_back(inf);
  for (const Mat3& A : inputs) EXPECT_TRUE(sameMatrixBits(rotationByNewtonPolar(A), rotationBySvd(A))) << A;
  int inverted = 0;
  for (int k = 0; k < 10000; ++k) {
    const Mat3 A = fuzzMatrix(k);
    const Mat3 R = rotationByNewtonPolar(A);
    expectProperRotation(R);
    const Mat3 unit = A / A.cwiseAbs().maxCoeff();  // as the kernel scales it
    const Mat3::Scalar det = unit.col(0).dot(unit.col(1).cross(unit.col(2)));
    if (det <= 1e-6) {
      inverted += det <= 0;
      EXPECT_TRUE(sameMatrixBits(R, rotationBySvd(A))) << "input " << k;
    } else {
      EXPECT_LT((R - rotationBySvd(A)).norm(), 1e-9) << "input " << k;
    }
    if (::testing::Test::HasFailure()) {
      ADD_FAILURE() << "input " << k << ":\n" << A;
      return;
    }
  }
  EXPECT_GT(inverted, 1000);
}

// The batch gives each matrix's own result, whatever its neighbours.
TEST(RotationByNewtonPolar, BatchIsElementwise) {
  std::vector<Mat3> in;
  for (int k = 0; k < 64; ++k) in.push_back(k % 5 == 0 ? fuzzMatrix(k) : rotationSum(1 + k % 9, 0.5));
  std::vector<Mat3> out(in.size());
  rotationsByNewtonPolar(static_cast<int>(in.size()), in.data(), out.data());
  for (size_t k = 0; k < in.size(); ++k) EXPECT_TRUE(sameMatrixBits(out[k], rotationByNewtonPolar(in[k]))) << k;
}

// ---------------------------------------------------------------- warm quaternion path

TEST(RotationByWarmQuaternion, IdentityAndRotations) {
  expectProperRotation(warmRotation(Mat3::Identity(), 1));
  EXPECT_LT((warmRotation(Mat3::Identity(), 5) - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  int checked = 0;
  for (int k = 0; k < 1000; ++k) {
    const Mat3 R0 = randomRotation();
    const Mat3 R = warmRotation(R0, 50);
    expectProperRotation(R);
    // From identity, a target ≈180° away sits next to an unstable stationary point; only check
    // targets clearly inside that range.
    if (rotationDistance(Mat3::Identity(), R0) < 3.0) {
      EXPECT_LT(rotationDistance(R, R0), 1e-9);
      ++checked;
    }
  }
  EXPECT_GT(checked, 850);  // ~9% of uniform rotations are > 3 rad
}

// Worst disagreement with the SVD answer, from identity, over R within 2.5 rad and S with
// eigenvalues in [lo, hi].
double worstAgreement(double lo, double hi, int iterations) {
  double worst = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const Mat3 R0 = Eigen::AngleAxisd(uniform(0.0, 2.5), randomRotation().col(0)).toRotationMatrix();
    const Mat3 A = R0 * randomSpd(lo, hi);
    const Mat3 R = warmRotation(A, iterations);
    expectProperRotation(R);
    worst = std::fmax(worst, rotationDistance(R, rotationBySvd(A)));
  }
  return worst;
}

TEST(RotationByWarmQuaternion, AgreesWithSvdOnSpdTimesRotation) {
  // Linear convergence at rate ≤ σmax/(σ1+σ2+σ3): iterations needed grow with the anisotropy of S.
  const double nearIsotropic = worstAgreement(0.8, 1.25, 40);
  const double moderate = worstAgreement(0.5, 2.0, 80);
  const double strong = worstAgreement(0.3, 3.0, 150);
  std::printf("warm quaternion vs SVD from identity: S eig 0.8-1.25 / 40 it %.1e, 0.5-2 / 80 it %.1e, "
              "0.3-3 / 150 it %.1e rad\n", nearIsotropic, moderate, strong);
  EXPECT_LT(nearIsotropic, 1e-9);
  EXPECT_LT(moderate, 1e-9);
  EXPECT_LT(strong, 1e-9);
}

TEST(RotationByWarmQuaternion, ScaleInvariant) {
  for (double s : {1e-300, 1e-6, 1e6, 1e300}) {
    for (int k = 0; k < 100; ++k) {
      const Mat3 R0 = Eigen::AngleAxisd(uniform(0.0, 2.5), randomRotation().col(0)).toRotationMatrix();
      const Mat3 S = randomSpd(0.5, 2.0);
      const Mat3 R = warmRotation(R0 * S * s, 80);
      const Mat3 Ref = warmRotation(R0 * S, 80);
      expectProperRotation(R);
      EXPECT_LT(rotationDistance(R, R0), 1e-9) << "scale " << s;
      EXPECT_LT((R - Ref).cwiseAbs().maxCoeff(), 1e-12) << "scale " << s;
    }
  }
}

TEST(RotationByWarmQuaternion, WarmStartAccuracy) {
  // The answer moves by 0.1 rad; the warm start is the previous exact answer. Worst error after
  // 1, 2, 3 iterations for three classes of S (see the figures in rotation.h).
  struct Class {
    const char* name;
    double lo, hi;
    double bound[4];
  };
  const Class classes[] = {{"isotropic", 1.0, 1.0, {0, 0.035, 0.012, 0.004}},
                           {"eig 0.8-1.25", 0.8, 1.25, {0, 0.045, 0.019, 0.008}},
                           {"eig 0.5-2", 0.5, 2.0, {0, 0.067, 0.044, 0.029}}};
  for (const Class& c : classes) {
    double worst[4] = {0, 0, 0, 0};
    for (int k = 0; k < 2000; ++k) {
      const Mat3 Rprev = randomRotation();
      const Mat3 R0 = Eigen::AngleAxisd(0.1, randomRotation().col(0)).toRotationMatrix() * Rprev;
      const Mat3 S = c.lo == c.hi ? Mat3(uniform(0.5, 2.0) * Mat3::Identity()) : randomSpd(c.lo, c.hi);
      for (int it = 1; it <= 3; ++it) {
        const Mat3 R = warmRotation(R0 * S, it, Quat(Rprev));
        expectProperRotation(R);
        worst[it] = std::fmax(worst[it], rotationDistance(R, R0));
      }
    }
    std::printf("warm start, 0.1 rad change, S %-12s: 1 it %.2e, 2 it %.2e, 3 it %.2e rad\n", c.name, worst[1],
                worst[2], worst[3]);
    for (int it = 1; it <= 3; ++it) EXPECT_LT(worst[it], c.bound[it]) << c.name << ", " << it << " iterations";
  }
}

TEST(RotationByWarmQuaternion, SteadyRotationLag) {
  // Spinning at δ per step with k iterations per step, the lag settles at δ·ρᵏ/(1 − ρᵏ), ρ = 1/3
  // for isotropic S.
  const double delta = 0.01;
  for (int k = 1; k <= 3; ++k) {
    const double rho = std::pow(1.0 / 3.0, k);
    Quat q = Quat::Identity();
    double lag = 0.0;
    for (int step = 1; step <= 200; ++step) {
      const Mat3 R0 = Eigen::AngleAxisd(delta * step, Vec3(1, 2, 3).normalized()).toRotationMatrix();
      q = rotationByWarmQuaternion(1.7 * R0, q, k);
      if (step > 100) lag = std::fmax(lag, rotationDistance(q.toRotationMatrix(), R0));
    }
    EXPECT_NEAR(lag, delta * rho / (1.0 - rho), 0.05 * delta) << k << " iterations per step";
  }
}

TEST(RotationByWarmQuaternion, RankDeficient) {
  for (int k = 0; k < 500; ++k) {
    const Mat3 R0 = Eigen::AngleAxisd(uniform(0.0, 2.0), randomRotation().col(0)).toRotationMatrix();
    const Mat3 planar = R0 * Vec3(uniform(0.5, 2.0), uniform(0.5, 2.0), 0.0).asDiagonal();
    const Mat3 R2 = warmRotation(planar, 150);  // rate σ1/(σ1+σ2) ≤ 0.8
    expectProperRotation(R2);
    EXPECT_LT(rotationDistance(R2, R0), 1e-8);
    const Mat3 R1 = warmRotation(R0 * Vec3(uniform(0.5, 2.0), 0.0, 0.0).asDiagonal(), 60);
    expectProperRotation(R1);
    EXPECT_LT((R1 * Vec3::UnitX() - R0 * Vec3::UnitX()).norm(), 1e-8);
  }
}

TEST(RotationByWarmQuaternion, DegenerateInputsAndStarts) {
  const Quat start(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
  EXPECT_TRUE(rotationByWarmQuaternion(Mat3::Zero(), start, 10).isApprox(start, 1e-15));
  Mat3 bad = Mat3::Identity();
  bad(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(rotationByWarmQuaternion(bad, start, 10).isApprox(start, 1e-15));
  bad(0, 1) = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(rotationByWarmQuaternion(bad, start, 10).isApprox(start, 1e-15));
  // Unusable warm starts fall back to identity.
  const Mat3 R0 = Eigen::AngleAxisd(0.5, Vec3::UnitY()).toRotationMatrix();
  const Quat zero(0, 0, 0, 0);
  const Quat nan(std::numeric_limits<double>::quiet_NaN(), 0, 0, 0);
  for (const Quat& q : {zero, nan, Quat(1e-200, 0, 0, 0), Quat(3.0, 0, 0, 4.0)}) {
    const Quat r = rotationByWarmQuaternion(R0, q, 30);
    expectUnitQuaternion(r);
    EXPECT_LT(rotationDistance(r.toRotationMatrix(), R0), 1e-9);
  }
  // Zero iterations: the normalised warm start.
  expectUnitQuaternion(rotationByWarmQuaternion(R0, Quat(3.0, 0, 0, 4.0), 0));
  // Trace exactly zero at the start: 1e-9 keeps ω finite, result is still a rotation.
  expectUnitQuaternion(rotationByWarmQuaternion(Vec3(1, -1, 0).asDiagonal(), Quat::Identity(), 50));
}

TEST(RotationByWarmQuaternion, InvertedGivesProperRotation) {
  // Guarantee on inverted input: a proper rotation (a local maximiser of tr(RᵀA)), no NaN; not
  // necessarily the SVD answer. Its fit must be no worse than the warm start's.
  for (int k = 0; k < 1000; ++k) {
    Mat3 A = uniformMatrix();
    if (A.determinant() > 0) A.col(k % 3) = -A.col(k % 3);
    const Quat start(randomRotation());
    const Mat3 R = warmRotation(A, 50, start);
    expectProperRotation(R);
    EXPECT_LE((A - R).squaredNorm(), (A - start.toRotationMatrix()).squaredNorm() + 1e-12);
  }
  const Mat3 R0 = randomRotation();
  const Mat3 inverted = R0 * Vec3(2, 1, -0.5).asDiagonal();
  const Mat3 R = warmRotation(inverted, 50, Quat(R0));
  expectProperRotation(R);
  // Started at R0, the SVD answer here (a stationary point): stays there.
  EXPECT_LT(rotationDistance(R, rotationBySvd(inverted)), 1e-9);
  EXPECT_LT(rotationDistance(R, R0), 1e-9);
}

TEST(RotationByWarmQuaternion, RandomMatricesNeverNaN) {
  for (int k = 0; k < 10000; ++k) {
    const Mat3 A = fuzzMatrix(k);
    const Quat q = rotationByWarmQuaternion(A, Quat(randomRotation()), 1 + k % 40);
    expectUnitQuaternion(q);
    expectProperRotation(q.toRotationMatrix());
    if (::testing::Test::HasFailure()) {
      ADD_FAILURE() << "input " << k << ":\n" << A;
      return;
    }
  }
}

bool sameBits(const double* a, const double* b, int n) { return std::memcmp(a, b, sizeof(double) * n) == 0; }

// The solver extracts kRotationBatch rotations at a time: a matrix's result (quaternion and matrix)
// must not depend on its lane or its neighbours, including degenerate neighbours (zero, NaN, ∞,
// subnormal scale, unusable warm starts), and the matrix must be exactly Eigen's toRotationMatrix of
// the quaternion.
TEST(RotationByWarmQuaternion, BatchLanesAreIndependentBitForBit) {
  constexpr double kNan = std::numeric_limits<double>::quiet_NaN(), kInf = std::numeric_limits<double>::infinity();
  std::vector<Mat3> inputs;
  std::vector<Quat> starts;
  for (int k = 0; k < 40; ++k) {
    inputs.push_back(fuzzMatrix(k));
    starts.push_back(Quat(randomRotation()));
  }
  Mat3 nanA = randomRotation(), infA = randomRotation();
  nanA(1, 2) = kNan;
  infA(2, 0) = -kInf;
  for (const Mat3& a : {Mat3(Mat3::Zero()), nanA, infA, Mat3(randomRotation() * 1e-310), Mat3(randomRotation() * 1e300)}) {
    inputs.push_back(a);
    starts.push_back(Quat(randomRotation()));
  }
  for (const Quat& q : {Quat(0, 0, 0, 0), Quat(kNan, 0, 0, 0), Quat(1e-200, 0, 0, 0), Quat(3.0, 0, 0, 4.0)}) {
    inputs.push_back(randomSpd(0.5, 2.0) * randomRotation());
    starts.push_back(q);
  }
  const int n = static_cast<int>(inputs.size());
  std::vector<Quat> alone(starts);
  std::vector<Mat3> aloneR(n);
  for (int i = 0; i < n; ++i) warmQuaternionRotations(1, &inputs[i], &alone[i], &aloneR[i], 3);
  for (int i = 0; i < n; ++i) {
    const Mat3 fromQ = alone[i].toRotationMatrix();
    ASSERT_TRUE(sameBits(aloneR[i].data(), fromQ.data(), 9)) << "input " << i;
  }
  // Every input in every lane position, between different neighbours each time.
  for (int shift = 0; shift < kRotationBatch + 1; ++shift) {
    std::vector<Mat3> a(n);
    std::vector<Quat> q(n);
    std::vector<int> from(n);
    for (int j = 0; j < n; ++j) {
      from[j] = (j * 7 + shift) % n;
      a[j] = inputs[from[j]];
      q[j] = starts[from[j]];
    }
    std::vector<Mat3> r(n);
    warmQuaternionRotations(n, a.data(), q.data(), r.data(), 3);
    for (int j = 0; j < n; ++j) {
      ASSERT_TRUE(sameBits(q[j].coeffs().data(), alone[from[j]].coeffs().data(), 4)) << "input " << from[j] << " shift " << shift;
      ASSERT_TRUE(sameBits(r[j].data(), aloneR[from[j]].data(), 9)) << "input " << from[j] << " shift " << shift;
    }
  }
}

// The AVX-512 lanes (eight per register), the AVX lanes (four) and the SSE2 lanes (two) run the same
// IEEE operations per lane: the same bits for every input, degenerate ones included (each width the
// CPU has against SSE2).
TEST(RotationByWarmQuaternion, AllRegisterWidthsGiveTheSameBits) {
  if (rotationLaneWidth() < 4) GTEST_SKIP() << "this CPU or build has only the two-lane (SSE2) kernel";
  constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
  for (int width = 4; width <= rotationLaneWidth(); width *= 2) {
    for (int k = 0; k < 4000; k += kRotationBatch) {
      RotationLanes sse2;
      for (int l = 0; l < kRotationBatch; ++l) {
        Mat3 a = fuzzMatrix(k + l);
        if ((k + l) % 97 == 0) a(2, 1) = kNan;
        if ((k + l) % 89 == 0) a *= 1e-310;
        if ((k + l) % 13 == 5) a.setZero();  // unused lanes too
        // Unusable and non-unit warm starts too.
        const Quat q = (k + l) % 83 == 0   ? Quat(0, 0, 0, 0)
                       : (k + l) % 79 == 0 ? Quat(3, 0, 0, 4)
                                           : Quat(randomRotation());
        for (int e = 0; e < 9; ++e) sse2.a[e][l] = a.data()[e];
        const double c[4] = {q.w(), q.x(), q.y(), q.z()};
        for (int e = 0; e < 4; ++e) sse2.q[e][l] = c[e];
        for (int e = 0; e < 9; ++e) sse2.r[e][l] = 0.0;
      }
      RotationLanes wide = sse2;
      const int iterations = 1 + k % 5;
      solveRotationLanes(2, sse2, iterations);
      solveRotationLanes(width, wide, iterations);
      for (int l = 0; l < kRotationBatch; ++l)
        for (int e = 0; e < 9; ++e) {
          ASSERT_TRUE(sameBits(&sse2.r[e][l], &wide.r[e][l], 1)) << "width " << width << " input " << k + l;
          if (e < 4) {
            ASSERT_TRUE(sameBits(&sse2.q[e][l], &wide.q[e][l], 1)) << "width " << width << " input " << k + l;
          }
        }
    }
  }
}

// ---------------------------------------------------------------- warm Newton path (the default)

Mat3 newtonRotation(const Mat3& A, const Quat& start = Quat::Identity()) {
  return rotationByWarmNewton(A, start).toRotationMatrix();
}

// A = U diag(σ) Vᵀ with random U, V and σ in [lo, hi] at least `gap`·hi apart, det(A) of the given sign.
Mat3 randomDeformation(double lo, double hi, double gap, bool inverted) {
  Vec3 sigma;
  do {
    sigma = Vec3(uniform(lo, hi), uniform(lo, hi), uniform(lo, hi));
    std::sort(sigma.data(), sigma.data() + 3);
  } while (sigma[1] - sigma[0] < gap * hi || sigma[2] - sigma[1] < gap * hi);
  if (inverted) sigma[0] = -sigma[0];  // the least stretched direction reflected
  return randomRotation() * sigma.asDiagonal() * randomRotation().transpose();
}

TEST(RotationByWarmNewton, RecoversTheRotationOfKnownDeformations) {
  // A = R0·S, S symmetric positive definite: the rotation factor is R0. From a warm start (the
  // solver's case: within 0.2 rad) and from identity (within 3 rad).
  double worstWarm = 0.0, worstCold = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const Mat3 R0 = randomRotation();
    const Mat3 A = R0 * randomSpd(0.3, 3.0) * std::pow(10.0, uniform(-6.0, 6.0));
    const Mat3 near = Eigen::AngleAxisd(uniform(0.0, 0.2), randomRotation().col(0)).toRotationMatrix() * R0;
    const Mat3 Rw = newtonRotation(A, Quat(near));
    expectProperRotation(Rw);
    worstWarm = std::fmax(worstWarm, rotationDistance(Rw, R0));
    const Mat3 far = Eigen::AngleAxisd(uniform(0.0, 3.0), randomRotation().col(0)).toRotationMatrix() * R0;
    const Mat3 Rc = newtonRotation(A, Quat(far));
    expectProperRotation(Rc);
    worstCold = std::fmax(worstCold, rotationDistance(Rc, R0));
  }
  std::printf("warm Newton vs the known rotation: warm start %.1e, cold start %.1e rad\n", worstWarm, worstCold);
  EXPECT_LT(worstWarm, 1e-13);
  EXPECT_LT(worstCold, 1e-13);
}

TEST(RotationByWarmNewton, AgreesWithSvdOnGeneralAndInvertedMatrices) {
  // General A (also det < 0, i.e. a reflected element): the closest proper rotation, as the SVD.
  for (bool inverted : {false, true}) {
    double worst = 0.0;
    for (int k = 0; k < 3000; ++k) {
      const Mat3 A = randomDeformation(0.05, 2.0, 0.02, inverted);
      ASSERT_EQ(A.determinant() < 0, inverted);
      const Mat3 R = newtonRotation(A, Quat(randomRotation()));
      expectProperRotation(R);
      worst = std::fmax(worst, rotationDistance(R, rotationBySvd(A)));
    }
    std::printf("warm Newton vs SVD, %s: %.1e rad\n", inverted ? "det < 0" : "det > 0", worst);
    EXPECT_LT(worst, 1e-11) << (inverted ? "inverted" : "proper");
  }
}

TEST(RotationByWarmNewton, DegenerateMatrices) {
  for (int k = 0; k < 500; ++k) {
    const Mat3 R0 = randomRotation();
    const Quat start(randomRotation());
    // Rank 2 (a flattened cluster): unique, exact.
    const Mat3 planar = R0 * Vec3(uniform(0.5, 2.0), uniform(0.5, 2.0), 0.0).asDiagonal();
    const Mat3 R2 = newtonRotation(planar, start);
    expectProperRotation(R2);
    EXPECT_LT(rotationDistance(R2, R0), 1e-12);
    // Rank 1 (collinear): not unique; the dominant direction is matched.
    const Mat3 R1 = newtonRotation(R0 * Vec3(uniform(0.5, 2.0), 0.0, 0.0).asDiagonal(), start);
    expectProperRotation(R1);
    EXPECT_LT((R1 * Vec3::UnitX() - R0 * Vec3::UnitX()).norm(), 1e-12);
    // Reflection with tied σ2 = σ3 (not unique either): a proper rotation fitting as well as the SVD's.
    const Mat3 tied = R0 * Vec3(2.0, 1.0, -1.0).asDiagonal();
    const Mat3 Rt = newtonRotation(tied, start);
    expectProperRotation(Rt);
    EXPECT_NEAR((tied - Rt).squaredNorm(), (tied - rotationBySvd(tied)).squaredNorm(), 1e-9);
  }
  // Zero or non-finite A: the warm start, unchanged.
  const Quat start(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
  EXPECT_TRUE(rotationByWarmNewton(Mat3::Zero(), start).isApprox(start, 1e-15));
  Mat3 bad = Mat3::Identity();
  bad(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(rotationByWarmNewton(bad, start).isApprox(start, 1e-15));
  // Half a turn from the start, the start sits on a saddle: still the answer.
  const Mat3 half = Eigen::AngleAxisd(M_PI, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_LT(rotationDistance(newtonRotation(half * randomSpd(0.5, 2.0)), half), 1e-12);
}

TEST(RotationByWarmNewton, RandomMatricesNeverNaN) {
  for (int k = 0; k < 10000; ++k) {
    const Mat3 A = fuzzMatrix(k);
    const Quat q = rotationByWarmNewton(A, Quat(randomRotation()));
    expectUnitQuaternion(q);
    expectProperRotation(q.toRotationMatrix());
    // Never a worse fit than the SVD's answer (equal to rounding where that answer is unique).
    const double scale = A.cwiseAbs().maxCoeff();
    if (scale > 0) {
      const Mat3 a = A / scale;
      EXPECT_LE((a - q.toRotationMatrix()).squaredNorm(), (a - rotationBySvd(A)).squaredNorm() + 1e-9);
    }
    if (::testing::Test::HasFailure()) {
      ADD_FAILURE() << "input " << k << ":\n" << A;
      return;
    }
  }
}

// As for the warm quaternion: a lane's result depends on neither its lane, its neighbours nor the
// register width.
TEST(RotationByWarmNewton, LanesAndRegisterWidthsGiveTheSameBits) {
  constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
  const int n = 200;
  std::vector<Mat3> inputs(n);
  std::vector<Quat> starts(n);
  for (int k = 0; k < n; ++k) {
    inputs[k] = fuzzMatrix(k);
    if (k % 37 == 0) inputs[k](1, 1) = kNan;
    if (k % 41 == 0) inputs[k] = Vec3(2.0, 1.0, -1.0).asDiagonal();  // falls back to the SVD
    starts[k] = k % 43 == 0 ? Quat(0, 0, 0, 0) : Quat(randomRotation());
  }
  std::vector<Quat> alone(starts), batch(starts);
  std::vector<Mat3> aloneR(n), batchR(n);
  for (int k = 0; k < n; ++k) warmNewtonRotations(1, &inputs[k], &alone[k], &aloneR[k]);
  warmNewtonRotations(n, inputs.data(), batch.data(), batchR.data());
  for (int k = 0; k < n; ++k) {
    ASSERT_TRUE(sameBits(batch[k].coeffs().data(), alone[k].coeffs().data(), 4)) << "input " << k;
    ASSERT_TRUE(sameBits(batchR[k].data(), aloneR[k].data(), 9)) << "input " << k;
  }
  for (int width = 4; width <= rotationLaneWidth(); width *= 2)
    for (int k0 = 0; k0 + kRotationBatch <= n; k0 += kRotationBatch) {
      RotationLanes sse2;
      for (int l = 0; l < kRotationBatch; ++l) {
        for (int e = 0; e < 9; ++e) sse2.a[e][l] = inputs[k0 + l].data()[e];
        sse2.setStart(l, starts[k0 + l]);
      }
      RotationLanes wide = sse2;
      solveRotationLanesNewton(2, sse2);
      solveRotationLanesNewton(width, wide);
      for (int l = 0; l < kRotationBatch; ++l)
        for (int e = 0; e < 9; ++e) {
          ASSERT_TRUE(sameBits(&sse2.r[e][l], &wide.r[e][l], 1)) << "width " << width << " input " << k0 + l;
          if (e < 4) {
            ASSERT_TRUE(sameBits(&sse2.q[e][l], &wide.q[e][l], 1)) << "width " << width;
          }
        }
    }
}

TEST(ExtractRotation, DispatchesAndUpdatesWarmStart) {
  const Mat3 R0 = Eigen::AngleAxisd(1.0, Vec3(0, 1, 1).normalized()).toRotationMatrix();
  const Mat3 A = R0 * randomSpd(0.5, 2.0);
  Quat warm = Quat::Identity();
  const Mat3 Rs = extractRotation(A, RotationMethod::Svd, warm, 0);
  EXPECT_LT((Rs - R0).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(rotationDistance(warm.toRotationMatrix(), R0), 1e-12);
  EXPECT_NEAR(warm.norm(), 1.0, 1e-15);

  warm = Quat::Identity();
  const Mat3 Rq = extractRotation(A, RotationMethod::WarmQuaternion, warm, 40);
  EXPECT_LT(rotationDistance(Rq, R0), 1e-9);
  EXPECT_LT((warm.toRotationMatrix() - Rq).cwiseAbs().maxCoeff(), 1e-15);

  warm = Quat::Identity();
  const Mat3 Rn = extractRotation(A, RotationMethod::WarmNewton, warm, 1);  // the iterations are ignored
  EXPECT_LT(rotationDistance(Rn, R0), 1e-13);
  EXPECT_LT((warm.toRotationMatrix() - Rn).cwiseAbs().maxCoeff(), 1e-15);
}

// ---------------------------------------------------------------- stretch and pseudo-inverse

TEST(PrincipalStretch, RotatedDiagonal) {
  for (int k = 0; k < 100; ++k) {
    const Mat3 R = randomRotation();  // world rotation
    const Mat3 Q = randomRotation();  // rest frame
    const Mat3 F = R * Vec3(2.0, 1.0, 0.5).asDiagonal() * Q.transpose();
    const StretchInfo s = principalStretch(F);
    EXPECT_LT((s.singularValues - Vec3(2.0, 1.0, 0.5)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR(std::fabs(s.restDirection.dot(Q.col(0))), 1.0, 1e-12);
    EXPECT_NEAR(std::fabs(s.worldDirection.dot(R.col(0))), 1.0, 1e-12);
    EXPECT_LT((F * s.restDirection - 2.0 * s.worldDirection).norm(), 1e-12);
    Eigen::Index i = 0;
    s.restDirection.cwiseAbs().maxCoeff(&i);
    EXPECT_GT(s.restDirection[i], 0.0);
  }
}

TEST(PrincipalStretch, DegenerateInputs) {
  const StretchInfo z = principalStretch(Mat3::Zero());
  EXPECT_EQ(z.singularValues, Vec3::Zero());
  EXPECT_EQ(z.worldDirection, Vec3::UnitX());
  EXPECT_EQ(z.restDirection, Vec3::UnitX());
  Mat3 bad = Mat3::Identity();
  bad(2, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(principalStretch(bad).singularValues, Vec3::Zero());
  const Mat3 R = randomRotation();
  const StretchInfo big = principalStretch(R * Vec3(3e300, 1e300, 0.0).asDiagonal());
  EXPECT_NEAR(big.singularValues[0] / 3e300, 1.0, 1e-12);
  EXPECT_NEAR(big.singularValues[1] / 1e300, 1.0, 1e-12);
  EXPECT_NEAR(std::fabs(big.worldDirection.dot(R.col(0))), 1.0, 1e-12);
  const StretchInfo tiny = principalStretch(R * Vec3(3e-300, 0.0, 0.0).asDiagonal());
  EXPECT_NEAR(tiny.singularValues[0] / 3e-300, 1.0, 1e-12);
  EXPECT_EQ(tiny.singularValues[1], 0.0);
  for (int k = 0; k < 10000; ++k) {
    const StretchInfo s = principalStretch(fuzzMatrix(k));
    ASSERT_TRUE(std::isfinite(s.singularValues.sum()));
    ASSERT_GE(s.singularValues[0], s.singularValues[1]);
    ASSERT_GE(s.singularValues[1], s.singularValues[2]);
    ASSERT_GE(s.singularValues[2], 0.0);
    ASSERT_NEAR(s.worldDirection.norm(), 1.0, 1e-12);
    ASSERT_NEAR(s.restDirection.norm(), 1.0, 1e-12);
  }
}

TEST(PseudoInverseSymmetric, FullRankIsInverse) {
  for (int k = 0; k < 100; ++k) {
    const Mat3 S = randomSpd(0.1, 10.0);
    EXPECT_LT((pseudoInverseSymmetric(S, 1e-12) * S - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-10);
  }
}

TEST(PseudoInverseSymmetric, RankDeficient) {
  const Mat3 Q = randomRotation();
  const Mat3 S = Q * Vec3(4.0, 2.0, 0.0).asDiagonal() * Q.transpose();
  const Mat3 P = pseudoInverseSymmetric(S, 1e-9);
  const Mat3 expected = Q * Vec3(0.25, 0.5, 0.0).asDiagonal() * Q.transpose();
  EXPECT_LT((P - expected).cwiseAbs().maxCoeff(), 1e-12);
  // Moore–Penrose conditions.
  EXPECT_LT((S * P * S - S).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((P * S * P - P).cwiseAbs().maxCoeff(), 1e-12);
  // Rank 1 (collinear particles), and an eigenvalue just below the threshold is dropped.
  const Mat3 S1 = Q * Vec3(5.0, 0.0, 0.0).asDiagonal() * Q.transpose();
  EXPECT_LT((pseudoInverseSymmetric(S1, 1e-9) - Q * Vec3(0.2, 0, 0).asDiagonal() * Q.transpose())
                .cwiseAbs()
                .maxCoeff(),
            1e-12);
  const Mat3 Sthin = Q * Vec3(1.0, 1.0, 1e-10).asDiagonal() * Q.transpose();
  EXPECT_LT((pseudoInverseSymmetric(Sthin, 1e-8) - Q * Vec3(1, 1, 0).asDiagonal() * Q.transpose())
                .cwiseAbs()
                .maxCoeff(),
            1e-9);
}

TEST(PseudoInverseSymmetric, ZeroAndNonFinite) {
  EXPECT_EQ(pseudoInverseSymmetric(Mat3::Zero(), 1e-9), Mat3::Zero());
  Mat3 bad = Mat3::Identity();
  bad(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(pseudoInverseSymmetric(bad, 1e-9), Mat3::Zero());
  // Negative round-off eigenvalue is treated as zero, not inverted.
  const Mat3 neg = Vec3(1.0, 1.0, -1e-17).asDiagonal();
  EXPECT_LT((pseudoInverseSymmetric(neg, 1e-9) - Vec3(1, 1, 0).asDiagonal().toDenseMatrix()).cwiseAbs().maxCoeff(),
            1e-15);
}

}  // namespace
}  // namespace cleave
