// cleave-bench-fracture: the worst single step of the breaking scenes and its phase split (issue 24's
// acceptance 1), through the same scene files cleave-run reads (demos/scenes/*.json), in a Bullet world:
//
//   the three dumbbell pulls, bunny_ears, ball_wall, sphere_drop (the paper's Fig. 8 sphere, which
//   breaks where it lands under the default coupling), and the shatter box (bench/scenes/shatter.json: a
//   1-ring box of ~5k particles struck hard), with its peak memory; and the shatter again under a fracture budget
//   (maxCracksPerStep 4, maxDivisionPiecesPerStep 2000), its peer in the same run.
//
// One thread. Each scene's steps are Bullet steps (timeStep / substeps); its phases are summed over the
// bodies that stepped; "bullet" is the whole step minus the core phases. Ratios are against the scene's
// own median step, measured in the same run.
//
// usage: cleave-bench-fracture --out DIR [--frames N] [--only NAME] [--set KEY=JSON]
// (N caps each scene's frames; --set adds one scene override, as cleave-run's, to every scene run)
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "cleave/tasks.h"
#include "harness.h"
#include "scene_parser.h"
#include "scene_world.h"

using namespace cleave;
using namespace cleave::bench;

namespace {

struct SceneCase {
  const char* name;
  std::string file;
  std::vector<std::string> overrides;
};

// Resets the peak resident set to the current one (Linux ≥ 4.0: "5" to clear_refs), so that VmHWM
// after a scene is that scene's own peak.
void resetPeakRss() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
}

double corePhasesMs(const StepStats& c) {
  return c.predictMs + c.shapeMatchingMs + c.fractureDetectionMs + c.splittingMs + c.fractureVerticesMs +
         c.surfaceRebuildMs + c.plasticityMs;
}

}  // namespace

