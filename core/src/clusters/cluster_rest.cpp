#include "cluster_rest.h"

#include <algorithm>

#include "cleave/rotation.h"

namespace cleave {
namespace {

// Cluster c's weighted rest offsets (w m q, w m) with q = x⁰ − c⁰, or P·(x⁰ − c⁰) for a plastic
// rest shape P, and Aqq⁻¹ from them; w m is read from (and kept in) the offsets' last entry.
void setRestShape(const Clusters& clusters, const std::vector<Vec3>& rest, int c, const Mat3* shape, ClusterRest& r) {
  Mat3 aqq = Mat3::Zero();
  for (int k = clusters.memberOffsets[c]; k < clusters.memberOffsets[c + 1]; ++k) {
    const Vec3 x = rest[clusters.members[k]] - r.centre[c];
    const Vec3 q = shape ? Vec3(*shape * x) : x;
    const double wm = r.weightedOffset[k].weightedMass();
    r.weightedOffset[k] = {{wm * q.x(), wm * q.y(), wm * q.z(), wm}};
    aqq += wm * q * q.transpose();  // Müller 2005 eq. 7
  }
  r.aqqInverse[c] = pseudoInverseSymmetric(aqq, 1e-10);
}

// Cluster c's mass, rest centre, weighted offsets and Aqq⁻¹ (its entries of r sized already).
void computeOneCluster(const Clusters& clusters, const std::vector<Vec3>& rest, const std::vector<double>& mass,
                       const std::vector<Mat3>* plastic, int c, ClusterRest& r) {
  const int nc = clusters.count();
  double m = 0;
  Vec3 s = Vec3::Zero();
  for (int k = clusters.memberOffsets[c]; k < clusters.memberOffsets[c + 1]; ++k) {
    const int i = clusters.members[k];
    const double wm = clusters.weights[k] * mass[i];
    r.weightedOffset[k] = {{0, 0, 0, wm}};
    m += wm;
    s += wm * rest[i];
  }
  r.mass[c] = m;
  r.centre[c] = m > 0 ? Vec3(s / m) : Vec3::Zero();
  const bool ductile = plastic && static_cast<int>(plastic->size()) == nc && !(*plastic)[c].isIdentity(0);
  setRestShape(clusters, rest, c, ductile ? &(*plastic)[c] : nullptr, r);
  if (ductile) {
    if (r.shape.empty()) r.shape.assign(nc, Mat3::Identity());
    r.shape[c] = (*plastic)[c];
  }
}

ClusterRest sizedFor(const Clusters& clusters) {
  const int nc = clusters.count();
  ClusterRest r;
  r.mass.assign(nc, 0.0);
  r.centre.assign(nc, Vec3::Zero());
  r.aqqInverse.assign(nc, Mat3::Zero());
  r.weightedOffset.resize(clusters.members.size());
  return r;
}

}  // namespace

ClusterRest computeClusterRest(const Clusters& clusters, const std::vector<Vec3>& rest,
                               const std::vector<double>& mass, const std::vector<Mat3>* plastic) {
  ClusterRest r = sizedFor(clusters);
  for (int c = 0; c < clusters.count(); ++c) computeOneCluster(clusters, rest, mass, plastic, c, r);
  return r;
}

bool carryClusterRest(const Clusters& clusters, const std::vector<int>& from, const Clusters& previousClusters,
                      const std::vector<Vec3>& rest, const std::vector<double>& mass, ClusterRest& r) {
  const int nc = clusters.count();
  if (static_cast<int>(from.size()) != nc || clusters.members.size() != r.weightedOffset.size() || !r.shape.empty())
    return false;
  for (int c = 0; c < nc; ++c) {
    const int o = from[c];
    if (o < 0) continue;
    if (o > c || (c > 0 && o <= from[c - 1]) || clusters.memberOffsets[c] != previousClusters.memberOffsets[o] ||
        clusters.memberOffsets[c + 1] != previousClusters.memberOffsets[o + 1])
      return false;
  }
  // Per cluster: moved up in place (from[c] <= c and ascending, so descending c reads entries not yet
  // written); per membership: a carried cluster's range is where it was.
  r.mass.resize(nc);
  r.centre.resize(nc);
  r.aqqInverse.resize(nc);
  for (int c = nc - 1; c >= 0; --c)
    if (const int o = from[c]; o >= 0 && o != c) {
      r.mass[c] = r.mass[o];
      r.centre[c] = r.centre[o];
      r.aqqInverse[c] = r.aqqInverse[o];
    }
  for (int c = 0; c < nc; ++c)
    if (from[c] < 0) computeOneCluster(clusters, rest, mass, nullptr, c, r);
  return true;
}

void applyPlasticRestShape(const Clusters& clusters, const std::vector<Vec3>& rest, int c, const Mat3& fp,
                           ClusterRest& out) {
  setRestShape(clusters, rest, c, &fp, out);
  if (out.shape.empty()) out.shape.assign(out.mass.size(), Mat3::Identity());
  out.shape[c] = fp;
}

}  // namespace cleave
