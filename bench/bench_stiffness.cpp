// cleave-bench-stiffness: stiffness per millisecond. Cost against sag for cleave's settings (rings,
// iterations, substeps) and for btSoftBody at several iteration counts, all in one run, on two scenes:
//   sag:        the paper dumbbell (2,489 particles), its 98 top particles pinned, gravity on, undamped,
//               fracture off, 60 steps of 1/60 s; the bottom ball's mean drop after 1 s (m) and the median
//               step (ms), as the Jolt comparison of issue 31 was measured;
//   cantilever: the sweep's 0.4 m clamped box (damped to settle), its tip sag against a converged
//               reference of many substeps (kRefSubsteps × kRefIterations, per ring size).
// Each cleave row is stepped interleaved with a fresh btSoftBody 30-iteration peer on the same pinned
// dumbbell, so its cost is also given as a ratio to that peer measured at the same moment (the Jolt
// figures are ratios to the same peer). Then, per Jolt reference sag, the cheapest cleave setting at or
// under it, and whether that setting still breaks in the dumbbell pull with crack surfaces.
//
// usage: cleave-bench-stiffness --out DIR [--steps N]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "bullet_peers.h"
#include "cleave/thread_pool.h"
#include "harness.h"
#include "scenes.h"

using namespace cleave;
using namespace cleave::bench;

