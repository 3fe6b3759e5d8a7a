// cleave-bench-sweep: the speed–accuracy trade. One CSV row per configuration with its cost (dumbbell
// pull, fracture and surfaces on) and the accuracy measures (described in docs/performance.md), then
// the presets fast / balanced / accurate picked from the measured Pareto front.
//
// Design (not the full cross product): the iterations × rings grid {1,2,5,10,30,60} × {1,2,3,5} at
// dt 1/60, warm-started quaternion, 1 thread; and around the base point (10 it, 2 rings) and the paper
// point (30 it, 1 ring) one axis at a time: dt 1/120 and 1/240, SVD rotation, 2 threads.
//
// References ("converged", per ring size, since the ring size is part of the model): SVD, kRefIterations
// iterations, dt 1/240.
//
// usage: cleave-bench-sweep --out DIR [--steps N]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "cleave/presets.h"
#include "cleave/thread_pool.h"
#include "harness.h"
#include "scenes.h"
#include "step_log.h"

using namespace cleave;
using namespace cleave::bench;

namespace {

constexpr int kRefIterations = 120;
constexpr int kRefPullIterations = 60;  // the pull reference costs ~0.3 s/step at 120: 60 keeps the suite short
constexpr double kRefDt = 1.0 / 240;
constexpr double kFrame = 1.0 / 60;

struct Config {
  int iterations = 10, rings = 2;
  double dt = 1.0 / 60;
  RotationMethod rotation = RotationMethod::WarmQuaternion;
  int threads = 1;
  std::string axis;  // which design axis this row belongs to
  int substeps = 1;  // BodySettings::substeps (the presets'; the grid's are 1)
  int substepsPerFrame() const { return static_cast<int>(std::lround(kFrame / dt)); }
};

BodySettings settingsOf(const Config& c) {
  BodySettings s;
  s.iterations = c.iterations;
  s.rotationMethod = c.rotation;
  s.substeps = c.substeps;
  return s;
}

double cantileverSag(const Config& c, TaskSystem& tasks) {
  return cantileverSteadySag(settingsOf(c), c.rings, c.dt, tasks);
}

// Drop and bounce, no fracture: positions at every 1/60 s for 1 s, and the largest volume drift.
struct Trajectory {
  std::vector<std::vector<Vec3>> frames;
  double maxVolumeDrift = 0;
};
Trajectory dropTrajectory(const Config& c, TaskSystem& tasks) {
  Body body = Body::create(cookedAsset(dropBar(), c.rings), settingsOf(c), dropStart()).value();
  Trajectory t;
  const int sub = c.substepsPerFrame();
  for (int f = 0; f < 60; ++f) {
    for (int k = 0; k < sub; ++k) {
      addFloorForces(body);
      body.step(c.dt, tasks);
      t.maxVolumeDrift = std::max(t.maxVolumeDrift, std::fabs(volumeRatio(body) - 1));
    }
    t.frames.emplace_back(body.positions().begin(), body.positions().end());
  }
  return t;
}

double rmsDistance(const Trajectory& a, const Trajectory& b) {
  double sum = 0;
  long n = 0;
  for (size_t f = 0; f < a.frames.size(); ++f)
    for (size_t i = 0; i < a.frames[f].size(); ++i, ++n) sum += (a.frames[f][i] - b.frames[f][i]).squaredNorm();
  return n ? std::sqrt(sum / static_cast<double>(n)) : 0;
}

// Free flight (no gravity, no contact) for 1 s: |P(end) − P(0)| / |P(0)|.
double momentumDrift(const Config& c, TaskSystem& tasks) {
  BodySettings s = settingsOf(c);
  s.gravity.setZero();
  Body body = Body::create(cookedAsset(dropBar(), c.rings), s).value();
  const Vec3 v(1, 2, 0.5), w(3, 1, 2), com = body.centreOfMass();
  for (int i = 0; i < body.particleCount(); ++i) body.setVelocity(i, v + w.cross(body.positions()[i] - com));
  const Vec3 p0 = body.linearMomentum();
  const int steps = static_cast<int>(std::lround(1.0 / c.dt));
  for (int k = 0; k < steps; ++k) body.step(c.dt, tasks);
  return (body.linearMomentum() - p0).norm() / p0.norm();
}

// The dumbbell pull: step cost over `steps` steps (fracture and surfaces on), time to fracture (s), crack
// roughness at the step the body separated (/ bar radius) and the fragment count at the end.
struct Pull {
  StepLog log;
  double fractureTime = -1, roughness = -1;
  int crackVertices = 0, fragments = 0, groups = 0;
};
// Soft settings (1-2 iterations, 1 ring) shatter the bar into hundreds of clusters per step, and the current
// surface rebuild then takes seconds per step; a run stops after kPullBudgetMs of wall time (timed_steps
// in the CSV says how many steps it got) so the suite stays under 15 minutes.
constexpr double kPullBudgetMs = 8000;
Pull dumbbellPull(const Config& c, int steps, TaskSystem& tasks, bool stopAtFracture) {
  const double start = nowMs();
  BodySettings s = dumbbellPullSettings(c.iterations, c.rotation);
  s.substeps = c.substeps;
  Body body = Body::create(cookedAsset(paperDumbbell(), c.rings), s).value();
  pinDumbbellPull(body);
  Pull pull;
  for (int k = 0; k <= steps; ++k) {
    const double t0 = nowMs();
    body.step(c.dt, tasks);
    const LoggedStep st{nowMs() - t0, body.lastStepStats(), 0};
    if (k > 0) pull.log.add(st);  // step 0 builds the initial surface: the warm-up
    int groups = 0;
    body.particleGroupIds(&groups);
    pull.groups = groups;
    if (groups >= 2 && pull.fractureTime < 0) {
      pull.fractureTime = (k + 1) * c.dt;
      pull.roughness = crackRoughness(body.surface(), &pull.crackVertices) / DumbbellShape{}.barRadius;
      if (stopAtFracture) break;
    }
    if (!stopAtFracture && k >= 10 && nowMs() - start > kPullBudgetMs) break;  // references run to fracture
  }
  pull.fragments = body.surfaceFragmentCount();
  return pull;
}

struct Row {
  Config c;
  double stepMs = 0, stepP10 = 0, stepP90 = 0, frameMs = 0;
  int timedSteps = 0;
  double sag = 0, sagError = 0, trajectoryError = 0, volumeDrift = 0, momentum = 0;
  double fractureTime = -1, fractureTimeError = -1, roughness = -1;
  int fragments = 0;
};

const char* rotationName(RotationMethod m) { return m == RotationMethod::Svd ? "svd" : "warm-quaternion"; }

constexpr Preset kPresets[] = {Preset::Fast, Preset::Balanced, Preset::Accurate};
const char* presetName(Preset p) { return p == Preset::Fast ? "fast" : p == Preset::Balanced ? "balanced" : "accurate"; }

Config presetConfig(Preset preset) {
  const PresetSettings p = presetSettings(preset);
  return {p.body.iterations, p.cook.rings, kFrame, p.body.rotationMethod, 1, "preset", p.body.substeps};
}

bool sameSettings(const Config& a, const Config& b) {
  return a.iterations == b.iterations && a.rings == b.rings && std::fabs(a.dt - b.dt) < 1e-12 &&
         a.rotation == b.rotation && a.threads == b.threads && a.substeps == b.substeps;
}

}  // namespace

