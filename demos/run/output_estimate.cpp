#include "output_estimate.h"

#include <cstdio>

#include "surface_frame.h"

namespace cleave::run {

namespace {

// Bytes per surface vertex and per triangle as each writer formats them (outputs_*.cpp): OBJ "v" and "vn"
// lines with up to 9 significant digits and "f a//a b//b c//c"; PLY ASCII; VTU ASCII with three cell
// arrays; glTF float32 positions and normals, uint32 indices.
struct PerElement {
  double vertex, triangle, fixed;
};
constexpr PerElement kObj{75, 50, 200}, kPly{70, 32, 300}, kVtu{70, 45, 1500}, kGltf{30, 15, 2000};
constexpr double kStatsRowBytes = 130;

int framesAt(const FrameSelection& s, int frames) {
  int n = 0;
  for (int f = 0; f <= frames; ++f) n += s.at(f, frames);
  return n;
}

}  // namespace

std::string byteText(double bytes) {
  const char* units[] = {"B", "kB", "MB", "GB", "TB", "PB"};
  int u = 0;
  while (bytes >= 1000 && u < 5) {
    bytes /= 1000;
    ++u;
  }
  char b[32];
  std::snprintf(b, sizeof b, "%.3g %s", bytes, units[u]);
  return b;
}

OutputEstimate estimateOutputs(const Scene& scene, const SceneWorld& world, bool outputs, const TraceHeader* record) {
  OutputEstimate e;
  double total = 0;
  auto add = [&](const std::string& what, double bytes) {
    total += bytes;
    e.detail += (e.detail.empty() ? "" : ", ") + what + " " + byteText(bytes);
  };
  if (outputs) {
    const Outputs& o = scene.outputs;
    const bool meshes = o.obj || o.ply || o.vtk || o.gltf;
    const FrameSurface surface = meshes ? collectSurface(world) : FrameSurface{};
    const double v = double(surface.positions.size()), t = double(surface.triangles.size());
    const std::pair<const std::optional<FrameSelection>*, std::pair<const char*, PerElement>> formats[] = {
        {&o.obj, {"obj", kObj}}, {&o.ply, {"ply", kPly}}, {&o.vtk, {"vtu", kVtu}}, {&o.gltf, {"glb", kGltf}}};
    for (const auto& [sel, format] : formats) {
      if (!*sel) continue;
      const int n = framesAt(**sel, scene.frames);
      const PerElement& p = format.second;
      add(std::string(format.first) + " (" + std::to_string(n) + " frames)", n * (p.vertex * v + p.triangle * t + p.fixed));
    }
    if (o.png) {  // an uncompressed picture bounds the PNG from above
      const int n = framesAt(*o.png, scene.frames);
      add("png (" + std::to_string(n) + " frames)", n * (3.0 * o.width * o.height + 100) * (o.strip ? 2 : 1));
    }
    if (o.stats) add("stats.csv", kStatsRowBytes * double(scene.frames) * scene.substeps);
  }
  if (record) add("trace", double(record->recordsBytes()) + double(traceHeaderText(*record).size()));
  e.bytes = total >= 1.8e19 ? UINT64_MAX : std::uint64_t(total);
  return e;
}

}  // namespace cleave::run
