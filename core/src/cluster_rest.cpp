#include "cluster_rest.h"

#include "cleave/rotation.h"

namespace cleave {

ClusterRest computeClusterRest(const Clusters& clusters, const std::vector<Vec3>& rest,
                               const std::vector<double>& mass, const std::vector<Mat3>* plastic) {
  const int nc = clusters.count();
  ClusterRest r;
  r.mass.assign(nc, 0.0);
  r.centre.assign(nc, Vec3::Zero());
  r.aqqInverse.assign(nc, Mat3::Zero());
  r.weightedMass.resize(clusters.members.size());
  r.restOffset.resize(clusters.members.size());
  for (int c = 0; c < nc; ++c) {
    double m = 0;
    Vec3 s = Vec3::Zero();
    for (int k = clusters.memberOffsets[c]; k < clusters.memberOffsets[c + 1]; ++k) {
      const int i = clusters.members[k];
      r.weightedMass[k] = clusters.weights[k] * mass[i];
      m += r.weightedMass[k];
      s += r.weightedMass[k] * rest[i];
    }
    r.mass[c] = m;
    r.centre[c] = m > 0 ? Vec3(s / m) : Vec3::Zero();
    Mat3 aqq = Mat3::Zero();
    for (int k = clusters.memberOffsets[c]; k < clusters.memberOffsets[c + 1]; ++k) {
      r.restOffset[k] = rest[clusters.members[k]] - r.centre[c];
      aqq += r.weightedMass[k] * r.restOffset[k] * r.restOffset[k].transpose();  // Müller 2005 eq. 7
    }
    r.aqqInverse[c] = pseudoInverseSymmetric(aqq, 1e-10);
    if (plastic && static_cast<int>(plastic->size()) == nc && !(*plastic)[c].isIdentity(0))
      applyPlasticRestShape(clusters, rest, c, (*plastic)[c], r);
  }
  return r;
}

void applyPlasticRestShape(const Clusters& clusters, const std::vector<Vec3>& rest, int c, const Mat3& fp,
                           ClusterRest& out) {
  Mat3 aqq = Mat3::Zero();
  for (int k = clusters.memberOffsets[c]; k < clusters.memberOffsets[c + 1]; ++k) {
    out.restOffset[k] = fp * (rest[clusters.members[k]] - out.centre[c]);
    aqq += out.weightedMass[k] * out.restOffset[k] * out.restOffset[k].transpose();
  }
  out.aqqInverse[c] = pseudoInverseSymmetric(aqq, 1e-10);
  if (out.shape.empty()) out.shape.assign(out.mass.size(), Mat3::Identity());
  out.shape[c] = fp;
}

}  // namespace cleave
