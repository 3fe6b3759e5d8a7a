// cleave-bench-cracks: the same crack through bars of 1×, 2× and 4× the particle count (issue 24,
// acceptance 3: ≤ 1.2× and ≤ 1.5× the 1× cost).
//
//   bars:  0.2 × 0.2 m cross-section, 0.8, 1.6 and 3.2 m long, cells of 0.05 m (the same cell size), 1 and
//          2 rings, no gravity, the dumbbell pull's settings (30 iterations, toughness 0.2, limit 0.6,
//          crack surfaces on)
//   pull:  every particle more than 0.1 m from the middle is pinned, those on one side still and those on
//          the other moving away at 0.5 m/s, so only the middle 0.2 m deforms: the same band, the same
//          crack, whatever the length; 1/60 s steps until the bar is in two particle groups (at most 90)
//   rows:  per bar and round, the whole run's step time, its fracture work (detection, splitting with the
//          division, crack vertices, surface rebuild), the worst step, the events and the pieces; ratios to
//          the 0.8 m bar of the same ring size, medians over the rounds (the lengths interleaved per round)
//
// One thread. usage: cleave-bench-cracks --out DIR [--rounds R]   (R rounds, 5)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "harness.h"
#include "scenes.h"

using namespace cleave;
using namespace cleave::bench;

namespace {

constexpr double kCell = 0.05;      // m
constexpr double kBand = 0.125;     // m: half the free middle band (between lattice planes: x = ±0.1 m are free)
constexpr double kPullSpeed = 0.5;  // m/s
constexpr int kMaxSteps = 90;

struct Run {
  int particles = 0, steps = 0, groups = 0, events = 0;
  long pieces = 0;
  double stepMs = 0, fractureMs = 0, worstMs = 0;  // sums over the run, and the worst step
  double detectionMs = 0, splittingMs = 0, verticesMs = 0, topologyMs = 0;  // the fracture work's parts
};

Run pullBar(double length, int rings) {
  auto asset = cookBody(makeBox(Vec3(length, 0.2, 0.2), kCell).value(), CookSettings{.density = 1000, .rings = rings}).value();
  Body body = Body::create(asset, dumbbellPullSettings(30)).value();
  for (int i = 0; i < body.particleCount(); ++i) {
    const double x = body.positions()[i].x();
    if (x < -kBand) (void)body.pin(i);
    if (x > kBand) (void)body.pin(i, Vec3(kPullSpeed, 0, 0));
  }
  body.prepareFracture();
  Run r;
  r.particles = body.particleCount();
  for (int k = 0; k < kMaxSteps && r.groups < 2; ++k) {
    const double t0 = nowMs();
    body.step(1.0 / 60);
    const double ms = nowMs() - t0;
    const StepStats& s = body.lastStepStats();
    r.stepMs += ms;
    r.worstMs = std::max(r.worstMs, ms);
    r.fractureMs += s.fractureDetectionMs + s.splittingMs + s.fractureVerticesMs + s.surfaceRebuildMs;
    r.detectionMs += s.fractureDetectionMs;
    r.splittingMs += s.splittingMs;
    r.verticesMs += s.fractureVerticesMs;
    r.topologyMs += s.surfaceRebuildMs;
    r.events += static_cast<int>(body.fractureEvents().size());
    r.steps = k + 1;
    body.particleGroupIds(&r.groups);
  }
  r.pieces = static_cast<long>(body.surface().triangles.size());
  return r;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  checkArgs(argc, argv, "the same crack through bars of 1x, 2x and 4x the particle count (issue 24, acceptance 3)",
            {{"--out", ArgKind::Text, "directory for crack_scaling.csv (bench/results/local)"},
             {"--rounds", ArgKind::Int, "rounds (5)"}});
  const std::string out = argString(argc, argv, "--out", "bench/results/local");
  const int rounds = argInt(argc, argv, "--rounds", 5);
  std::printf("main thread pinned to CPU %d\n", pinCallingThread());
  Csv csv(out + "/crack_scaling.csv",
          "issue 24 acceptance 3: the same crack through bars 0.8/1.6/3.2 m long (0.2 x 0.2 m, 0.05 m cells), only the "
          "middle 0.2 m free (the rest pinned, one side pulled at 0.5 m/s), 30 it, toughness 0.2, limit 0.6, surfaces on, "
          "1/60 s steps until two particle groups; ms summed over the run; fracture = detection + splitting + crack "
          "vertices + surface rebuild; surface_triangles at the end; one thread",
          "round,rings,length_m,particles,steps,groups,events,surface_triangles,step_ms,fracture_ms,detection_ms,splitting_ms,"
          "crack_vertices_ms,topology_ms,worst_step_ms");
  const double lengths[] = {0.8, 1.6, 3.2};
  for (int rings : {1, 2}) {
    std::vector<double> step[3], fracture[3], detection[3], splitting[3], topology[3], worst[3];
    Run last[3];
    (void)pullBar(lengths[0], rings);  // warm-up: first-touch pages and caches outside the rows
    for (int round = 1; round <= rounds; ++round)
      for (int l = 0; l < 3; ++l) {
        const Run r = pullBar(lengths[l], rings);
        last[l] = r;
        step[l].push_back(r.stepMs);
        fracture[l].push_back(r.fractureMs);
        detection[l].push_back(r.detectionMs);
        splitting[l].push_back(r.splittingMs);
        topology[l].push_back(r.topologyMs);
        worst[l].push_back(r.worstMs);
        csv.row(fmt("%d,%d,%.1f,%d,%d,%d,%d,%ld,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f", round, rings, lengths[l], r.particles,
                    r.steps, r.groups, r.events, r.pieces, r.stepMs, r.fractureMs, r.detectionMs, r.splittingMs, r.verticesMs,
                    r.topologyMs, r.worstMs));
      }
    for (int l = 0; l < 3; ++l) {
      const Run& r = last[l];
      std::printf("%d-ring %.1f m bar: %5d particles, %2d steps, %d groups, %3d events, %6ld surface triangles; "
                  "run %8.2f ms (x%.2f), fracture %8.2f ms (x%.2f: detection %.2f, splitting %.2f, topology %.2f ms), "
                  "worst step %6.2f ms (x%.2f)\n",
                  rings, lengths[l], r.particles, r.steps, r.groups, r.events, r.pieces, median(step[l]),
                  median(step[l]) / median(step[0]), median(fracture[l]), median(fracture[l]) / median(fracture[0]),
                  median(detection[l]), median(splitting[l]), median(topology[l]), median(worst[l]),
                  median(worst[l]) / median(worst[0]));
    }
  }
  return 0;
}
