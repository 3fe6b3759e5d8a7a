// Small helpers shared by the fracture topology passes (fracture_geometry.cpp and the from-scratch
// reference in fracture_topology_reference.cpp).
#pragma once

#include <algorithm>
#include <array>
#include <numeric>
#include <vector>

#include "cleave/clusters.h"

namespace cleave::fracture_detail {

inline std::array<int, 3> sortedTriple(int a, int b, int c) {
  std::array<int, 3> k{a, b, c};
  std::sort(k.begin(), k.end());
  return k;
}

struct Dsu {
  std::vector<int> parent;
  explicit Dsu(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void unite(int a, int b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

inline bool shareCluster(const ParticleMemberships& m, int a, int b) {
  if (a == b) return true;
  auto i = m.cluster.begin() + m.offsets[a], ie = m.cluster.begin() + m.offsets[a + 1];
  auto j = m.cluster.begin() + m.offsets[b], je = m.cluster.begin() + m.offsets[b + 1];
  while (i != ie && j != je) {  // both lists ascend
    if (*i == *j) return true;
    if (*i < *j) ++i; else ++j;
  }
  return false;
}

}  // namespace cleave::fracture_detail
