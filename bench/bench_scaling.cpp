// cleave-bench-scaling: per-particle step time and peak memory at 1k, 10k and 100k particles (T6, T9),
// the threading speed-up is in cleave-bench-paper (T5), and the kernel floor T7: one shape-matching
// iteration against a bare streaming pass over the same membership arrays.
//
// Each size runs in its own child process (this program with --child N), so the peak resident set
// (VmHWM) of one size is not inflated by another; the memory per particle is (peak − the child's
// VmHWM before building anything) / particles, i.e. mesh + asset + body + surface + solver scratch.
// The three sizes run three times over (rounds); T6 is the median of the rounds' ratios.
//
// Scene: a box of about N particles clamped at one end, sagging under gravity (it deforms, so shape
// matching and fracture detection do real work), its particles numbered in slabs across its length
// (ParticleOrder::Slabs, as the paper bench's dumbbell), 2 rings, 10 iterations, warm-started
// quaternion, fracture and surfaces on.
//
// Then the rotation methods against each other (rotation_methods.csv): per cluster-iteration on the dumbbell
// and in a scene of 200 small spinning boxes.
//
// usage: cleave-bench-scaling --out DIR [--steps N]   (the 100k box is capped at N/5 timed steps)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "harness.h"
#include "scenes.h"
#include "streaming_pass.h"

using namespace cleave;
using namespace cleave::bench;

