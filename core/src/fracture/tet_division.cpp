#include "tet_division.h"

#include <algorithm>
#include <utility>

#include "cleave/tet_mesh.h"

namespace cleave {

namespace {

struct Node {
  int id;
  std::uint8_t mask;     // parent corners this node is made of (corner k → bit k; cut edge (k,l) → bits k|l)
  bool onPlane = false;  // a cut node, or a corner lying on the plane
};

void emit(const Node (&t)[4], int side, const std::array<std::uint8_t, 4>& parentTag,
          const std::vector<Vec3>& rest, std::vector<SubTet>& out) {
  Node n[4] = {t[0], t[1], t[2], t[3]};
  if (signedTetVolume(rest[n[0].id], rest[n[1].id], rest[n[2].id], rest[n[3].id]) < 0) std::swap(n[2], n[3]);
  SubTet s;
  s.side = side;
  for (int k = 0; k < 4; ++k) s.nodes[k] = n[k].id;
  for (int f = 0; f < 4; ++f) {
    const Node& a = n[kTetFace[f][0]];
    const Node& b = n[kTetFace[f][1]];
    const Node& c = n[kTetFace[f][2]];
    const std::uint8_t u = a.mask | b.mask | c.mask;
    if (u != 0xF) {
      int missing = 0;
      while (u & (1u << missing)) ++missing;
      s.faceTag[f] = parentTag[missing];  // lies inside the parent's face opposite `missing`
    } else {
      s.faceTag[f] = (a.onPlane && b.onPlane && c.onPlane) ? kFaceFracture : kFaceInterior;
    }
  }
  out.push_back(s);
}

// Wedge (v0 v1 v2 | v3 v4 v5), vertical edges v_i–v_{i+3}, as 3 tets, each quad split through its
// lowest id (Dompierre, Labbé, Vallet, Camarero 1999, "How to subdivide pyramids, prisms and hexahedra").
void emitWedge(const Node (&w)[6], int side, const std::array<std::uint8_t, 4>& tag, const std::vector<Vec3>& rest,
               std::vector<SubTet>& out) {
  int m = 0;
  for (int k = 1; k < 6; ++k)
    if (w[k].id < w[m].id) m = k;
  // Relabel so the lowest id is v0: rotate the triangles, and swap bottom and top if needed.
  static constexpr int kRelabel[6][6] = {{0, 1, 2, 3, 4, 5}, {1, 2, 0, 4, 5, 3}, {2, 0, 1, 5, 3, 4},
                                         {3, 5, 4, 0, 2, 1}, {4, 3, 5, 1, 0, 2}, {5, 4, 3, 2, 1, 0}};
  Node v[6];
  for (int k = 0; k < 6; ++k) v[k] = w[kRelabel[m][k]];
  if (std::min(v[1].id, v[5].id) < std::min(v[2].id, v[4].id)) {
    emit({v[0], v[1], v[2], v[5]}, side, tag, rest, out);
    emit({v[0], v[1], v[5], v[4]}, side, tag, rest, out);
  } else {
    emit({v[0], v[1], v[2], v[4]}, side, tag, rest, out);
    emit({v[0], v[4], v[2], v[5]}, side, tag, rest, out);
  }
  emit({v[0], v[4], v[5], v[3]}, side, tag, rest, out);
}

int edgeIndex(int a, int b) {
  for (int e = 0; e < 6; ++e)
    if ((kTetEdge[e][0] == a && kTetEdge[e][1] == b) || (kTetEdge[e][0] == b && kTetEdge[e][1] == a)) return e;
  return -1;
}

}  // namespace

void divideTet(const Tet& nodes, const std::array<std::uint8_t, 4>& faceTag, const std::array<double, 4>& d,
               const std::array<int, 6>& cutNode, const std::vector<Vec3>& rest, std::vector<SubTet>& out) {
  auto corner = [&](int k) { return Node{nodes[k], static_cast<std::uint8_t>(1u << k), d[k] == 0}; };
  auto cut = [&](int a, int b) {
    return Node{cutNode[edgeIndex(a, b)], static_cast<std::uint8_t>((1u << a) | (1u << b)), true};
  };
  int plus[4], minus[4], zero[4], np = 0, nm = 0, nz = 0;
  for (int k = 0; k < 4; ++k) {
    if (d[k] > 0) plus[np++] = k;
    else if (d[k] < 0) minus[nm++] = k;
    else zero[nz++] = k;
  }
  if (np == 0 || nm == 0) return;
  if (nz == 2) {
    // Plane along the edge of the two zero corners: one cut edge, two tets.
    const int a = plus[0], b = minus[0];
    const Node m = cut(a, b), z0 = corner(zero[0]), z1 = corner(zero[1]);
    emit({corner(a), m, z0, z1}, 1, faceTag, rest, out);
    emit({corner(b), m, z0, z1}, -1, faceTag, rest, out);
    return;
  }
  if (nz == 1) {
    // Plane through the zero corner z and two cut edges from the lone corner l: a tet on l's side
    // and a pyramid (apex z, quad base in the face opposite z) on the other, its base split through
    // its lowest node id as a wedge's quads are.
    const bool lonePlus = np == 1;
    const int l = lonePlus ? plus[0] : minus[0];
    const int* pair = lonePlus ? minus : plus;
    const int side = lonePlus ? 1 : -1;
    const Node z = corner(zero[0]), L = corner(l), b = corner(pair[0]), c = corner(pair[1]);
    const Node mb = cut(l, pair[0]), mc = cut(l, pair[1]);
    emit({z, L, mb, mc}, side, faceTag, rest, out);
    const Node q[4] = {b, c, mc, mb};  // the base quad in cyclic order
    int lo = 0;
    for (int k = 1; k < 4; ++k)
      if (q[k].id < q[lo].id) lo = k;
    const Node& q0 = q[lo];
    const Node& q1 = q[(lo + 1) % 4];
    const Node& q2 = q[(lo + 2) % 4];
    const Node& q3 = q[(lo + 3) % 4];
    emit({z, q0, q1, q2}, -side, faceTag, rest, out);
    emit({z, q0, q2, q3}, -side, faceTag, rest, out);
    return;
  }
  if (np == 1 || nm == 1) {
    const bool lonePlus = np == 1;
    const int a = lonePlus ? plus[0] : minus[0];
    const int* others = lonePlus ? minus : plus;
    const int b = others[0], c = others[1], e = others[2];
    const int side = lonePlus ? 1 : -1;
    emit({corner(a), cut(a, b), cut(a, c), cut(a, e)}, side, faceTag, rest, out);
    emitWedge({corner(b), corner(c), corner(e), cut(a, b), cut(a, c), cut(a, e)}, -side, faceTag, rest, out);
    return;
  }
  const int a = plus[0], b = plus[1], c = minus[0], e = minus[1];
  emitWedge({corner(a), cut(a, c), cut(a, e), corner(b), cut(b, c), cut(b, e)}, 1, faceTag, rest, out);
  emitWedge({corner(c), cut(a, c), cut(b, c), corner(e), cut(a, e), cut(b, e)}, -1, faceTag, rest, out);
}

}  // namespace cleave
