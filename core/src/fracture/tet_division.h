// Division of one tetrahedron by a plane into tets (paper §2.3, Fig. 4; docs/algorithm.md,
// "Tetrahedra division").
#pragma once

#include <array>
#include <vector>

#include "cleave/types.h"

namespace cleave {

enum FaceTag : std::uint8_t { kFaceInterior = 0, kFaceExterior = 1, kFaceFracture = 2 };

// Outward faces of a positively oriented tet (a, b, c, d): face k is opposite corner k.
constexpr int kTetFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
// The six edges of a tet as corner pairs.
constexpr int kTetEdge[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};

struct SubTet {
  Tet nodes;                        // node ids, positively oriented
  std::array<std::uint8_t, 4> faceTag;  // tag of the face opposite each corner
  int side;                         // +1 or −1: side of the plane
};

// Divides the tet `nodes` (positively oriented, face tags `faceTag`) whose corners have signed
// plane distances `d` (at least one of each strict sign; 0 = the corner lies on the plane) into
// 4 (one corner apart: a tet + a wedge of 3 tets) or 6 tets (two and two: two wedges); with one
// corner on the plane into 3 (a tet + a pyramid of 2), with two into 2. cutNode[e] is the node on
// edge kTetEdge[e] (used only for edges whose ends have strictly opposite signs). Wedges are split into tets with each quad face
// divided through its lowest node id (Dompierre et al. 1999), so neighbours' shared faces match.
// Faces on the plane are tagged kFaceFracture; faces inside parent faces inherit the parent's tag.
// Sub-tets with non-positive rest volume (only when nodes nearly coincide) are still returned,
// re-oriented when negative: their volumes sum to the parent's.
void divideTet(const Tet& nodes, const std::array<std::uint8_t, 4>& faceTag, const std::array<double, 4>& d,
               const std::array<int, 6>& cutNode, const std::vector<Vec3>& restOfNode, std::vector<SubTet>& out);

}  // namespace cleave
