#include "outputs_obj.h"

#include <cstdio>
#include <fstream>
#include <memory>

namespace cleave::run {

namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

Result<void> closeChecked(File& f, const std::string& path) {
  const bool bad = std::ferror(f.get()) != 0;
  if (std::fclose(f.release()) != 0 || bad) return Error{path + ": write failed (disk full?)"};
  return {};
}

}  // namespace

Result<void> writeObjMaterials(const std::string& path) {
  File f(std::fopen(path.c_str(), "w"));
  if (!f) return Error{path + ": cannot create"};
  std::fputs("# cleave surface materials\n"
             "newmtl exterior\nKd 0.72 0.74 0.78\nKa 0.1 0.1 0.1\nKs 0.1 0.1 0.1\nNs 20\n\n"
             "newmtl fracture\nKd 0.85 0.25 0.15\nKa 0.1 0.05 0.05\nKs 0.05 0.05 0.05\nNs 5\n",
             f.get());
  return closeChecked(f, path);
}

Result<void> writeObjSurface(const std::string& path, const FrameSurface& s, const std::string& materialFile) {
  File f(std::fopen(path.c_str(), "w"));
  if (!f) return Error{path + ": cannot create"};
  std::FILE* o = f.get();
  std::fprintf(o, "# cleave surface: %zu vertices, %zu triangles (%d fracture)\nmtllib %s\n", s.positions.size(),
               s.triangles.size(), s.fractureTriangles, materialFile.c_str());
  // %.9g keeps float precision at a third of %.17g's size; the files are for looking at, traces are exact.
  for (const Vec3& p : s.positions) std::fprintf(o, "v %.9g %.9g %.9g\n", p.x(), p.y(), p.z());
  for (const Vec3& n : s.normals) std::fprintf(o, "vn %.4f %.4f %.4f\n", n.x(), n.y(), n.z());
  for (SurfaceFaceKind kind : {SurfaceFaceKind::Exterior, SurfaceFaceKind::Fracture}) {
    const bool fracture = kind == SurfaceFaceKind::Fracture;
    if (fracture && s.fractureTriangles == 0) continue;
    std::fputs(fracture ? "g fracture\nusemtl fracture\n" : "g exterior\nusemtl exterior\n", o);
    for (std::size_t t = 0; t < s.triangles.size(); ++t) {
      if (s.kind[t] != kind) continue;
      const Tri& tri = s.triangles[t];
      std::fprintf(o, "f %d//%d %d//%d %d//%d\n", tri[0] + 1, tri[0] + 1, tri[1] + 1, tri[1] + 1, tri[2] + 1, tri[2] + 1);
    }
  }
  return closeChecked(f, path);
}

Result<void> writePlySurface(const std::string& path, const FrameSurface& s) {
  File f(std::fopen(path.c_str(), "w"));
  if (!f) return Error{path + ": cannot create"};
  std::FILE* o = f.get();
  std::fprintf(o,
               "ply\nformat ascii 1.0\ncomment cleave surface\n"
               "element vertex %zu\nproperty float x\nproperty float y\nproperty float z\n"
               "property float nx\nproperty float ny\nproperty float nz\n"
               "element face %zu\nproperty list uchar int vertex_indices\nproperty uchar fracture\n"
               "property int fragment\nend_header\n",
               s.positions.size(), s.triangles.size());
  for (std::size_t i = 0; i < s.positions.size(); ++i)
    std::fprintf(o, "%.9g %.9g %.9g %.4f %.4f %.4f\n", s.positions[i].x(), s.positions[i].y(), s.positions[i].z(),
                 s.normals[i].x(), s.normals[i].y(), s.normals[i].z());
  for (std::size_t t = 0; t < s.triangles.size(); ++t)
    std::fprintf(o, "3 %d %d %d %d %d\n", s.triangles[t][0], s.triangles[t][1], s.triangles[t][2],
                 s.kind[t] == SurfaceFaceKind::Fracture ? 1 : 0, s.fragment[t]);
  return closeChecked(f, path);
}

}  // namespace cleave::run