namespace {

constexpr double kDt = 1.0 / 60;
constexpr int kRefSubsteps = 200, kRefIterations = 4;  // the converged (stiff) reference per ring size

// Jolt Physics 5.5.1 on the same pinned dumbbell (issue 31): iterations, sag (m), step / btSoftBody-30 step.
struct JoltPoint {
  int iterations;
  double sag, ratio;
};
constexpr JoltPoint kJolt[] = {{30, 0.0032, 2.53}, {5, 0.107, 0.42}, {3, 0.266, 0.26}};

struct Config {
  int rings = 1, iterations = 1, substeps = 1;
  RotationMethod rotation = RotationMethod::WarmNewton;
  int quaternionIterations = 3;  // RotationMethod::WarmQuaternion only
};
std::string rotationName(const Config& c) {
  if (c.rotation == RotationMethod::WarmQuaternion) return fmt("warm-quaternion-%d", c.quaternionIterations);
  return c.rotation == RotationMethod::Svd ? "svd" : "warm-newton";
}

BodySettings settingsOf(const Config& c) {
  BodySettings s;
  s.iterations = c.iterations;
  s.substeps = c.substeps;
  s.rotationMethod = c.rotation;
  s.quaternionIterations = c.quaternionIterations;
  return s;
}

// The pinned dumbbell for btSoftBody: the same mesh, mass, pins and gravity.
PeerSetup sagPeerSetup(int iterations) {
  const TetMesh& mesh = paperDumbbell();
  PeerSetup p;
  p.totalMass = cookedAsset(mesh, 1)->totalMass;
  p.iterations = iterations;
  p.role.resize(mesh.vertexCount());
  for (int i = 0; i < mesh.vertexCount(); ++i) p.role[i] = dumbbellRole(mesh.rest[i]) > 0 ? 1 : 0;
  return p;
}

// Mean drop (m) of the bottom ball's particles, given each particle's position.
template <class Position>
double bottomSag(const Position& position) {
  const TetMesh& mesh = paperDumbbell();
  double sum = 0;
  int n = 0;
  for (int i = 0; i < mesh.vertexCount(); ++i)
    if (dumbbellRole(mesh.rest[i]) < 0) {
      sum += mesh.rest[i].y() - position(i).y();
      ++n;
    }
  return sum / n;
}

// Median of a[k] / b[k]: on a shared machine the load moves within a run, and a step and its peer's
// step taken right after it see the same load.
double medianRatio(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> r;
  for (size_t k = 0; k < a.size(); ++k) r.push_back(a[k] / b[k]);
  return summarize(r).median;
}

struct SagRun {
  Summary time, peerTime;  // ms per step: this setting's, and its interleaved btSoftBody-30 peer's
  double ratio = 0;        // median over the steps of (this step / the peer's step right after it)
  double sag = 0;          // m after 1 s
  double meanSag = 0;      // m, mean over the second half second (the snapshot oscillates, undamped)
};

SagRun cleaveSag(const Config& c, int steps, TaskSystem& tasks) {
  Body body = Body::create(cookedAsset(paperDumbbell(), c.rings), settingsOf(c)).value();
  const auto& rest = body.asset().mesh.rest;
  for (int i = 0; i < body.particleCount(); ++i)
    if (dumbbellRole(rest[i]) > 0) body.pin(i);
  auto peer = makeSoftBodyPeer(paperDumbbell(), sagPeerSetup(30));
  std::vector<double> ms, peerMs;
  SagRun r;
  int tail = 0;
  for (int k = 0; k < steps; ++k) {
    const double t0 = nowMs();
    body.step(kDt, tasks);
    ms.push_back(nowMs() - t0);
    peerMs.push_back(peer->step(kDt));
    if (2 * k >= steps) {
      r.meanSag += bottomSag([&](int i) { return body.positions()[i]; });
      ++tail;
    }
  }
  r.time = summarize(ms);
  r.peerTime = summarize(peerMs);
  r.ratio = medianRatio(ms, peerMs);
  r.sag = bottomSag([&](int i) { return body.positions()[i]; });
  r.meanSag /= tail;
  if (body.isFrozen()) r.sag = r.meanSag = NAN;
  return r;
}

SagRun softBodySag(int iterations, int steps) {
  auto peer = makeSoftBodyPeer(paperDumbbell(), sagPeerSetup(iterations));
  auto reference = makeSoftBodyPeer(paperDumbbell(), sagPeerSetup(30));
  std::vector<double> ms, refMs;
  SagRun r;
  int tail = 0;
  for (int k = 0; k < steps; ++k) {
    ms.push_back(peer->step(kDt));
    refMs.push_back(reference->step(kDt));
    if (2 * k >= steps) {
      r.meanSag += bottomSag([&](int i) { return peer->node(i); });
      ++tail;
    }
  }
  r.time = summarize(ms);
  r.peerTime = summarize(refMs);
  r.ratio = medianRatio(ms, refMs);
  r.sag = bottomSag([&](int i) { return peer->node(i); });
  r.meanSag /= tail;
  if (peer->check().verdict() != "ok") std::printf("btSoftBody %d it: %s\n", iterations, peer->check().verdict().c_str());
  return r;
}

double cantileverSag(const Config& c, TaskSystem& tasks) {
  return cantileverSteadySag(settingsOf(c), c.rings, kDt, tasks);
}

// The dumbbell pull with fracture and crack surfaces (1.5 s at most): when it first separates (s, −1 if
// never) and its crack (fracture-kind) triangles at the end.
struct PullResult {
  double fractureTime = -1;
  int crackTriangles = 0, fragments = 0;
};
PullResult pull(const Config& c, TaskSystem& tasks) {
  BodySettings s = dumbbellPullSettings(c.iterations, c.rotation);
  s.substeps = c.substeps;
  Body body = Body::create(cookedAsset(paperDumbbell(), c.rings), s).value();
  pinDumbbellPull(body);
  PullResult r;
  for (int k = 0; k < 90 && r.fractureTime < 0; ++k) {
    body.step(kDt, tasks);
    int groups = 0;
    body.particleGroupIds(&groups);
    if (groups >= 2) r.fractureTime = (k + 1) * kDt;
  }
  const BodySurface& surface = body.surface();
  r.crackTriangles = static_cast<int>(std::count(surface.faceKind.begin(), surface.faceKind.end(), SurfaceFaceKind::Fracture));
  r.fragments = surface.fragmentCount;
  return r;
}

// Fracture tested once per step (substeps N at dt) against once per substep (the same solves as N steps
// of dt/N with substeps 1, which test after each): the pull's first separation (s), the median frame
// (1/60 s) cost (ms) and its fracture part (detection and splitting), until separation.
struct FractureCadence {
  double fractureTime = -1, frameMs = 0, fractureMs = 0;
};
FractureCadence pullCadence(const Config& c, bool perSubstep, TaskSystem& tasks) {
  BodySettings s = dumbbellPullSettings(c.iterations, c.rotation);
  s.substeps = perSubstep ? 1 : c.substeps;
  const int stepsPerFrame = perSubstep ? c.substeps : 1;
  Body body = Body::create(cookedAsset(paperDumbbell(), c.rings), s).value();
  pinDumbbellPull(body);
  body.prepareFracture();
  std::vector<double> frame, fracture;
  FractureCadence r;
  for (int f = 0; f < 90 && r.fractureTime < 0; ++f) {
    double ms = 0, fr = 0;
    for (int k = 0; k < stepsPerFrame; ++k) {
      const double t0 = nowMs();
      body.step(kDt / stepsPerFrame, tasks);
      ms += nowMs() - t0;
      fr += body.lastStepStats().fractureDetectionMs + body.lastStepStats().splittingMs;
      int groups = 0;
      body.particleGroupIds(&groups);
      if (groups >= 2 && r.fractureTime < 0) r.fractureTime = (f * stepsPerFrame + k + 1) * kDt / stepsPerFrame;
    }
    if (f > 0) {
      frame.push_back(ms);
      fracture.push_back(fr);
    }
  }
  r.frameMs = summarize(frame).median;
  r.fractureMs = summarize(fracture).median;
  return r;
}

struct Row {
  std::string solver;  // "cleave" or "btSoftBody"
  Config c;
  SagRun sag;
  double ratio = 0;  // median over the steps of step / btSoftBody-30 step (see medianRatio)
  // The larger of that and the ratio of the two medians: the ratio the Jolt comparison uses (on a loaded
  // machine the two differ, and the comparison should not rest on the kinder one).
  double worstRatio() const { return std::max(ratio, sag.time.median / sag.peerTime.median); }
  double cantilever = -1, cantileverError = -1;
};

}  // namespace

