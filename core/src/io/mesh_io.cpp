// readTetMeshFile: picks the reader from the file extension (meshFileExtension: case-insensitive).
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string>

#include "cleave/mesh_io.h"

namespace cleave {

std::string meshFileExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

Result<TetMesh> readTetMeshFile(const std::string& path, MeshReport* report, const MeshBuildOptions& options) {
  const std::string ext = meshFileExtension(path);
  if (ext == ".node" || ext == ".ele") return readTetGen(path, report, options);
  if (ext == ".msh") return readGmsh(path, report, options);
  if (ext == ".mesh") return readMedit(path, report, options);
  if (ext == ".vtu") return readVtu(path, report, options);
  return Error{path + ": unknown mesh file extension '" + ext + "' (expected .node, .ele, .msh, .mesh or .vtu)"};
}

}  // namespace cleave
