// Pinched surface edges split per sheet. Where a surface edge carries more than two faces of one
// fragment (sheets of it meeting along the edge with pieces of another group wedged between them),
// the surface vertices at its ends are split so that each sheet is its own closed 2-manifold.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "fracture_geometry.h"

namespace cleave::fracture_detail {

// Splits the surface vertices at the corners of `pinchedFaces` (emitted faces sharing a directed edge
// with another emitted face; `emitted`: face i = face i % 4 of piece i / 4). At each such vertex the faces
// around it are joined across each of their edges at it to the face met first when turning about that
// edge out of the face's piece, through pieces not in the face's two vertex classes: the same sheet.
// Each set of faces so joined beyond the first (the one holding the lowest face) takes a new vertex (same
// node, parent and offset) in g.splitCorners. Returns the emitted faces at those vertices still open: with
// a directed edge at one of them used twice, or whose reverse is missing (0 when every fragment is closed).
int splitPinchedVertices(FractureGeometry& g, std::span<const std::uint8_t> emitted,
                         const std::vector<size_t>& pinchedFaces);

}  // namespace cleave::fracture_detail