int main(int argc, char** argv) {
  checkArgs(argc, argv, "the worst single step of the breaking scenes and its phase split (issue 24, acceptance 1)",
            {{"--out", ArgKind::Text, "directory for fracture_steps.csv (bench/results/local)"},
             {"--frames", ArgKind::Int, "cap on each scene's frames (0: the scene's own)"},
             {"--only", ArgKind::Text, "run only this scene (its name in the CSV's scene column)"},
             {"--set", ArgKind::Text, "one more scene override KEY=JSON, as cleave-run's, for every scene"}});
  const std::string out = argString(argc, argv, "--out", "bench/results/local");
  const int frameCap = argInt(argc, argv, "--frames", 0);
  const std::string only = argString(argc, argv, "--only", "");
  const std::string extra = argString(argc, argv, "--set", "");  // one more scene override, e.g. for a peer run
  std::printf("main thread pinned to CPU %d\n", pinCallingThread());
  const std::string scenes = std::string(CLEAVE_BENCH_SOURCE) + "/../demos/scenes/";
  const std::string own = std::string(CLEAVE_BENCH_SOURCE) + "/scenes/";
  const std::vector<SceneCase> cases = {
      {"dumbbell_1ring_30it", scenes + "dumbbell_1ring_30it.json", {}},
      {"dumbbell_2ring_30it", scenes + "dumbbell_2ring_30it.json", {}},
      {"dumbbell_1ring_5it", scenes + "dumbbell_1ring_5it.json", {}},
      {"bunny_ears", scenes + "bunny_ears.json", {}},
      {"ball_wall", scenes + "ball_wall.json", {}},
      {"sphere_drop", scenes + "sphere_drop.json", {}},
      {"shatter", own + "shatter.json", {}},
      {"shatter_budget", own + "shatter.json",
       {"bodies[0].settings.fracture.maxCracksPerStep=4", "bodies[0].settings.fracture.maxDivisionPiecesPerStep=2000"}},
  };

  if (!only.empty() && std::none_of(cases.begin(), cases.end(), [&](const SceneCase& c) { return c.name == only; })) {
    std::fprintf(stderr, "cleave-bench-fracture: --only %s names no scene; the scenes are:", only.c_str());
    for (const SceneCase& c : cases) std::fprintf(stderr, " %s", c.name);
    std::fprintf(stderr, "\n");
    return 2;
  }
  Csv csv(out + "/fracture_steps.csv",
          "worst single step per scene (one thread, Bullet steps of timeStep/substeps) and its phase split (ms): "
          "detect = fracture detection, split = cluster splitting (with division), divide = tetrahedra division "
          "(part of split), vertices = surface positions, topology = surface rebuild, bullet = the rest of the "
          "world step; worst_over_median = worst step / the scene's median step; cracks/splits/pieces of the "
          "worst step; deferred = steps where a fracture budget was hit; peak_rss_mib = the scene's peak "
          "resident set; topology_total_ms = the topology phase summed over the scene's steps, pinch_vertices_split = "
          "surface vertices split per sheet at pinched edges (summed over the steps)",
          "scene,particles,steps,frames,median_ms,p90_ms,max_ms,worst_step,worst_over_median,detect_ms,split_ms,"
          "divide_ms,vertices_ms,topology_ms,bullet_ms,predict_ms,shape_matching_ms,worst_cracks,worst_splits,"
          "worst_pieces_divided,budget_steps,steps_over_16_7ms,fracture_events,fragments,peak_rss_mib,topology_total_ms,"
          "pinch_vertices_split");
  SerialTaskSystem serial;
  for (const SceneCase& sc : cases) {
    if (!only.empty() && only != sc.name) continue;
    std::vector<std::string> overrides = sc.overrides;
    if (!extra.empty()) overrides.push_back(extra);
    auto scene = run::loadScene(sc.file, overrides);
    if (!scene) {
      std::fprintf(stderr, "%s: %s\n", sc.name, scene.error().c_str());
      return 2;
    }
    if (frameCap > 0) scene->frames = std::min(scene->frames, frameCap);
    resetPeakRss();
    auto world = run::SceneWorld::create(*scene, serial, [](const std::string&) {});
    if (!world) {
      std::fprintf(stderr, "%s: %s\n", sc.name, world.error().c_str());
      return 2;
    }
    run::SceneWorld& w = **world;
    int particles = 0;
    for (int b = 0; b < w.bodyCount(); ++b) particles += w.body(b).particleCount();
    std::vector<double> ms;
    run::WorldStepStats worst;
    int worstStep = -1, budgetSteps = 0, over = 0, events = 0;
    long keptWhole = 0, verticesSplit = 0;
    double topologyTotal = 0;
    const int steps = scene->frames * scene->substeps;
    for (int k = 0; k < steps; ++k) {
      const run::WorldStepStats& st = w.step();
      ms.push_back(st.stepMs);
      events += st.fractureEvents;
      keptWhole += st.core.piecesKeptWhole;
      topologyTotal += st.core.surfaceRebuildMs;
      verticesSplit += st.core.pinchVerticesSplit;
      budgetSteps += (st.core.cracksDeferred > 0 || st.core.piecesDeferred > 0) ? 1 : 0;
      over += st.stepMs > 1000.0 / 60 ? 1 : 0;
      if (worstStep < 0 || st.stepMs > worst.stepMs) {
        worst = st;
        worstStep = k;
      }
    }
    const long peakKiB = peakRssKiB();
    size_t triangles = 0;
    for (int b = 0; b < w.bodyCount(); ++b) triangles += w.body(b).surface().triangles.size();
    const Summary s = summarize(ms);
    const StepStats& c = worst.core;
    const double bullet = std::max(0.0, worst.stepMs - corePhasesMs(c));
    csv.row(fmt("%s,%d,%d,%d,%.4f,%.4f,%.4f,%d,%.2f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%d,%d,%d,%d,%d,%d,%.1f,%.1f,%ld",
                sc.name, particles, steps, scene->frames, s.median, s.p90, s.max, worstStep, s.max / s.median,
                c.fractureDetectionMs, c.splittingMs, c.divisionMs, c.fractureVerticesMs, c.surfaceRebuildMs, bullet,
                c.predictMs, c.shapeMatchingMs, c.cracks, c.clustersSplit, c.piecesDivided, budgetSteps, over, events,
                w.lastStats().fragments, static_cast<double>(peakKiB) / 1024, topologyTotal, verticesSplit));
    std::printf("%-20s %5d particles %4d steps: median %.2f ms, worst %.2f ms at step %d (detect %.2f split %.2f "
                "[divide %.2f] vertices %.2f topology %.2f bullet %.2f), %d over 16.7 ms, %d fragments, peak %.0f MiB, "
                "%zu surface triangles, %ld pieces kept whole, topology %.0f ms in all, %ld vertices split at pinches\n",
                sc.name, particles, steps, s.median, s.max, worstStep, c.fractureDetectionMs, c.splittingMs,
                c.divisionMs, c.fractureVerticesMs, c.surfaceRebuildMs, bullet, over, w.lastStats().fragments,
                static_cast<double>(peakKiB) / 1024, triangles, keptWhole, topologyTotal, verticesSplit);
    std::fflush(stdout);
  }
  return 0;
}
