// The distance from a point to a convex set given by its support mapping, by GJK (a pure kernel).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "cleave/types.h"
#include "triangle_closest_point.h"

namespace cleave::bullet {

struct PointConvexDistance {
  bool outside = false;         // false: inside, on the surface, or degenerate (the caller asks another query)
  double distance = 0;          // m, when outside (a lower bound beyond `farther` when `far`)
  Vec3 nearest = Vec3::Zero();  // the set's point nearest the query point, when outside and not `far`
  bool far = false;             // stopped early: the set lies farther than the `farther` asked
};

namespace point_convex_detail {

// The simplex's point nearest the origin, its vertices cut to those it needs (Johnson's subalgorithm by
// Voronoi regions). w: the vertices less the query point, p: the set's points; false when degenerate.
inline bool reduce(std::array<Vec3, 4>& w, std::array<Vec3, 4>& p, int& n, Vec3& v, Vec3& nearest, bool& inside) {
  inside = false;
  auto keep = [&](const Vec3& weights, const std::array<int, 3>& idx, int count) {
    std::array<Vec3, 4> w2 = w, p2 = p;
    int m = 0;
    v = Vec3::Zero();
    nearest = Vec3::Zero();
    for (int k = 0; k < count; ++k) {
      if (!(weights[k] > 0)) continue;
      v += weights[k] * w2[idx[k]];
      nearest += weights[k] * p2[idx[k]];
      w[m] = w2[idx[k]], p[m] = p2[idx[k]], ++m;
    }
    n = m;
  };
  double scale = 1e-300;  // the simplex's squared size, for the degeneracy tests
  for (int k = 0; k < n; ++k) scale = std::max(scale, w[k].squaredNorm());
  if (n == 1) {
    v = w[0], nearest = p[0];
    return true;
  }
  if (n == 2) {
    const Vec3 d = w[1] - w[0];
    const double len2 = d.squaredNorm();
    if (!(len2 > 1e-24 * scale)) return false;
    const double t = -w[0].dot(d) / len2;
    if (t <= 0) keep({1, 0, 0}, {0, 1, 2}, 1);
    else if (t >= 1) keep({0, 1, 0}, {0, 1, 2}, 2);
    else keep({1 - t, t, 0}, {0, 1, 2}, 2);
    return true;
  }
  auto flat = [&](int a, int b, int c) {
    return !((w[b] - w[a]).cross(w[c] - w[a]).squaredNorm() > 1e-24 * scale * scale);
  };
  if (n == 3) {
    if (flat(0, 1, 2)) return false;
    keep(closestTriangleWeights(Vec3::Zero(), w[0], w[1], w[2]), {0, 1, 2}, 3);
    return true;
  }
  // A tetrahedron: the origin inside it, or the nearest of the faces it lies beyond.
  const double volume = (w[1] - w[0]).cross(w[2] - w[0]).dot(w[3] - w[0]);
  if (!(std::abs(volume) > 1e-18 * scale * std::sqrt(scale))) return false;
  static constexpr std::array<std::array<int, 4>, 4> faces{{{1, 2, 3, 0}, {0, 3, 2, 1}, {0, 1, 3, 2}, {0, 2, 1, 3}}};
  double best = 1e300;
  Vec3 bestWeights = Vec3::Zero();
  std::array<int, 3> bestFace{0, 1, 2};
  bool beyondAny = false;
  for (const auto& f : faces) {
    const Vec3 normal = (w[f[1]] - w[f[0]]).cross(w[f[2]] - w[f[0]]);
    // The origin and the fourth vertex on opposite sides of the face's plane: the origin lies beyond it.
    const double sideOrigin = normal.dot(-w[f[0]]), sideFourth = normal.dot(w[f[3]] - w[f[0]]);
    if (!(sideOrigin * sideFourth < 0)) continue;
    beyondAny = true;
    if (flat(f[0], f[1], f[2])) return false;
    const Vec3 weights = closestTriangleWeights(Vec3::Zero(), w[f[0]], w[f[1]], w[f[2]]);
    const Vec3 q = weights[0] * w[f[0]] + weights[1] * w[f[1]] + weights[2] * w[f[2]];
    if (q.squaredNorm() < best) best = q.squaredNorm(), bestWeights = weights, bestFace = {f[0], f[1], f[2]};
  }
  if (!beyondAny) {
    inside = true;
    return true;
  }
  keep(bestWeights, bestFace, 3);
  return true;
}

}  // namespace point_convex_detail

// GJK (Gilbert, Johnson and Keerthi 1988) on the set less x: support(d) gives a point of the set farthest
// along d; it stops when a support point brings the simplex no nearer than `relTolerance` of the squared
// distance (van den Bergen 1999's rule), which a polytope meets exactly at a vertex it has already, or,
// as soon as the support plane along −v proves the set farther than `farther` (v·w/|v|, a lower bound on
// the distance: van den Bergen 1999's separating axis), with `far` set.
template <class Support>
PointConvexDistance pointConvexDistance(const Vec3& x, Support support, double relTolerance = 1e-12,
                                        int maxIterations = 64, double farther = HUGE_VAL) {
  std::array<Vec3, 4> w, p;
  p[0] = support(Vec3::UnitX());
  w[0] = p[0] - x;
  int n = 1;
  Vec3 v = w[0], nearest = p[0];
  for (int it = 0; it < maxIterations; ++it) {
    const double v2 = v.squaredNorm();
    if (!(v2 > 1e-24)) return {};  // on the surface or inside: no outward normal to give
    const Vec3 s = support(-v);
    const Vec3 wk = s - x;
    const double vw = v.dot(wk);
    if (vw > 0 && vw * vw > farther * farther * v2) return {true, vw / std::sqrt(v2), nearest, true};
    if (v2 - vw <= relTolerance * v2) return {true, std::sqrt(v2), nearest};
    for (int k = 0; k < n; ++k)
      if (w[k] == wk) return {true, std::sqrt(v2), nearest};
    w[n] = wk, p[n] = s, ++n;
    bool inside = false;
    Vec3 v1, nearest1;
    if (!point_convex_detail::reduce(w, p, n, v1, nearest1, inside)) return {};
    if (inside) return {};
    if (!(v1.squaredNorm() < v2)) return {true, std::sqrt(v2), nearest};  // no progress left in rounding
    v = v1, nearest = nearest1;
  }
  return {};
}

}  // namespace cleave::bullet