namespace {

int child(int particles, int steps) {
  pinCallingThread();
  const long baseline = peakRssKiB();
  const int cells = std::max(1, static_cast<int>(std::lround(std::cbrt(particles / 2.0))) - 1);
  const double h = 0.02;  // m per cell
  auto mesh = makeBox(Vec3(cells * 2 * h, cells * h, cells * h), Eigen::Vector3i(2 * cells, cells, cells));
  // (2·cells × cells × cells cubes: (2c+1)(c+1)² ≈ N particles for c = cbrt(N/2))
  if (!mesh) return 1;
  const double t0 = nowMs();
  // The mesh moves into the asset (cookBody takes it by value): a copy kept here would count the
  // mesh twice, and the measure is one body's mesh + asset + body + surface + scratch.
  auto asset = cookBody(std::move(*mesh), CookSettings{.density = 1000, .rings = 2, .particleOrder = ParticleOrder::Slabs}).value();
  const double cookMs = nowMs() - t0;
  BodySettings s;
  s.iterations = 10;
  s.rotationMethod = RotationMethod::WarmQuaternion;
  // Fracture detection and surfaces on, but too tough to break: the box sags far enough to shatter at
  // toughness 0.2 (measured 0.6 s/step at 1k particles), and scaling is about the solver, not the shards.
  s.fracture.enabled = true;
  s.fracture.toughness = 10;
  s.fracture.deformationLimit = 20;
  Body body = Body::create(asset, s).value();
  const double minX = -cells * h;
  for (int i = 0; i < body.particleCount(); ++i)
    if (asset->mesh.rest[i].x() < minX + 1e-9) body.pin(i);
  std::vector<double> ms;
  for (int k = 0; k < steps + 2; ++k) {
    const double a = nowMs();
    body.step(1.0 / 60);
    if (k >= 2) ms.push_back(nowMs() - a);  // two warm-up steps (the first builds the surface)
  }
  const Summary t = summarize(ms);
  const long peak = peakRssKiB();
  std::printf("RESULT %d %d %.4f %.4f %.4f %ld %ld %.1f %d\n", body.particleCount(), asset->clusters.count(), t.median,
              t.p10, t.p90, peak, baseline, cookMs, t.count);
  return 0;
}

struct SizeResult {
  int particles = 0, clusters = 0, steps = 0;
  double median = 0, p10 = 0, p90 = 0, cookMs = 0;
  long peak = 0, baseline = 0;
  double usPerParticle() const { return 1000 * median / particles; }
  double bytesPerParticle() const { return 1024.0 * static_cast<double>(peak - baseline) / particles; }
};

bool runChild(const char* self, int particles, int steps, SizeResult& r) {
  const std::string cmd = fmt("'%s' --child %d --steps %d", self, particles, steps);
  std::FILE* p = popen(cmd.c_str(), "r");
  if (!p) return false;
  char line[512];
  bool ok = false;
  while (std::fgets(line, sizeof line, p))
    if (std::sscanf(line, "RESULT %d %d %lf %lf %lf %ld %ld %lf %d", &r.particles, &r.clusters, &r.median, &r.p10,
                    &r.p90, &r.peak, &r.baseline, &r.cookMs, &r.steps) == 9)
      ok = true;
  return pclose(p) == 0 && ok;
}

// T7 on the paper dumbbell (1 ring, as T1): the solver's shape-matching time per iteration against the
// bare pass over body.clusters().
struct KernelResult {
  double iterationMs = 0, passMs = 0;
  double bytes = 0, triadBytesPerMs = 0;  // the honest floor: bytes one iteration must move / triad bandwidth
  double floorMs() const { return triadBytesPerMs > 0 ? bytes / triadBytesPerMs : 0; }
};
KernelResult kernels(RotationMethod rotation, int steps) {
  const TetMesh& mesh = paperDumbbell();
  auto asset = cookBody(mesh, CookSettings{.density = 1000, .rings = 1}).value();
  BodySettings s;
  s.iterations = 10;
  s.rotationMethod = rotation;
  Body body = Body::create(asset, s).value();
  for (int i = 0; i < body.particleCount(); ++i)
    if (dumbbellRole(mesh.rest[i]) > 0) body.pin(i);
  std::vector<double> sm;
  for (int k = 0; k < steps + 10; ++k) {
    body.step(1.0 / 60);
    if (k >= 10) sm.push_back(body.lastStepStats().shapeMatchingMs / s.iterations);
  }
  StreamingPassData data = prepareStreamingPass(body.clusters(), mesh.rest, body.masses(), body.positions());
  std::vector<double> pass;
  volatile double sink = 0;
  for (int k = 0; k < steps * s.iterations / 2 + 10; ++k) {
    const double a = nowMs();
    sink = sink + streamingPass(body.clusters(), data);
    if (k >= 10) pass.push_back(nowMs() - a);
  }
  const std::size_t bytes = iterationBytes(body.clusters(), data);
  return {summarize(sm).median, summarize(pass).median, static_cast<double>(bytes), triadBytesPerMs(bytes, 200)};
}

const char* methodName(RotationMethod m) {
  return m == RotationMethod::Svd ? "svd" : m == RotationMethod::WarmQuaternion ? "warm-quaternion" : "warm-newton";
}

// The many-small-bodies scene: 200 boxes of 0.3 m, 3 × 3 × 3 cells (64 particles), 1 ring, 10 iterations,
// each stretched 10 % along a random axis and spinning at 3 rad/s about another, in free fall (no
// ground: the core alone), so every cluster turns and deforms each step. Returns the median over steps
// of the summed shape-matching time of the 200 bodies (ms a step).
double boxesShapeMatchingMs(RotationMethod rotation, int steps) {
  auto mesh = makeBox(Vec3(0.3, 0.3, 0.3), Eigen::Vector3i(3, 3, 3)).value();
  auto asset = cookBody(std::move(mesh), CookSettings{.density = 1000, .rings = 1}).value();
  BodySettings s;
  s.iterations = 10;
  s.rotationMethod = rotation;
  std::vector<Body> bodies;
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 1);
  for (int b = 0; b < 200; ++b) {
    Body body = Body::create(asset, s).value();
    const Vec3 stretch = Vec3(n(rng), n(rng), n(rng)).normalized(), axis = Vec3(n(rng), n(rng), n(rng)).normalized();
    for (int i = 0; i < body.particleCount(); ++i) {
      const Vec3 x = body.positions()[i];
      body.setPosition(i, x + 0.1 * stretch.dot(x) * stretch);
      body.setVelocity(i, 3.0 * axis.cross(x));
    }
    bodies.push_back(std::move(body));
  }
  std::vector<double> ms;
  for (int k = 0; k < steps + 5; ++k) {
    double sum = 0;
    for (Body& body : bodies) {
      body.step(1.0 / 60);
      sum += body.lastStepStats().shapeMatchingMs;
    }
    if (k >= 5) ms.push_back(sum);
  }
  return summarize(ms).median;
}

}  // namespace

