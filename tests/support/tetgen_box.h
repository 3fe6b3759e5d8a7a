// A box meshed by the real tetgen at test time (`-pq1.4a<volume>`); an error when tetgen is missing or fails.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "cleave/mesh_io.h"

namespace cleave::test {

// The box of `size` (m) centred at the origin, tetrahedra of at most `maxVolume` m³, quality 1.4.
inline Result<TetMesh> tetgenBox(const Vec3& size, double maxVolume, const std::string& tag) {
  namespace fs = std::filesystem;
  if (std::system("command -v tetgen > /dev/null 2>&1") != 0) return Error{"tetgen is not installed"};
  const fs::path dir = fs::temp_directory_path() / ("cleave_test_" + tag + "_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream out((dir / "box.poly").string());
  out << "8 3 0 0\n";
  for (int k = 0; k < 8; ++k)
    out << k + 1 << ' ' << ((k & 1) ? 0.5 : -0.5) * size.x() << ' ' << ((k & 2) ? 0.5 : -0.5) * size.y() << ' '
        << ((k & 4) ? 0.5 : -0.5) * size.z() << '\n';
  out << "6 0\n1\n4 1 2 4 3\n1\n4 5 6 8 7\n1\n4 1 2 6 5\n1\n4 3 4 8 7\n1\n4 1 3 7 5\n1\n4 2 4 8 6\n0\n0\n";
  out.close();
  const std::string cmd = "cd '" + dir.string() + "' && tetgen -pq1.4a" + std::to_string(maxVolume) + " box.poly > tetgen.log 2>&1";
  Result<TetMesh> mesh = std::system(cmd.c_str()) == 0 ? readTetGen((dir / "box.1").string())
                                                       : Result<TetMesh>(Error{"tetgen failed, see " + dir.string()});
  if (mesh) fs::remove_all(dir);
  return mesh;
}

}  // namespace cleave::test
