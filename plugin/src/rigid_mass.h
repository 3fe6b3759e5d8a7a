// Rigid mass properties of a set of particles: the one place the plugin computes a fragment's,
// debris piece's or proxy region's mass, centre, inertia, principal frame and ω = I⁻¹L.
#pragma once

#include <algorithm>
#include <span>

#include <Eigen/Eigenvalues>

#include "cleave/types.h"

namespace cleave::bullet {

struct RigidMass {
  double mass = 0;                   // kg
  Vec3 centre = Vec3::Zero();        // m
  Mat3 inertia = Mat3::Zero();       // kg·m², about the centre
};

// I = Σ m (|x − o|² 1 − (x − o)(x − o)ᵀ) about o over `particles` (any range of particle indices).
template <class Particles>
Mat3 inertiaAbout(const Particles& particles, std::span<const Vec3> x, std::span<const double> m, const Vec3& o) {
  Mat3 inertia = Mat3::Zero();
  for (const int i : particles) {
    const Vec3 d = x[i] - o;
    inertia.noalias() += m[i] * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
  }
  return inertia;
}

// M = Σ m, c = Σ m x / M (M = 0: c = Σ m x) and the inertia about c, summed in the range's order.
template <class Particles>
RigidMass rigidMassOf(const Particles& particles, std::span<const Vec3> x, std::span<const double> m) {
  RigidMass r;
  for (const int i : particles) {
    r.mass += m[i];
    r.centre += m[i] * x[i];
  }
  r.centre /= r.mass > 0 ? r.mass : 1.0;
  r.inertia = inertiaAbout(particles, x, m, r.centre);
  return r;
}

// Principal axes of a symmetric inertia tensor as a proper rotation (eigenvalues ascending); the
// identity if the decomposition is not finite.
inline Mat3 principalFrame(const Mat3& inertia) {
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(inertia);
  Mat3 frame = eig.eigenvectors();
  if (!isFinite(frame)) return Mat3::Identity();
  if (frame.determinant() < 0) frame.col(2) = -frame.col(2);
  return frame;
}

// The inertia's diagonal in `frame` (the moments Bullet takes), floored to a 1 mm radius of gyration
// and 1 % of the largest moment so that collinear or two-particle sets stay invertible.
inline Vec3 principalMoments(const Mat3& inertia, const Mat3& frame, double mass) {
  const Vec3 moments = (frame.transpose() * inertia * frame).diagonal();
  return moments.cwiseMax(std::max(1e-2 * moments.maxCoeff(), 1e-6 * mass));
}

// ω = I⁻¹·L with I diagonal (`moments`) in `frame`.
inline Vec3 angularVelocity(const Mat3& frame, const Vec3& moments, const Vec3& angularMomentum) {
  return frame * (frame.transpose() * angularMomentum).cwiseQuotient(moments);
}

}  // namespace cleave::bullet
