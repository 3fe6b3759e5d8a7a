// A group's inverse inertia: the adjugate where the inertia is far from singular and the pseudo-inverse
// elsewhere give the pseudo-inverse of I = tr(S)·1 − S, on random particle clouds of many shapes and
// scales, and no spin about the axis of a line of particles.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "cleave/rotation.h"
#include "solver/group_motion.h"

using namespace cleave;

namespace {

// Σ m (x − c)(x − c)ᵀ of the particles about their centre of mass.
Mat3 secondMoment(const std::vector<Vec3>& x, const std::vector<double>& m) {
  Vec3 c = Vec3::Zero();
  double total = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    c += m[i] * x[i];
    total += m[i];
  }
  c /= total;
  Mat3 s = Mat3::Zero();
  for (size_t i = 0; i < x.size(); ++i) s += m[i] * (x[i] - c) * (x[i] - c).transpose();
  return s;
}

Mat3 reference(const Mat3& second) { return pseudoInverseSymmetric(second.trace() * Mat3::Identity() - second, 1e-12); }

// Largest entry of a − b over the largest entry of b.
double relativeGap(const Mat3& a, const Mat3& b) { return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff(); }

}  // namespace

// Clouds of 4–64 particles of random masses, stretched per axis by up to 1e3 (needles and plates) and
// scaled from 1e-40 to 1e40 m: the same inverse as the eigen-solver's pseudo-inverse, to rounding, and
// an inverse of I where all three eigenvalues count.
TEST(GroupMotion, InertiaInverseIsThePseudoInverseOnCloudsOfManyShapesAndScales) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(-1, 1), massOf(0.1, 10), exponent(-3, 0);
  int checked = 0;
  for (const double scale : {1e-40, 1e-3, 1.0, 7.5, 1e3, 1e40}) {
    for (int cloud = 0; cloud < 200; ++cloud) {
      const int n = 4 + cloud % 61;
      const Vec3 axes(1, std::pow(10.0, exponent(rng)), std::pow(10.0, exponent(rng)));
      const Mat3 turn = Quat(Eigen::Vector4d(unit(rng), unit(rng), unit(rng), unit(rng)).normalized()).toRotationMatrix();
      std::vector<Vec3> x(n);
      std::vector<double> m(n);
      for (int i = 0; i < n; ++i) {
        x[i] = scale * (turn * Vec3(unit(rng), unit(rng), unit(rng)).cwiseProduct(axes) + Vec3(3, -2, 5));
        m[i] = massOf(rng);
      }
      const Mat3 s = secondMoment(x, m);
      const Mat3 inverse = inertiaInverse(s);
      EXPECT_LT(relativeGap(inverse, reference(s)), 1e-9) << "scale " << scale << ", cloud " << cloud;
      const Mat3 inertia = s.trace() * Mat3::Identity() - s;
      EXPECT_LT((inverse * inertia - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-9) << "scale " << scale;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 1200);
}

// One particle has no inertia (zero inverse); a line of particles has none about the line: no spin
// about it (I⁻¹ maps the axis to zero), at any scale and turned any way.
TEST(GroupMotion, InertiaInverseGivesNoSpinAboutALineOfParticles) {
  EXPECT_EQ(inertiaInverse(Mat3::Zero()), Mat3::Zero());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(-1, 1);
  for (const double scale : {1e-30, 1e-2, 1.0, 1e30}) {
    for (int k = 0; k < 50; ++k) {
      const Vec3 axis = Vec3(unit(rng), unit(rng), unit(rng)).normalized();
      std::vector<Vec3> x;
      std::vector<double> m;
      for (int i = 0; i < 2 + k % 5; ++i) {
        x.push_back(scale * (Vec3(1, 2, 3) + unit(rng) * axis));
        m.push_back(1 + i);
      }
      const Mat3 s = secondMoment(x, m);
      const Mat3 inverse = inertiaInverse(s);
      EXPECT_LT((inverse * axis).norm(), 1e-6 * inverse.norm()) << "scale " << scale;
      EXPECT_LT(relativeGap(inverse, reference(s)), 1e-9) << "scale " << scale;
      // About the axes across the line it still spins: I⁻¹ I = 1 there.
      const Vec3 across = axis.unitOrthogonal();
      const Mat3 inertia = s.trace() * Mat3::Identity() - s;
      EXPECT_NEAR((inverse * (inertia * across) - across).norm(), 0, 1e-9);
    }
  }
}
