// Tet mesh file I/O: TetGen .node/.ele, Gmsh .msh (ASCII 2.2 and 4.1), Medit .mesh, VTK .vtu.
// Readers validate through buildTetMesh; errors read "<file>:<line>: <problem>". No exceptions.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "cleave/result.h"
#include "cleave/tet_mesh.h"
#include "cleave/types.h"

namespace cleave {

// TetGen: `path` is base.node, base.ele (in any case) or the base name itself; both files are read, the
// other one in the same case as the one given (M.NODE and M.ELE), else in lower case.
// 0- or 1-based indexing is taken from the first node index; only 4-node tets are accepted.
Result<TetMesh> readTetGen(const std::string& path, MeshReport* report = nullptr,
                           const MeshBuildOptions& options = {});
// `name` is the base name used in errors ("<name>.node:3: ...").
Result<TetMesh> parseTetGen(std::string_view nodeText, std::string_view eleText, const std::string& name,
                            MeshReport* report = nullptr, const MeshBuildOptions& options = {});

// Gmsh ASCII .msh 2.2 or 4.1; only 4-node tetrahedra (type 4) are kept, other elements are ignored.
Result<TetMesh> readGmsh(const std::string& path, MeshReport* report = nullptr, const MeshBuildOptions& options = {});
Result<TetMesh> parseGmsh(std::string_view text, const std::string& name, MeshReport* report = nullptr,
                          const MeshBuildOptions& options = {});

// Medit ASCII .mesh (Dimension 3, Vertices, Tetrahedra; other sections ignored).
Result<TetMesh> readMedit(const std::string& path, MeshReport* report = nullptr, const MeshBuildOptions& options = {});
Result<TetMesh> parseMedit(std::string_view text, const std::string& name, MeshReport* report = nullptr,
                           const MeshBuildOptions& options = {});

// The extension of `path`, lower-cased (".node", ".msh", ".obj"; "" when there is none). Every reader and
// cleave-run dispatch on it, so extensions are case-insensitive everywhere ("M.NODE" is a TetGen file).
std::string meshFileExtension(const std::string& path);

// Dispatches on meshFileExtension: .node/.ele → TetGen, .msh → Gmsh, .mesh → Medit, .vtu → VTK.
Result<TetMesh> readTetMeshFile(const std::string& path, MeshReport* report = nullptr,
                                const MeshBuildOptions& options = {});

// Writes basePath.node and basePath.ele, 0-based, with round-trip precision (%.17g).
Result<void> writeTetGen(const TetMesh& mesh, const std::string& basePath);

// One per-point array written to a .vtu file: values holds components × #points numbers, point-major.
struct VtuPointArray {
  std::string name;
  int components = 1;
  std::vector<double> values;
};

// VTK XML UnstructuredGrid, ASCII, connectivity/offsets/types layout with VTK_TETRA cells.
Result<void> writeVtu(const std::string& path, const std::vector<Vec3>& positions, const std::vector<Tet>& tets,
                      const std::vector<VtuPointArray>& pointData = {});
// Writes the mesh at its rest positions.
Result<void> writeVtu(const std::string& path, const TetMesh& mesh, const std::vector<VtuPointArray>& pointData = {});

// Reads the ASCII .vtu files writeVtu produces (tetra cells only; point data is ignored).
Result<TetMesh> readVtu(const std::string& path, MeshReport* report = nullptr, const MeshBuildOptions& options = {});
Result<TetMesh> parseVtu(std::string_view text, const std::string& name, MeshReport* report = nullptr,
                         const MeshBuildOptions& options = {});

}  // namespace cleave
