// SurfaceDistance: closest point and signed distance to a closed triangle surface via an AABB tree.
#pragma once

#include <vector>

#include "cleave/surface_mesh.h"
#include "cleave/types.h"

namespace cleave {

struct ClosestPoint {
  Vec3 point = Vec3::Zero();  // nearest point on the surface (m)
  double distance = 0;        // |p − point|, negative when p is inside (m)
};

class SurfaceDistance {
 public:
  // The surface must be closed and outward oriented for the sign to mean inside/outside.
  explicit SurfaceDistance(const TriangleSurface& surface);

  ClosestPoint query(const Vec3& p) const;
  double signedDistance(const Vec3& p) const { return query(p).distance; }

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    int left = -1, right = -1;  // children, or -1 for a leaf
    int first = 0, count = 0;   // leaf triangle range in order_
  };
  int build(int first, int count);

  std::vector<Vec3> vertices_;
  std::vector<Tri> triangles_;
  std::vector<int> order_;                   // triangle indices, grouped by leaf
  std::vector<Node> nodes_;
  std::vector<Vec3> faceNormal_;             // unit, or zero for a degenerate triangle
  std::vector<std::array<Vec3, 3>> edgeNormal_;  // per triangle edge (k, k+1): sum of the two face normals
  std::vector<Vec3> vertexNormal_;           // angle-weighted sum of incident face normals
};

}  // namespace cleave
