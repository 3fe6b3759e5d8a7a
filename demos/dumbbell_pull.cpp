// cleave-dumbbell: the paper's Fig. 7 scene — a dumbbell held at its top and pulled down at its lower
// end until it breaks — run headless. Writes the surface as OBJ (fracture faces in their own group)
// every few frames, the rest mesh as VTU, and per-step stats as CSV.
//
// usage: cleave-dumbbell [--out DIR] [--rings N] [--iterations N] [--frames N] [--every N] (--help)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "cleave/mesh_io.h"
#include "dumbbell_pull_setup.h"

using namespace cleave;

namespace {

bool writeSurfaceObj(const BodySurface& s, const std::string& path) {
  std::ofstream out(path);
  if (!out) return false;
  out << "# cleave surface: " << s.positions.size() << " vertices, " << s.triangles.size() << " triangles, "
      << s.fragmentCount << " fragments\n";
  for (const Vec3& p : s.positions) out << "v " << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  for (const Vec3& n : s.normals) out << "vn " << n.x() << ' ' << n.y() << ' ' << n.z() << '\n';
  for (SurfaceFaceKind kind : {SurfaceFaceKind::Exterior, SurfaceFaceKind::Fracture}) {
    out << (kind == SurfaceFaceKind::Exterior ? "g exterior\nusemtl exterior\n" : "g fracture\nusemtl fracture\n");
    for (size_t t = 0; t < s.triangles.size(); ++t)
      if (s.faceKind[t] == kind) {
        out << 'f';
        for (int v : s.triangles[t]) out << ' ' << v + 1 << "//" << v + 1;
        out << '\n';
      }
  }
  return static_cast<bool>(out);
}

constexpr const char* kUsage =
    "usage: cleave-dumbbell [--out DIR] [--rings N] [--iterations N] [--frames N] [--every N]\n"
    "  --out DIR        output directory (default out/dumbbell)\n"
    "  --rings N        cluster size in edge hops, 1-16 (default 2)\n"
    "  --iterations N   shape-matching iterations per step, 1-1000 (default 30)\n"
    "  --frames N       steps of 1/60 s (default 90)\n"
    "  --every N        write the surface every N frames (default 10)\n";

struct Options {
  std::string outDir = "out/dumbbell";
  int rings = 2;
  int iterations = 30;
  int frames = 90;
  int every = 10;
};

[[noreturn]] void usageError(const std::string& problem) {
  std::fprintf(stderr, "cleave-dumbbell: %s\n%s", problem.c_str(), kUsage);
  std::exit(2);
}

int positiveInt(const char* name, const char* text, long max) {
  char* end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || v < 1 || v > max)
    usageError(std::string(name) + " needs an integer from 1 to " + std::to_string(max) + ", got '" + text + "'");
  return static_cast<int>(v);
}

Options parseOptions(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf("%s", kUsage);
      std::exit(0);
    }
    const bool known = a == "--out" || a == "--rings" || a == "--iterations" || a == "--frames" || a == "--every";
    if (!known) usageError("unknown argument '" + a + "'");
    if (i + 1 >= argc) usageError(a + " needs a value");
    const char* v = argv[++i];
    if (a == "--out") o.outDir = v;
    else if (a == "--rings") o.rings = positiveInt("--rings", v, 16);
    else if (a == "--iterations") o.iterations = positiveInt("--iterations", v, 1000);
    else if (a == "--frames") o.frames = positiveInt("--frames", v, 1000000);
    else o.every = positiveInt("--every", v, 1000000);
  }
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parseOptions(argc, argv);
  const std::string& outDir = options.outDir;
  const int rings = options.rings, iterations = options.iterations, frames = options.frames, every = options.every;
  std::error_code ec;
  std::filesystem::create_directories(outDir, ec);
  if (ec) {
    std::fprintf(stderr, "cleave-dumbbell: cannot create %s: %s\n", outDir.c_str(), ec.message().c_str());
    return 1;
  }

  auto mesh = makePaperDumbbell();
  if (!mesh) {
    std::fprintf(stderr, "cleave-dumbbell: %s\n", mesh.error().c_str());
    return 1;
  }
  if (auto w = writeVtu(outDir + "/rest.vtu", *mesh); !w) std::fprintf(stderr, "warning: %s\n", w.error().c_str());
  auto asset = cookBody(*mesh, CookSettings{.density = 1000, .rings = rings});
  if (!asset) {
    std::fprintf(stderr, "cleave-dumbbell: %s\n", asset.error().c_str());
    return 1;
  }
  Body body = Body::create(*asset, demo::dumbbellPullSettings(iterations)).value();
  demo::pinDumbbellPull(body);  // held at the top, pulled down at 0.5 m/s at the bottom
  std::printf("dumbbell: %d particles, %d clusters (%d-ring), %d iterations, %d frames -> %s\n", body.particleCount(),
              body.clusters().count(), rings, iterations, frames, outDir.c_str());
  std::ofstream csv(outDir + "/stats.csv");
  csv << "step,predict_ms,shape_matching_ms,fracture_detection_ms,splitting_ms,fracture_vertices_ms,surface_rebuild_ms,"
         "clusters,clusters_split,particle_groups,fracture_events\n";
  const bool terminal = isatty(fileno(stdout)) != 0;
  const auto start = std::chrono::steady_clock::now();
  for (int frame = 0; frame < frames; ++frame) {
    body.step(1.0 / 60);
    const StepStats& st = body.lastStepStats();
    int groups = 0;
    body.particleGroupIds(&groups);
    csv << frame << ',' << st.predictMs << ',' << st.shapeMatchingMs << ',' << st.fractureDetectionMs << ','
        << st.splittingMs << ',' << st.fractureVerticesMs << ',' << st.surfaceRebuildMs << ',' << body.clusters().count()
        << ',' << st.clustersSplit << ',' << groups << ',' << body.fractureEvents().size() << '\n';
    if (frame % every == 0 || frame == frames - 1) {
      char name[64];
      std::snprintf(name, sizeof name, "/surface_%04d.obj", frame);
      if (!writeSurfaceObj(body.surface(), outDir + name)) {
        std::fprintf(stderr, "cleave-dumbbell: cannot write %s%s\n", outDir.c_str(), name);
        return 1;
      }
    }
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    // On a terminal one line rewritten in place; in a log one line every 10 frames and at the end.
    if (terminal || (frame + 1) % 10 == 0 || frame == frames - 1) {
      std::printf("%sframe %d/%d  %.1f ms/step  clusters %d  pieces moving apart: %d  ETA %.0f s%s", terminal ? "\r" : "",
                  frame + 1, frames, 1000 * elapsed / (frame + 1), body.clusters().count(), groups,
                  elapsed / (frame + 1) * (frames - frame - 1), terminal ? "   " : "\n");
      std::fflush(stdout);
    }
  }
  std::printf("%sdone: %s/stats.csv, %s/surface_*.obj, %s/rest.vtu\n", terminal ? "\n" : "", outDir.c_str(), outDir.c_str(),
              outDir.c_str());
  return 0;
}