int main(int argc, char** argv) {
  checkArgs(argc, argv, "stiffness per millisecond: cost against sag for cleave's settings and btSoftBody",
            {{"--out", ArgKind::Text, "directory for the CSVs (bench/results/local)"},
             {"--steps", ArgKind::Int, "steps per run (60)"}});
  const std::string out = argString(argc, argv, "--out", "bench/results/local");
  const int steps = argInt(argc, argv, "--steps", 60);
  SerialTaskSystem serial;
  ThreadPoolTaskSystem pool(2);  // accuracy-only runs (bit-identical for any thread count)
  std::printf("main thread pinned to CPU %d\n", pinCallingThread());
  int pinned = 0;
  for (const Vec3& r : paperDumbbell().rest) pinned += dumbbellRole(r) > 0;
  std::printf("pinned dumbbell: %d particles, %d pinned\n", paperDumbbell().vertexCount(), pinned);

  std::vector<Config> configs;
  for (int rings : {1, 2, 3, 5}) {
    for (int it : {1, 2, 3, 5, 10, 30}) configs.push_back({rings, it, 1});
    for (int sub : {2, 3, 5, 10, 20, 30}) configs.push_back({rings, 1, sub});
    for (int sub : {3, 5, 10}) configs.push_back({rings, 2, sub});
  }
  configs.push_back({5, 60, 1});  // the accurate preset before issue 31
  // The issue's own cleave rows (warm quaternion), to check this program measures what it measured.
  configs.push_back({1, 30, 1, RotationMethod::WarmQuaternion});
  configs.push_back({2, 30, 1, RotationMethod::WarmQuaternion});
  configs.push_back({1, 5, 1, RotationMethod::WarmQuaternion});
  // A candidate for more stiffness per ms: with small substeps the last rotation is a close warm start, so
  // one quaternion step per pass may do (a third of the default rotation's work).
  for (int rings : {1, 2})
    for (int sub : {5, 10, 20, 30}) configs.push_back({rings, 1, sub, RotationMethod::WarmQuaternion, 1});

  std::map<int, double> reference;
  for (int rings : {1, 2, 3, 5}) reference[rings] = cantileverSag({rings, kRefIterations, kRefSubsteps}, pool);

  std::vector<Row> rows;
  for (int it : {1, 2, 3, 5, 10, 30, 60}) {
    Row r{"btSoftBody", {0, it, 1}, softBodySag(it, steps)};
    r.ratio = r.sag.ratio;
    rows.push_back(r);
    std::printf("btSoftBody %2d it: %6.3f ms (%.3f x btSoftBody-30), sag %.4g m\n", it, r.sag.time.median, r.ratio, r.sag.sag);
    std::fflush(stdout);
  }
  for (const Config& c : configs) {
    Row r{"cleave", c, cleaveSag(c, steps, serial)};
    r.ratio = r.sag.ratio;
    r.cantilever = cantileverSag(c, pool);
    r.cantileverError = std::fabs(r.cantilever - reference[c.rings]);
    rows.push_back(r);
    std::printf("cleave %d-ring %2d it x %2d substeps %-15s: %6.3f ms (%.3f x btSoftBody-30 %.3f ms), sag %.4g m "
                "(mean %.4g), cantilever %.4g m\n",
                c.rings, c.iterations, c.substeps, rotationName(c).c_str(), r.sag.time.median, r.ratio,
                r.sag.peerTime.median, r.sag.sag, r.sag.meanSag, r.cantilever);
    std::fflush(stdout);
  }

  Csv csv(out + "/stiffness.csv",
          fmt("stiffness per ms. sag scene: paper dumbbell, 98 top particles pinned, gravity, undamped, fracture off, %d "
              "steps of 1/60 s on 1 thread; step_ms = median step; ratio = median over the steps of each step / the step "
              "of a btSoftBody 30-iteration peer stepped right after it (peer_ms: that peer's median); sag_m = bottom ball's mean drop at the end; "
              "ratio_of_medians = step_ms / peer_ms; mean_sag_m = its mean over the second half; cantilever_m = tip sag of the 0.4 m clamped box (damped), "
              "cantilever_error_m = |that - the %d-substep x %d-iteration reference of its ring size|",
              steps, kRefSubsteps, kRefIterations),
          "solver,rings,iterations,substeps,rotation,step_ms,step_p10_ms,step_p90_ms,peer_ms,ratio,ratio_of_medians,sag_m,mean_sag_m,"
          "cantilever_m,cantilever_error_m");
  for (const Row& r : rows)
    csv.row(fmt("%s,%d,%d,%d,%s,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.5g,%.5g,%.5g,%.4g", r.solver.c_str(), r.c.rings,
                r.c.iterations, r.c.substeps, r.solver == "cleave" ? rotationName(r.c).c_str() : "-", r.sag.time.median,
                r.sag.time.p10, r.sag.time.p90, r.sag.peerTime.median, r.ratio, r.sag.time.median / r.sag.peerTime.median,
                r.sag.sag, r.sag.meanSag, r.cantilever,
                r.cantileverError));
  {
    Csv refs(out + "/stiffness_references.csv",
             fmt("cantilever tip sag of the converged reference per ring size: %d substeps x %d iterations, dt 1/60",
                 kRefSubsteps, kRefIterations),
             "rings,cantilever_m");
    for (const auto& [rings, sag] : reference) refs.row(fmt("%d,%.6g", rings, sag));
  }

  {
    Csv cadence(out + "/stiffness_fracture_cadence.csv",
                "the dumbbell pull (fracture and surfaces on, 1 thread) with fracture tested once per step (substeps N "
                "at 1/60 s) or once per substep (N steps of 1/(60 N) s): first separation (s), median frame ms and its "
                "fracture part (detection + splitting) until separation",
                "rings,iterations,substeps,tested,fracture_time_s,frame_ms,fracture_ms");
    for (const Config& c : {Config{1, 1, 10}, Config{2, 1, 10}, Config{2, 2, 5}})
      for (bool perSubstep : {false, true}) {
        const FractureCadence r = pullCadence(c, perSubstep, serial);
        cadence.row(fmt("%d,%d,%d,%s,%.4g,%.4f,%.4f", c.rings, c.iterations, c.substeps, perSubstep ? "substep" : "step",
                        r.fractureTime, r.frameMs, r.fractureMs));
        std::printf("pull %d-ring %d it x %d substeps, fracture per %s: separates at %.4g s, %.3f ms a frame (fracture "
                    "%.3f ms)\n",
                    c.rings, c.iterations, c.substeps, perSubstep ? "substep" : "step", r.fractureTime, r.frameMs,
                    r.fractureMs);
        std::fflush(stdout);
      }
  }

  // Acceptance 2 of issue 31: per Jolt point, the cheapest (by ratio) cleave setting at or
  // under its sag, and whether that setting breaks in the dumbbell pull with crack surfaces.
  Csv verdict(out + "/stiffness_vs_jolt.csv",
              "per Jolt reference (issue 31): the cheapest cleave setting (ratio to btSoftBody-30) whose sag, both at 1 s "
              "and its mean over the second half second (undamped, the snapshot alone can catch a lucky phase), is at or "
              "under Jolt's; ratio = the larger of the median per-step ratio and the ratio of the medians; holds = ratio <= Jolt's; pull: the same setting in the dumbbell pull with fracture and "
              "crack surfaces (first separation, crack triangles at the end)",
              "jolt_iterations,jolt_sag_m,jolt_ratio,rings,iterations,substeps,rotation,sag_m,mean_sag_m,ratio,holds,fracture_time_s,"
              "crack_triangles,fragments");
  for (const JoltPoint& j : kJolt) {
    const Row* best = nullptr;
    for (const Row& r : rows)
      if (r.solver == "cleave" && std::max(r.sag.sag, r.sag.meanSag) <= j.sag &&
          (!best || r.worstRatio() < best->worstRatio()))
        best = &r;
    if (!best) {
      verdict.row(fmt("%d,%.4g,%.3g,-,-,-,-,-,-,-,no,-,-,-", j.iterations, j.sag, j.ratio));
      std::printf("Jolt %d it (sag %.4g m, %.2f x): no cleave setting reaches that sag\n", j.iterations, j.sag, j.ratio);
      continue;
    }
    const PullResult p = pull(best->c, serial);
    verdict.row(fmt("%d,%.4g,%.3g,%d,%d,%d,%s,%.5g,%.5g,%.4f,%s,%.4g,%d,%d", j.iterations, j.sag, j.ratio, best->c.rings,
                    best->c.iterations, best->c.substeps, rotationName(best->c).c_str(), best->sag.sag, best->sag.meanSag, best->worstRatio(), best->worstRatio() <= j.ratio ? "yes" : "no",
                    p.fractureTime, p.crackTriangles, p.fragments));
    std::printf("Jolt %d it (sag %.4g m, %.2f x): cleave %d-ring %d it x %d substeps %s, sag %.4g m, %.3f x -> %s; "
                "pull separates at %.3g s, %d crack triangles, %d fragments\n",
                j.iterations, j.sag, j.ratio, best->c.rings, best->c.iterations, best->c.substeps,
                rotationName(best->c).c_str(), best->sag.sag,
                best->worstRatio(), best->worstRatio() <= j.ratio ? "holds" : "does not hold", p.fractureTime, p.crackTriangles,
                p.fragments);
  }
  return 0;
}
