// Checks every tet-mesh file reader applies on top of buildTetMesh: what a generator may hand over
// (tets in either orientation) but a file must not, because in a file it means damage.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "cleave/result.h"
#include "cleave/tet_mesh.h"

namespace cleave::detail {

// buildTetMesh after refusing tets listed twice (in any corner order) and a mix of orientations: a wholly
// inverted file is flipped (a convention), but a few inverted tets among positive ones are a moved or
// cut-short vertex, and flipping them would leave overlapping tets. Tets are named from 0, in file order.
Result<TetMesh> buildFileTetMesh(std::vector<Vec3> vertices, std::vector<Tet> tets, const std::string& name,
                                 const MeshBuildOptions& options, MeshReport* report);

// Refuses text that ends inside a number (a digit, '.', or an exponent as its last byte, no newline after
// it): a file cut short there still parses, with a changed last coordinate or index.
Result<void> checkNotCutShort(std::string_view text, const std::string& name);

}  // namespace cleave::detail
