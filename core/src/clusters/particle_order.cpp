#include "particle_order.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>

namespace cleave {

std::vector<int> slabOrder(const TetMesh& mesh) {
  const int n = mesh.vertexCount();
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  if (n == 0) return order;
  Vec3 lo = mesh.rest[0], hi = mesh.rest[0];
  for (const Vec3& p : mesh.rest) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // Axes by extent, longest first (ties: x before y before z).
  const Vec3 extent = hi - lo;
  std::array<int, 3> axis{0, 1, 2};
  std::stable_sort(axis.begin(), axis.end(), [&](int a, int b) { return extent[a] > extent[b]; });
  double width = meanEdgeLength(mesh);
  if (!(width > 0)) width = 1.0;
  struct Key {
    std::int64_t slab, row;
    double along;
  };
  std::vector<Key> key(n);
  for (int i = 0; i < n; ++i) {
    const Vec3 d = mesh.rest[i] - lo;
    key[i] = {static_cast<std::int64_t>(std::floor(d[axis[0]] / width)),
              static_cast<std::int64_t>(std::floor(d[axis[1]] / width)), d[axis[2]]};
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const Key &ka = key[a], &kb = key[b];
    if (ka.slab != kb.slab) return ka.slab < kb.slab;
    if (ka.row != kb.row) return ka.row < kb.row;
    return ka.along < kb.along;
  });
  return order;
}

Result<TetMesh> renumberVertices(TetMesh mesh, const std::vector<int>& order) {
  const int n = mesh.vertexCount();
  if (static_cast<int>(order.size()) != n) return Error{"renumberVertices: the order does not list every vertex"};
  std::vector<int> newIndex(n, -1);
  for (int k = 0; k < n; ++k) {
    const int v = order[k];
    if (v < 0 || v >= n || newIndex[v] >= 0) return Error{"renumberVertices: the order is not a permutation"};
    newIndex[v] = k;
  }
  std::vector<Vec3> rest(n);
  for (int k = 0; k < n; ++k) rest[k] = mesh.rest[order[k]];
  std::vector<Tet> tets = std::move(mesh.tets);
  for (Tet& t : tets)
    for (int& v : t) v = newIndex[v];
  mesh = TetMesh{};  // its topology freed before the new one is built (a lower peak at cook time)
  std::stable_sort(tets.begin(), tets.end(), [](const Tet& a, const Tet& b) {
    return *std::min_element(a.begin(), a.end()) < *std::min_element(b.begin(), b.end());
  });
  // The geometry is the validated input's: no tolerance of its own (the input's may have been lower).
  MeshBuildOptions options;
  options.degenerateTolerance = 0;
  options.dropUnusedVertices = false;
  return buildTetMesh(std::move(rest), std::move(tets), "renumbered mesh", options);
}

}  // namespace cleave
