#include "cleave/bullet/proxy_regions.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <LinearMath/btConvexHullComputer.h>

#include "rigid_mass.h"

namespace cleave::bullet {

namespace {

struct CellKey {
  int group, z, y, x;
  auto tie() const { return std::array<int, 4>{group, z, y, x}; }
  bool operator<(const CellKey& o) const { return tie() < o.tie(); }
  bool operator==(const CellKey& o) const { return tie() == o.tie(); }
};

// Indices (into `candidates`) of the convex hull vertices of the candidates' rest positions.
std::vector<int> hullVertices(const std::vector<Vec3>& rest, const std::vector<int>& candidates) {
  if (candidates.size() <= 4) return candidates;
  std::vector<double> coords;
  coords.reserve(candidates.size() * 3);
  for (int p : candidates) coords.insert(coords.end(), {rest[p].x(), rest[p].y(), rest[p].z()});
  btConvexHullComputer hull;
  hull.compute(coords.data(), int(3 * sizeof(double)), int(candidates.size()), 0, 0);
  if (hull.original_vertex_index.size() < 4) return candidates;  // flat or degenerate: keep them all
  std::vector<int> out;
  for (int k = 0; k < hull.original_vertex_index.size(); ++k) out.push_back(candidates[hull.original_vertex_index[k]]);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

ProxyRegions buildProxyRegions(const BodyAsset& asset, const std::vector<int>& groups, int groupCount,
                               double regionSize, int minRegionParticles) {
  const auto& rest = asset.mesh.rest;
  const int n = asset.mesh.vertexCount();
  ProxyRegions out;
  out.groupCount = groupCount;

  // Each group's grid spans its rest AABB with cells of about regionSize, evenly divided.
  std::vector<Vec3> lo(groupCount, Vec3::Constant(1e300)), hi(groupCount, Vec3::Constant(-1e300));
  for (int i = 0; i < n; ++i) {
    lo[groups[i]] = lo[groups[i]].cwiseMin(rest[i]);
    hi[groups[i]] = hi[groups[i]].cwiseMax(rest[i]);
  }
  std::vector<Eigen::Vector3i> cells(groupCount, Eigen::Vector3i::Ones());
  if (regionSize > 0)
    for (int g = 0; g < groupCount; ++g)
      for (int a = 0; a < 3; ++a)
        cells[g][a] = std::clamp(int(std::lround((hi[g][a] - lo[g][a]) / regionSize)), 1, 1024);
  std::vector<CellKey> key(n);
  for (int i = 0; i < n; ++i) {
    const int g = groups[i];
    int c[3];
    for (int a = 0; a < 3; ++a) {
      const double extent = hi[g][a] - lo[g][a];
      c[a] = extent > 0 ? std::clamp(int((rest[i][a] - lo[g][a]) / extent * cells[g][a]), 0, cells[g][a] - 1) : 0;
    }
    key[i] = {g, c[2], c[1], c[0]};
  }
  std::vector<CellKey> keys = key;
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  const int nk = int(keys.size());
  std::vector<int> cellOf(n);
  for (int i = 0; i < n; ++i) cellOf[i] = int(std::lower_bound(keys.begin(), keys.end(), key[i]) - keys.begin());

  // Small cells join the nearest large cell of their group (by rest centre of mass); a group with no
  // large cell becomes a single region.
  std::vector<int> count(nk, 0);
  std::vector<double> cellMass(nk, 0);
  std::vector<Vec3> cellCentre(nk, Vec3::Zero());
  for (int i = 0; i < n; ++i) {
    ++count[cellOf[i]];
    cellMass[cellOf[i]] += asset.mass[i];
    cellCentre[cellOf[i]] += asset.mass[i] * rest[i];
  }
  for (int k = 0; k < nk; ++k) cellCentre[k] /= cellMass[k] > 0 ? cellMass[k] : 1.0;
  std::vector<int> target(nk);
  for (int k = 0; k < nk; ++k) {
    target[k] = k;
    if (count[k] >= minRegionParticles) continue;
    int best = -1, firstOfGroup = -1;
    double bestD = 0;
    for (int j = 0; j < nk; ++j) {
      if (keys[j].group != keys[k].group) continue;
      if (firstOfGroup < 0) firstOfGroup = j;
      if (count[j] < minRegionParticles) continue;
      const double d = (cellCentre[j] - cellCentre[k]).squaredNorm();
      if (best < 0 || d < bestD) best = j, bestD = d;
    }
    target[k] = best >= 0 ? best : firstOfGroup;
  }
  std::vector<int> regionOfCell(nk, -1);
  int nr = 0;
  for (int k = 0; k < nk; ++k)
    if (target[k] == k) regionOfCell[k] = nr++;
  for (int k = 0; k < nk; ++k) regionOfCell[k] = regionOfCell[target[k]];

  out.regionOf.resize(n);
  out.particleOffsets.assign(nr + 1, 0);
  for (int i = 0; i < n; ++i) {
    out.regionOf[i] = regionOfCell[cellOf[i]];
    ++out.particleOffsets[out.regionOf[i] + 1];
  }
  for (int r = 0; r < nr; ++r) out.particleOffsets[r + 1] += out.particleOffsets[r];
  out.particles.resize(n);
  {
    std::vector<int> cursor(out.particleOffsets.begin(), out.particleOffsets.end() - 1);
    for (int i = 0; i < n; ++i) out.particles[cursor[out.regionOf[i]]++] = i;
  }

  out.group.resize(nr);
  out.mass.assign(nr, 0);
  out.restCentre.assign(nr, Vec3::Zero());
  out.restFrame.assign(nr, Mat3::Identity());
  out.restExtent.assign(nr, 0);
  out.hullOffsets.assign(1, 0);
  const auto& nbrOff = asset.mesh.neighborOffsets;
  const auto& nbr = asset.mesh.neighbors;
  std::vector<int> mark(n, -1);
  for (int r = 0; r < nr; ++r) {
    const int* p0 = out.particles.data() + out.particleOffsets[r];
    const int* p1 = out.particles.data() + out.particleOffsets[r + 1];
    out.group[r] = groups[*p0];
    Vec3 rlo = rest[*p0], rhi = rest[*p0];
    for (const int* p = p0; p != p1; ++p) {
      rlo = rlo.cwiseMin(rest[*p]);
      rhi = rhi.cwiseMax(rest[*p]);
    }
    const RigidMass rigid = rigidMassOf(std::span<const int>(p0, p1), rest, asset.mass);
    out.mass[r] = rigid.mass;
    out.restCentre[r] = rigid.centre;
    out.restExtent[r] = (rhi - rlo).minCoeff();
    out.restFrame[r] = principalFrame(rigid.inertia);

    // Hull candidates: own particles and their edge neighbours in other regions of the same fragment.
    std::vector<int> candidates;
    for (const int* p = p0; p != p1; ++p) {
      if (mark[*p] != r) mark[*p] = r, candidates.push_back(*p);
      for (int k = nbrOff[*p]; k < nbrOff[*p + 1]; ++k) {
        const int j = nbr[k];
        if (groups[j] == out.group[r] && mark[j] != r) mark[j] = r, candidates.push_back(j);
      }
    }
    std::sort(candidates.begin(), candidates.end());
    const std::vector<int> hull = hullVertices(rest, candidates);
    out.hullPoints.insert(out.hullPoints.end(), hull.begin(), hull.end());
    out.hullOffsets.push_back(int(out.hullPoints.size()));
  }

  out.groupRegionOffsets.assign(groupCount + 1, 0);
  for (int r = 0; r < nr; ++r) ++out.groupRegionOffsets[out.group[r] + 1];
  for (int g = 0; g < groupCount; ++g) out.groupRegionOffsets[g + 1] += out.groupRegionOffsets[g];
  out.groupMass.assign(groupCount, 0);
  out.groupRestCentre.assign(groupCount, Vec3::Zero());
  out.groupRestFrame.assign(groupCount, Mat3::Identity());
  out.groupRestExtent.assign(groupCount, 0);
  for (int g = 0; g < groupCount; ++g) {
    const int* p0 = out.particles.data() + out.particleOffsets[out.groupRegionOffsets[g]];
    const int* p1 = out.particles.data() + out.particleOffsets[out.groupRegionOffsets[g + 1]];
    if (p0 == p1) continue;
    Vec3 glo = rest[*p0], ghi = rest[*p0];
    for (const int* p = p0; p != p1; ++p) {
      glo = glo.cwiseMin(rest[*p]);
      ghi = ghi.cwiseMax(rest[*p]);
    }
    const RigidMass rigid = rigidMassOf(std::span<const int>(p0, p1), rest, asset.mass);
    out.groupMass[g] = rigid.mass;
    out.groupRestCentre[g] = rigid.centre;
    out.groupRestFrame[g] = principalFrame(rigid.inertia);
    out.groupRestExtent[g] = (ghi - glo).minCoeff();
  }
  return out;
}

}  // namespace cleave::bullet
