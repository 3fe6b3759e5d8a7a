// ProxyRegions: the partition of a body's particles into convex pieces, the collision geometry of the
// Bullet proxies (one proxy per fragment, a compound of its regions' hulls).
//
// Each particle group (fragment) is cut in rest space by its own grid (cells of ≈ regionSize, the
// group's rest AABB divided evenly); cells with too few particles join the region (of the same group)
// whose rest centre is nearest. Regions are numbered by (group, cell z, y, x) ascending: deterministic.
// A region's hull points are the rest-hull vertices of its particles plus their edge neighbours in
// other regions of the same group, so sibling hulls overlap (no seams between them).
#pragma once

#include <vector>

#include "cleave/body_asset.h"
#include "cleave/types.h"

namespace cleave::bullet {

struct ProxyRegions {
  std::vector<int> regionOf;  // #V region of each particle
  // Particles of region r: particles[particleOffsets[r] .. particleOffsets[r+1]), ascending.
  std::vector<int> particleOffsets;
  std::vector<int> particles;
  // Hull points of region r (particle indices, ascending): hullPoints[hullOffsets[r] .. hullOffsets[r+1]).
  std::vector<int> hullOffsets;
  std::vector<int> hullPoints;
  std::vector<int> group;          // #R fragment (particle group) of each region
  std::vector<double> mass;        // #R kg
  std::vector<Vec3> restCentre;    // #R rest centre of mass (m)
  std::vector<Mat3> restFrame;     // #R principal axes of the rest inertia (columns, det +1)
  std::vector<double> restExtent;  // #R smallest side of the region's rest AABB (m)

  // Per group (fragment): its regions are [groupRegionOffsets[g], groupRegionOffsets[g+1]), so its
  // particles are particles[particleOffsets[groupRegionOffsets[g]] .. particleOffsets[groupRegionOffsets[g+1]]).
  int groupCount = 0;
  std::vector<int> groupRegionOffsets;  // #G+1
  std::vector<double> groupMass;        // #G kg
  std::vector<Vec3> groupRestCentre;    // #G m
  std::vector<Mat3> groupRestFrame;     // #G principal axes of the group's rest inertia (det +1)
  std::vector<double> groupRestExtent;  // #G smallest side of the group's rest AABB (m)

  int count() const { return static_cast<int>(group.size()); }
};

// groups: particle group per particle (particleGroupIds()), groupCount groups. regionSize ≤ 0: one region
// per group.
ProxyRegions buildProxyRegions(const BodyAsset& asset, const std::vector<int>& groups, int groupCount,
                               double regionSize, int minRegionParticles);

}  // namespace cleave::bullet
