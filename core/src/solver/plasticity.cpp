#include "plasticity.h"

#include <algorithm>
#include <cmath>

#include "body/body_state.h"
#include "shape_matching.h"
#include <Eigen/Eigenvalues>

namespace cleave {

void applyPlasticity(BodyState& s, const std::vector<Vec3>& rest, const PlasticitySettings& settings, double dt) {
  const int nc = s.clusters->count();
  if (static_cast<int>(s.plastic.size()) != nc) {
    s.plastic.resize(nc, Mat3::Identity());
    s.plasticStrain.resize(nc, 0.0);
  }
  const double rate = std::min(1.0, settings.flowRate * dt);
  if (!(rate > 0)) return;
  for (int c = 0; c < nc; ++c) {
    const int k0 = s.clusters->memberOffsets[c], k1 = s.clusters->memberOffsets[c + 1];
    if (k1 - k0 < 4 || !(s.clusterRest.mass[c] > 0)) continue;
    // Rest-space stretch directions: the eigenvectors of FᵀF (right singular vectors).
    const Mat3 f = clusterDeformation(*s.clusters, s.clusterRest, s.x, c);
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(f.transpose() * f);
    Vec3 sigma;
    for (int i = 0; i < 3; ++i) sigma[i] = std::sqrt(std::max(eig.eigenvalues()[i], 0.0));
    if (!(sigma.minCoeff() > 1e-6)) continue;  // flat or inverted: no meaningful flow
    const double strain = (sigma - Vec3::Ones()).norm();
    const double yieldNow = settings.yield + settings.hardening * s.plasticStrain[c];
    if (!(strain > yieldNow)) continue;
    const double phi = rate * (strain - yieldNow) / strain;
    Vec3 powered;
    for (int i = 0; i < 3; ++i) powered[i] = std::pow(sigma[i], phi);
    const Mat3& v = eig.eigenvectors();
    Mat3 next = v * powered.asDiagonal() * v.transpose() * s.plastic[c];
    const double det = next.determinant();
    if (!(det > 0)) continue;
    next /= std::cbrt(det);  // volume-preserving flow
    if ((next - Mat3::Identity()).norm() > settings.maxStrain) continue;
    s.plastic[c] = next;
    s.plasticStrain[c] += phi * strain;
    applyPlasticRestShape(*s.clusters, rest, c, next, s.clusterRest);
  }
}

}  // namespace cleave