int main(int argc, char** argv) {
  checkArgs(argc, argv, "the speed-accuracy trade over iterations, rings, time step, rotation and threads",
            {{"--out", ArgKind::Text, "directory for the CSVs (bench/results/local)"},
             {"--steps", ArgKind::Int, "steps per configuration (100)"}});
  const std::string out = argString(argc, argv, "--out", "bench/results/local");
  const int steps = argInt(argc, argv, "--steps", 100);

  std::vector<Config> configs;
  for (int rings : {1, 2, 3, 5})
    for (int it : {1, 2, 5, 10, 30, 60}) configs.push_back({it, rings, kFrame, RotationMethod::WarmQuaternion, 1, "grid"});
  for (const auto& [it, rings] : {std::pair{10, 2}, std::pair{30, 1}}) {
    configs.push_back({it, rings, 1.0 / 120, RotationMethod::WarmQuaternion, 1, "dt"});
    configs.push_back({it, rings, 1.0 / 240, RotationMethod::WarmQuaternion, 1, "dt"});
    configs.push_back({it, rings, kFrame, RotationMethod::Svd, 1, "rotation"});
    configs.push_back({it, rings, kFrame, RotationMethod::WarmQuaternion, 2, "threads"});
  }
  // The shipped presets (cleave/presets.h, meant for dt 1/60 on 1 thread) are measured even when they
  // leave the grid, so presets.csv always reports their cost and error.
  for (Preset preset : kPresets) {
    const Config c = presetConfig(preset);
    if (std::none_of(configs.begin(), configs.end(), [&](const Config& o) { return sameSettings(o, c); }))
      configs.push_back(c);
  }

  SerialTaskSystem serial;
  ThreadPoolTaskSystem pool(2);  // before pinning: its worker keeps the whole CPU mask (see pinCallingThread)
  std::printf("main thread pinned to CPU %d\n", pinCallingThread());

  // References per ring size.
  struct Reference {
    double sag = 0, fractureTime = -1;
    Trajectory trajectory;
  };
  std::map<int, Reference> refs;
  Csv refCsv(out + "/sweep_references.csv",
             fmt("converged references per ring size: SVD, dt 1/240, %d iterations (cantilever, drop), %d (pull)",
                 kRefIterations, kRefPullIterations),
             "rings,cantilever_sag_m,fracture_time_s,volume_drift");
  for (int rings : {1, 2, 3, 5}) {
    const double t0 = nowMs();
    Config rc{kRefIterations, rings, kRefDt, RotationMethod::Svd, 1, "reference"};
    Reference& r = refs[rings];
    r.sag = cantileverSag(rc, pool);
    r.trajectory = dropTrajectory(rc, pool);
    // Time to fracture of the reference: stop at separation (0.5 s at most).
    Config pc = rc;
    pc.iterations = kRefPullIterations;
    r.fractureTime = dumbbellPull(pc, 120, pool, true).fractureTime;
    refCsv.row(fmt("%d,%.6g,%.5g,%.4g", rings, r.sag, r.fractureTime, r.trajectory.maxVolumeDrift));
    std::printf("reference %d-ring: sag %.4g m, fracture at %.4g s (%.1f s)\n", rings, r.sag, r.fractureTime,
                (nowMs() - t0) / 1000);
    std::fflush(stdout);
  }

  Csv csv(out + "/sweep.csv",
          "speed-accuracy sweep. step_ms: dumbbell pull step (fracture + surfaces on), median over the timed steps; "
          "frame_ms = step_ms x substeps per 1/60 s frame (the cost axis); sag_error = |tip sag - reference| / "
          "cantilever length; trajectory_rms_m = RMS particle distance to the reference over a 1 s drop and bounce "
          "(core-only floor clamp); volume_drift = max |sum tet volumes / rest - 1| during the drop; momentum_drift "
          "= |P(1 s) - P(0)| / |P(0)| in free flight; fracture_time_s: first separation of the pull; roughness = RMS "
          "distance of fracture-surface vertices from their fragment's best-fit plane / bar radius (at separation)",
          "axis,iterations,substeps,rings,dt,rotation,threads,timed_steps,step_ms,step_p10_ms,step_p90_ms,frame_ms,cantilever_sag_m,"
          "sag_error,trajectory_rms_m,volume_drift,momentum_drift,fracture_time_s,fracture_time_error_s,roughness,"
          "fragments");
  std::vector<Row> rows;
  for (const Config& c : configs) {
    const double t0 = nowMs();
    TaskSystem& tasks = c.threads > 1 ? static_cast<TaskSystem&>(pool) : static_cast<TaskSystem&>(serial);
    // Accuracy runs always on the pool: results are bit-identical for any thread count (tasks.h), so
    // only the timed pull uses the configuration's thread count.
    Row r;
    r.c = c;
    const Pull pull = dumbbellPull(c, steps, tasks, false);
    const Summary t = pull.log.total();
    r.stepMs = t.median;
    r.stepP10 = t.p10;
    r.stepP90 = t.p90;
    r.timedSteps = t.count;
    r.frameMs = t.median * c.substepsPerFrame();
    r.sag = cantileverSag(c, pool);
    r.sagError = std::fabs(r.sag - refs[c.rings].sag) / 0.4;
    const Trajectory tr = dropTrajectory(c, pool);
    r.trajectoryError = rmsDistance(tr, refs[c.rings].trajectory);
    r.volumeDrift = tr.maxVolumeDrift;
    r.momentum = momentumDrift(c, pool);
    r.fractureTime = pull.fractureTime;
    r.fractureTimeError =
        pull.fractureTime > 0 && refs[c.rings].fractureTime > 0 ? std::fabs(pull.fractureTime - refs[c.rings].fractureTime) : -1;
    r.roughness = pull.roughness;
    r.fragments = pull.fragments;
    rows.push_back(r);
    csv.row(fmt("%s,%d,%d,%d,%.6f,%s,%d,%d,%.4f,%.4f,%.4f,%.4f,%.6g,%.4g,%.4g,%.4g,%.3g,%.4g,%.4g,%.4g,%d", c.axis.c_str(),
                c.iterations, c.substeps, c.rings, c.dt, rotationName(c.rotation), c.threads, r.timedSteps, r.stepMs, r.stepP10, r.stepP90,
                r.frameMs, r.sag, r.sagError, r.trajectoryError, r.volumeDrift, r.momentum, r.fractureTime,
                r.fractureTimeError, r.roughness, r.fragments));
    std::printf("%-8s %2d it %d-ring dt 1/%d %-15s %d thr: %7.2f ms/frame  sag err %.3g  traj %.3g m  vol %.3g  "
                "fracture %.3g s  rough %.3g  (%.1f s)\n",
                c.axis.c_str(), c.iterations, c.rings, c.substepsPerFrame() * 60, rotationName(c.rotation), c.threads,
                r.frameMs, r.sagError, r.trajectoryError, r.volumeDrift, r.fractureTime, r.roughness,
                (nowMs() - t0) / 1000);
    std::fflush(stdout);
  }

  // Presets from the Pareto front. Eligible: 1 thread (a preset is a solver setting; threads are the
  // host's), and the pull separates (a preset must still break). Error = mean of the sag error and the
  // trajectory error, each divided by its largest eligible value; the front is (cost per frame, error).
  //   fast:     the cheapest front point whose error is at most half the worst (the cheapest usable one);
  //   accurate: the front point of least error that still fits one 60 Hz frame (16.7 ms) on this machine,
  //             else the least error overall;
  //   balanced: between them, the front point minimising (cost / accurate's cost) + (error / fast's error).
  std::vector<const Row*> eligible;
  for (const Row& a : rows)
    if (a.c.threads == 1 && a.fractureTime > 0) eligible.push_back(&a);
  double maxSag = 1e-12, maxTraj = 1e-12;
  for (const Row* r : eligible) {
    maxSag = std::max(maxSag, r->sagError);
    maxTraj = std::max(maxTraj, r->trajectoryError);
  }
  auto errorOf = [&](const Row* r) { return 0.5 * (r->sagError / maxSag + r->trajectoryError / maxTraj); };
  std::vector<const Row*> front;
  for (const Row* a : eligible) {
    bool dominated = false;
    for (const Row* b : eligible)
      if (a != b && b->frameMs <= a->frameMs && errorOf(b) <= errorOf(a) &&
          (b->frameMs < a->frameMs || errorOf(b) < errorOf(a)))
        dominated = true;
    if (!dominated) front.push_back(a);
  }
  std::sort(front.begin(), front.end(), [](const Row* a, const Row* b) { return a->frameMs < b->frameMs; });
  Csv presets(out + "/presets.csv",
              "source shipped: the presets of cleave/presets.h as measured in this sweep (on_front: on the Pareto front "
              "of this run); source front: what the Pareto rule picks from this run (1 thread, pull separates). error = "
              "mean of sag_error and trajectory_rms_m each divided by its largest eligible value; frame_ms on the paper "
              "dumbbell pull",
              "preset,source,iterations,substeps,rings,dt,rotation,frame_ms,sag_error,trajectory_rms_m,volume_drift,momentum_drift,"
              "fracture_time_s,roughness,combined_error,on_front");
  auto presetRow = [&](const char* name, const char* source, const Row* r) {
    const bool onFront = std::find(front.begin(), front.end(), r) != front.end();
    presets.row(fmt("%s,%s,%d,%d,%d,%.6f,%s,%.4f,%.4g,%.4g,%.4g,%.3g,%.4g,%.4g,%.4g,%s", name, source, r->c.iterations,
                    r->c.substeps, r->c.rings, r->c.dt, rotationName(r->c.rotation), r->frameMs, r->sagError, r->trajectoryError,
                    r->volumeDrift, r->momentum, r->fractureTime, r->roughness, errorOf(r), onFront ? "yes" : "no"));
    std::printf("preset %-8s (%s): %d it x %d substeps, %d-ring, dt 1/%d, %s: %.2f ms/frame, sag error %.3g, trajectory %.3g m, "
                "error %.3g%s\n",
                name, source, r->c.iterations, r->c.substeps, r->c.rings, r->c.substepsPerFrame() * 60, rotationName(r->c.rotation),
                r->frameMs, r->sagError, r->trajectoryError, errorOf(r), onFront ? ", on the front" : ", off the front");
  };
  for (Preset preset : kPresets) {
    const Config c = presetConfig(preset);
    for (const Row& r : rows)
      if (sameSettings(r.c, c)) {
        presetRow(presetName(preset), "shipped", &r);
        break;
      }
  }
  Csv frontCsv(out + "/pareto_front.csv", "the non-dominated configurations of sweep.csv (cost, combined error)",
               "iterations,substeps,rings,dt,rotation,frame_ms,sag_error,trajectory_rms_m,combined_error");
  for (const Row* f : front)
    frontCsv.row(fmt("%d,%d,%d,%.6f,%s,%.4f,%.4g,%.4g,%.4g", f->c.iterations, f->c.substeps, f->c.rings, f->c.dt,
                     rotationName(f->c.rotation), f->frameMs, f->sagError, f->trajectoryError, errorOf(f)));
  if (!front.empty()) {
    const Row* fast = front.front();
    for (const Row* f : front)
      if (errorOf(f) <= 0.5) {
        fast = f;
        break;
      }
    const Row* accurate = nullptr;
    for (const Row* f : front)
      if (f->frameMs <= 1000.0 / 60 && (!accurate || errorOf(f) < errorOf(accurate))) accurate = f;
    if (!accurate) accurate = front.back();
    const Row* balanced = fast;
    double best = 1e300;
    for (const Row* f : front) {
      if (f->frameMs < fast->frameMs || f->frameMs > accurate->frameMs) continue;
      const double score = f->frameMs / accurate->frameMs + errorOf(f) / std::max(1e-12, errorOf(fast));
      if (score < best) {
        best = score;
        balanced = f;
      }
    }
    for (const auto& [name, r] : {std::pair{"fast", fast}, std::pair{"balanced", balanced}, std::pair{"accurate", accurate}})
      presetRow(name, "front", r);
  }
  return 0;
}
