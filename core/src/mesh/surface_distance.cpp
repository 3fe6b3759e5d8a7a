// Closest point on triangles (Ericson, Real-Time Collision Detection §5.1.5) in an AABB tree; the sign
// comes from angle-weighted pseudonormals (Bærentzen & Aanæs 2005, "Signed distance computation using the
// angle weighted pseudonormal"), which is exact for a closed manifold surface.
#include "surface_distance.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace cleave {

namespace {

constexpr int kLeafSize = 4;

// Feature of the triangle that holds the closest point: 0 face, 1..3 edge (k, k+1) with k = f-1, 4..6 vertex.
struct TriHit {
  Vec3 point;
  int feature;
};

TriHit closestOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {a, 4};
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {b, 5};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double den = d1 - d3;
    return {den > 0 ? Vec3(a + (d1 / den) * ab) : a, 1};
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {c, 6};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double den = d2 - d6;
    return {den > 0 ? Vec3(a + (d2 / den) * ac) : a, 3};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double den = (d4 - d3) + (d5 - d6);
    return {den > 0 ? Vec3(b + ((d4 - d3) / den) * (c - b)) : b, 2};
  }
  const double sum = va + vb + vc;
  if (!(sum > 0)) return {a, 4};  // degenerate triangle: any vertex is as good
  const double v = vb / sum, w = vc / sum;
  return {a + ab * v + ac * w, 0};
}

double angleAt(const Vec3& p, const Vec3& q, const Vec3& r) {
  const Vec3 u = q - p, v = r - p;
  const double nu = u.norm(), nv = v.norm();
  if (!(nu > 0) || !(nv > 0)) return 0;
  return std::acos(std::clamp(u.dot(v) / (nu * nv), -1.0, 1.0));
}

}  // namespace

SurfaceDistance::SurfaceDistance(const TriangleSurface& surface)
    : vertices_(surface.vertices), triangles_(surface.triangles) {
  const int nt = static_cast<int>(triangles_.size());
  faceNormal_.resize(nt);
  vertexNormal_.assign(vertices_.size(), Vec3::Zero());
  for (int t = 0; t < nt; ++t) {
    const Tri& f = triangles_[t];
    const Vec3 n = (vertices_[f[1]] - vertices_[f[0]]).cross(vertices_[f[2]] - vertices_[f[0]]);
    const double len = n.norm();
    faceNormal_[t] = len > 0 ? Vec3(n / len) : Vec3::Zero();
    for (int k = 0; k < 3; ++k)
      vertexNormal_[f[k]] +=
          angleAt(vertices_[f[k]], vertices_[f[(k + 1) % 3]], vertices_[f[(k + 2) % 3]]) * faceNormal_[t];
  }
  // Edge pseudonormal: both faces sharing the undirected edge.
  std::map<std::pair<int, int>, Vec3> edgeSum;
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = triangles_[t][k], b = triangles_[t][(k + 1) % 3];
      // Eigen vectors are not zero-initialised, so insert an explicit zero before summing.
      auto it = edgeSum.try_emplace({std::min(a, b), std::max(a, b)}, Vec3::Zero()).first;
      it->second += faceNormal_[t];
    }
  edgeNormal_.resize(nt);
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = triangles_[t][k], b = triangles_[t][(k + 1) % 3];
      edgeNormal_[t][k] = edgeSum.at({std::min(a, b), std::max(a, b)});
    }
  order_.resize(nt);
  for (int t = 0; t < nt; ++t) order_[t] = t;
  nodes_.reserve(2 * static_cast<size_t>(nt) / kLeafSize + 2);
  if (nt > 0) build(0, nt);
}

int SurfaceDistance::build(int first, int count) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Eigen::AlignedBox3d box, centroids;
  for (int i = first; i < first + count; ++i) {
    const Tri& f = triangles_[order_[i]];
    for (int v : f) box.extend(vertices_[v]);
    centroids.extend(Vec3((vertices_[f[0]] + vertices_[f[1]] + vertices_[f[2]]) / 3.0));
  }
  nodes_[id].box = box;
  if (count <= kLeafSize) {
    nodes_[id].first = first;
    nodes_[id].count = count;
    return id;
  }
  int axis = 0;
  centroids.sizes().maxCoeff(&axis);
  const int half = count / 2;
  auto key = [&](int t) {
    const Tri& f = triangles_[t];
    return vertices_[f[0]][axis] + vertices_[f[1]][axis] + vertices_[f[2]][axis];
  };
  std::nth_element(order_.begin() + first, order_.begin() + first + half, order_.begin() + first + count,
                   [&](int a, int b) { return key(a) < key(b) || (key(a) == key(b) && a < b); });
  const int left = build(first, half);
  const int right = build(first + half, count - half);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

ClosestPoint SurfaceDistance::query(const Vec3& p) const {
  ClosestPoint out;
  if (nodes_.empty()) return out;
  double best = INFINITY;
  int bestTri = -1, bestFeature = 0;
  Vec3 bestPoint = Vec3::Zero();
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (node.box.squaredExteriorDistance(p) >= best) continue;
    if (node.left < 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        const int t = order_[i];
        const Tri& f = triangles_[t];
        const TriHit hit = closestOnTriangle(p, vertices_[f[0]], vertices_[f[1]], vertices_[f[2]]);
        const double d2 = (p - hit.point).squaredNorm();
        if (d2 < best) {
          best = d2;
          bestTri = t;
          bestFeature = hit.feature;
          bestPoint = hit.point;
        }
      }
      continue;
    }
    // Push the farther child first so the nearer one is searched first and tightens the bound.
    const double dl = nodes_[node.left].box.squaredExteriorDistance(p);
    const double dr = nodes_[node.right].box.squaredExteriorDistance(p);
    if (top + 2 > 128) continue;  // cannot happen for a median-split tree of < 2^60 triangles
    if (dl < dr) {
      stack[top++] = node.right;
      stack[top++] = node.left;
    } else {
      stack[top++] = node.left;
      stack[top++] = node.right;
    }
  }
  Vec3 normal;
  if (bestFeature == 0)
    normal = faceNormal_[bestTri];
  else if (bestFeature <= 3)
    normal = edgeNormal_[bestTri][bestFeature - 1];
  else
    normal = vertexNormal_[triangles_[bestTri][bestFeature - 4]];
  const double dist = std::sqrt(best);
  out.point = bestPoint;
  out.distance = (p - bestPoint).dot(normal) < 0 ? -dist : dist;
  return out;
}

}  // namespace cleave
