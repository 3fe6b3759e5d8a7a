// A torus (major radius 0.2 m, tube radius 0.07 m) in the xy plane, meshed by the real gmsh at test time;
// an error when gmsh is missing or fails (test_separation, test_topology_passes).
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "cleave/mesh_io.h"
#include "cleave/tet_mesh.h"

namespace cleave::test {

inline Result<TetMesh> gmshTorus(double cellSize = 0.03) {
  namespace fs = std::filesystem;
  if (std::system("command -v gmsh > /dev/null 2>&1") != 0) return Error{"gmsh is not installed"};
  const fs::path dir = fs::temp_directory_path() / ("cleave_gmsh_torus_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream((dir / "torus.geo").string()) << "SetFactory(\"OpenCASCADE\");\nTorus(1) = {0, 0, 0, 0.2, 0.07};\n"
                                              << "Mesh.CharacteristicLengthMax = " << cellSize << ";\n"
                                              << "Mesh.CharacteristicLengthMin = " << cellSize << ";\n";
  const std::string cmd = "cd '" + dir.string() + "' && gmsh -3 -format msh41 -o torus.msh torus.geo > gmsh.log 2>&1";
  Result<TetMesh> mesh = std::system(cmd.c_str()) == 0 ? readTetMeshFile((dir / "torus.msh").string())
                                                       : Result<TetMesh>(Error{"gmsh failed, see " + dir.string()});
  if (mesh) fs::remove_all(dir);
  return mesh;
}

}  // namespace cleave::test
