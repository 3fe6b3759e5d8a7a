#include "plasticity.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "shape_matching.h"

namespace cleave {

void applyPlasticity(const Clusters& clusters, const std::vector<Vec3>& rest, const std::vector<Vec3>& x,
                     const PlasticitySettings& settings, double dt, ClusterRest& clusterRest,
                     std::vector<Mat3>& plastic, std::vector<double>& plasticStrain) {
  const int nc = clusters.count();
  if (static_cast<int>(plastic.size()) != nc) {
    plastic.resize(nc, Mat3::Identity());
    plasticStrain.resize(nc, 0.0);
  }
  const double rate = std::min(1.0, settings.flowRate * dt);
  if (!(rate > 0)) return;
  for (int c = 0; c < nc; ++c) {
    const int k0 = clusters.memberOffsets[c], k1 = clusters.memberOffsets[c + 1];
    if (k1 - k0 < 4 || !(clusterRest.mass[c] > 0)) continue;
    // Rest-space stretch directions: the eigenvectors of FᵀF (right singular vectors).
    const Mat3 f = clusterDeformation(clusters, clusterRest, x, c);
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(f.transpose() * f);
    Vec3 sigma;
    for (int i = 0; i < 3; ++i) sigma[i] = std::sqrt(std::max(eig.eigenvalues()[i], 0.0));
    if (!(sigma.minCoeff() > 1e-6)) continue;  // flat or inverted: no meaningful flow
    const double strain = (sigma - Vec3::Ones()).norm();
    const double yieldNow = settings.yield + settings.hardening * plasticStrain[c];
    if (!(strain > yieldNow)) continue;
    const double phi = rate * (strain - yieldNow) / strain;
    Vec3 powered;
    for (int i = 0; i < 3; ++i) powered[i] = std::pow(sigma[i], phi);
    const Mat3& v = eig.eigenvectors();
    Mat3 next = v * powered.asDiagonal() * v.transpose() * plastic[c];
    const double det = next.determinant();
    if (!(det > 0)) continue;
    next /= std::cbrt(det);  // volume-preserving flow
    if ((next - Mat3::Identity()).norm() > settings.maxStrain) continue;
    plastic[c] = next;
    plasticStrain[c] += phi * strain;
    applyPlasticRestShape(clusters, rest, c, next, clusterRest);
  }
}

}  // namespace cleave