int main(int argc, char** argv) {
  checkArgs(argc, argv, "per-particle step time and peak memory at 1k, 10k and 100k particles (T6, T9) and the kernel floor (T7)",
            {{"--out", ArgKind::Text, "directory for the CSVs (bench/results/local)"},
             {"--steps", ArgKind::Int, "timed steps per size (100; the 100k box N/5)"},
             {"--kernels-only", ArgKind::Flag, "T7 alone"},
             {"--child", ArgKind::Int, "internal: run one size in this process"}});
  const int steps = argInt(argc, argv, "--steps", 100);
  if (argFlag(argc, argv, "--child")) return child(argInt(argc, argv, "--child", 1000), steps);
  std::printf("main thread pinned to CPU %d\n", pinCallingThread());
  const std::string out = argString(argc, argv, "--out", "bench/results/local");

  // Three rounds of the three sizes, each in its own child: the VM drifts between fast and slow spells
  // over minutes, so T6 is the median of the rounds' own 100k / 10k ratios (the sizes of a round run
  // back to back), and T9 the largest of the rounds' 100k memory figures.
  const bool kernelsOnly = argFlag(argc, argv, "--kernels-only");  // T7 alone (skips the T6/T9 rounds)
  constexpr int kRounds = 3;
  Csv csv(out + "/scaling.csv",
          "box clamped at one end under gravity, particles in slabs (ParticleOrder::Slabs), 2 rings, 10 it, warm quaternion, fracture detection + surfaces on (toughness 10: no breaking), 1 thread; "
          "one child process per size, three rounds of the sizes; bytes_per_particle = (VmHWM after the run - VmHWM at child start) / particles",
          "round,particles,clusters,timed_steps,median_ms,p10_ms,p90_ms,us_per_particle,cook_ms,peak_kib,baseline_kib,"
          "bytes_per_particle");
  std::vector<double> ratios;
  double t9 = -1;
  bool have = true;
  for (int round = 1; round <= (kernelsOnly ? 0 : kRounds); ++round) {
    std::vector<SizeResult> results;
    for (int n : {1000, 10000, 100000}) {
      SizeResult r;
      const int s = n >= 100000 ? std::max(10, steps / 5) : steps;  // the 100k box: capped to keep the suite short
      if (!runChild(argv[0], n, s, r)) {
        std::fprintf(stderr, "scaling: the %d-particle child failed\n", n);
        results.push_back(r);
        continue;
      }
      csv.row(fmt("%d,%d,%d,%d,%.4f,%.4f,%.4f,%.4f,%.1f,%ld,%ld,%.0f", round, r.particles, r.clusters, r.steps, r.median,
                  r.p10, r.p90, r.usPerParticle(), r.cookMs, r.peak, r.baseline, r.bytesPerParticle()));
      std::printf("round %d: %6d particles: %.2f ms/step (%.3f us/particle), %.0f B/particle\n", round, r.particles,
                  r.median, r.usPerParticle(), r.bytesPerParticle());
      std::fflush(stdout);
      results.push_back(r);
    }
    if (results[1].particles > 0 && results[2].particles > 0) {
      ratios.push_back(results[2].usPerParticle() / results[1].usPerParticle());
      t9 = std::max(t9, results[2].bytesPerParticle());
    } else {
      have = false;
    }
  }
  std::sort(ratios.begin(), ratios.end());
  have = have && !ratios.empty();
  const double t6 = have ? ratios[ratios.size() / 2] : -1;
  std::printf("T6 per round:");
  for (double r : ratios) std::printf(" %.3f", r);
  std::printf(" (ascending; T6 is the median)\n");

  Csv kcsv(out + "/kernels.csv",
           "paper dumbbell 1 ring 10 it pinned under gravity: shape-matching time per iteration (median over steps) "
           "vs the bare streaming pass (centre, Apq, goal accumulation, no rotation) over the same Clusters arrays",
           "rotation,iteration_ms,bare_pass_ms,ratio");
  const KernelResult kq = kernels(RotationMethod::WarmQuaternion, steps);
  kcsv.row(fmt("warm-quaternion,%.5f,%.5f,%.3f", kq.iterationMs, kq.passMs, kq.iterationMs / kq.passMs));
  const KernelResult ks = kernels(RotationMethod::Svd, std::max(20, steps / 4));
  kcsv.row(fmt("svd,%.5f,%.5f,%.3f", ks.iterationMs, ks.passMs, ks.iterationMs / ks.passMs));
  std::printf("T7: iteration %.4f ms (quaternion), %.4f ms (SVD), bare pass %.4f ms\n", kq.iterationMs, ks.iterationMs,
              kq.passMs);

  // The default rotation (warm Newton) against the warm quaternion (3 iterations, its default) and the
  // SVD: cost per cluster-iteration in the dumbbell's shape matching and in the 200-box scene. Methods
  // alternate over five rounds (the VM's speed drifts); each ratio is the median of the rounds' ratios.
  {
    const int clusters = cookBody(paperDumbbell(), CookSettings{.density = 1000, .rings = 1}).value()->clusters.count();
    const RotationMethod methods[] = {RotationMethod::WarmQuaternion, RotationMethod::WarmNewton, RotationMethod::Svd};
    constexpr int kMethodRounds = 5;
    std::vector<double> iteration[3], boxes[3], iterationRatio[3], boxesRatio[3];
    for (int round = 0; round < kMethodRounds; ++round)
      for (int m = 0; m < 3; ++m) {
        const bool svd = methods[m] == RotationMethod::Svd;
        iteration[m].push_back(kernels(methods[m], svd ? std::max(20, steps / 4) : steps).iterationMs);
        boxes[m].push_back(boxesShapeMatchingMs(methods[m], svd ? 10 : 30));
        iterationRatio[m].push_back(iteration[m].back() / iteration[0].back());
        boxesRatio[m].push_back(boxes[m].back() / boxes[0].back());
      }
    Csv rcsv(out + "/rotation_methods.csv",
             "shape-matching cost by rotation method: (a) paper dumbbell 1 ring 10 it pinned under gravity, per "
             "cluster-iteration (median over steps); (b) 200 boxes of 64 particles (3x3x3 cells, 1 ring, 10 it) "
             "stretched 10 % and spinning at 3 rad/s in free fall, shape-matching ms a step summed over the bodies; "
             "5 rounds alternating the methods, medians; ratios are medians of each round's ratio to the warm quaternion",
             "rotation,dumbbell_clusters,dumbbell_ns_per_cluster_iteration,dumbbell_vs_warm_quaternion,boxes200_ms_per_step,"
             "boxes200_vs_warm_quaternion");
    for (int m = 0; m < 3; ++m) {
      const double it = summarize(iteration[m]).median, bx = summarize(boxes[m]).median;
      const double ir = summarize(iterationRatio[m]).median, br = summarize(boxesRatio[m]).median;
      rcsv.row(fmt("%s,%d,%.2f,%.3f,%.3f,%.3f", methodName(methods[m]), clusters, 1e6 * it / clusters, ir, bx, br));
      std::printf("rotation %-15s: %.2f ns per cluster-iteration (x%.3f), 200 boxes %.3f ms a step (x%.3f)\n",
                  methodName(methods[m]), 1e6 * it / clusters, ir, bx, br);
    }
  }
  // The honest floor (issue 30): the bare pass is plain scalar code and slower than the vectorised
  // iteration, so it bounds nothing; bytes moved / a triad's bandwidth on arrays of the same size does.
  std::printf("T7 floor: %.0f KiB per iteration at %.1f GB/s (triad, same size) = %.4f ms; iteration / floor %.2f, "
              "bare pass / floor %.2f\n",
              kq.bytes / 1024, kq.triadBytesPerMs * 1e-6, kq.floorMs(), kq.iterationMs / kq.floorMs(),
              kq.passMs / kq.floorMs());
  Csv fcsv(out + "/kernels_floor.csv",
           "T7's honest floor: bytes one iteration must move (each array once per pass) / bandwidth of a STREAM-like "
           "triad over arrays of the same total size, same machine",
           "rotation,iteration_ms,bare_pass_ms,bytes,triad_gb_s,floor_ms,iteration_over_floor,bare_pass_over_floor");
  fcsv.row(fmt("warm-quaternion,%.5f,%.5f,%.0f,%.2f,%.5f,%.3f,%.3f", kq.iterationMs, kq.passMs, kq.bytes,
               kq.triadBytesPerMs * 1e-6, kq.floorMs(), kq.iterationMs / kq.floorMs(), kq.passMs / kq.floorMs()));

  Csv targets(out + "/targets_scaling.csv", "", "id,measure,value,target,met");
  const double t7 = kq.iterationMs / kq.passMs;
  targets.row(fmt("T6,per-particle step time 100k / 10k particles (box 2-ring 10 it; median of 3 rounds),%.4g,<= 1.2,%s", t6,
                  have && t6 <= 1.2 ? "yes" : "no"));
  targets.row(fmt("T7,one shape-matching iteration (warm quaternion) / bare streaming pass (dumbbell 1-ring),%.4g,<= 1.5,%s",
                  t7, t7 <= 1.5 ? "yes" : "no"));
  targets.row(fmt("T9,peak memory per particle at 100k particles (bytes; largest of 3 rounds),%.0f,<= 2048,%s", t9,
                  have && t9 <= 2048 ? "yes" : "no"));
  std::printf("T6 %.3g  T7 %.3g  T9 %.0f B\n", t6, t7, t9);
  return 0;
}
