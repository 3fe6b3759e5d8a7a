// cleave-run: runs a JSON scene headless in a Bullet world and writes what the scene asks for
// (surfaces as OBJ/PLY/VTK/glTF, PNG pictures, stats.csv), or records / checks a regression trace.
//
// Exit codes: 0 done (and --check matched), 1 --check found a difference, 2 bad scene or arguments,
// 3 a failure while running (an output could not be written, out of memory, ...), 130 / 143 stopped
// by SIGINT / SIGTERM after a whole frame (its outputs, stats.csv and a shorter trace are complete).
#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "output_estimate.h"
#include "outputs_gltf.h"
#include "outputs_obj.h"
#include "outputs_vtk.h"
#include "progress.h"
#include "render_osmesa.h"
#include "scene_parser.h"
#include "cleave/thread_pool.h"
#include "scene_world.h"
#include "stats_csv.h"
#include "run_limits.h"
#include "stop_signal.h"
#include "surface_frame.h"
#include "trace.h"
#include "trace_capture.h"

using namespace cleave;
using namespace cleave::run;

namespace {

struct Options {
  std::string scene;
  std::string out;
  int frames = 0;
  std::string record, check;
  int traceEvery = 1;
  double tolerance = -1;
  std::vector<std::string> overrides;
  bool noOutputs = false;
  bool allowLargeOutputs = false;
  bool quiet = false;
  int threads = 1;
};

struct Failure {
  int code;
  std::string message;
};

std::string numbered(const std::string& dir, const char* stem, int frame, const char* ext) {
  char name[64];
  std::snprintf(name, sizeof name, "/%s_%04d.%s", stem, frame, ext);
  return dir + name;
}

void must(const Result<void>& r) {
  if (!r) throw Failure{3, r.error()};
}

// Writes every output the scene asks for at this frame.
class FrameOutputs {
 public:
  FrameOutputs(const Scene& scene, std::string dir, const SceneWorld& world)
      : scene_(scene), out_(scene.outputs), dir_(std::move(dir)), vtk_(dir_, "surface") {
    if (out_.obj) must(writeObjMaterials(dir_ + "/surface.mtl"));
    if (out_.png) {
      auto r = Renderer::create(out_.width, out_.height);
      if (!r) throw Failure{3, r.error()};
      renderer_ = std::move(r).value();
      camera_ = out_.camera.automatic ? fitCamera(world, out_.camera.fovDegrees) : out_.camera;
    }
  }

  void write(const SceneWorld& world, int frame) {
    const auto want = [&](const std::optional<FrameSelection>& s) { return s && s->at(frame, scene_.frames); };
    if (!(want(out_.obj) || want(out_.ply) || want(out_.vtk) || want(out_.gltf) || want(out_.png))) return;
    const FrameSurface surface = collectSurface(world);
    if (want(out_.obj)) must(writeObjSurface(numbered(dir_, "surface", frame, "obj"), surface, "surface.mtl"));
    if (want(out_.ply)) must(writePlySurface(numbered(dir_, "surface", frame, "ply"), surface));
    if (want(out_.vtk)) must(vtk_.add(frame, world.time(), surface));
    if (want(out_.gltf)) must(writeGltfSurface(numbered(dir_, "frame", frame, "glb"), surface));
    if (want(out_.png)) {
      Image image = renderer_->render(world, surface, camera_);
      must(writePng(numbered(dir_, "frame", frame, "png"), image));
      if (out_.strip) strip_.push_back(std::move(image));
    }
  }

  void finish() {
    if (!strip_.empty()) must(writePng(dir_ + "/strip.png", horizontalStrip(strip_)));
  }

 private:
  const Scene& scene_;
  const Outputs& out_;
  std::string dir_;
  VtkSeries vtk_;
  std::unique_ptr<Renderer> renderer_;
  Camera camera_;
  std::vector<Image> strip_;
};

int runScene(const Options& opt) {
  auto loaded = loadScene(opt.scene, opt.overrides);
  if (!loaded) throw Failure{2, loaded.error()};
  Scene scene = std::move(loaded).value();

  std::unique_ptr<TraceReader> reader;
  if (!opt.check.empty()) {
    auto r = TraceReader::open(opt.check);
    if (!r) throw Failure{2, r.error()};
    reader = std::move(r).value();
    if (opt.frames == 0) scene.frames = reader->header().frames;  // replay exactly what was recorded
    if (scene.frames > reader->header().frames)
      throw Failure{2, opt.check + ": the trace holds " + std::to_string(reader->header().frames) +
                           " frames; pass --frames of at most that"};
  }
  if (opt.frames > 0) scene.frames = opt.frames;

  std::unique_ptr<TaskSystem> pool;
  if (opt.threads > 1) pool = std::make_unique<ThreadPoolTaskSystem>(opt.threads);
  TaskSystem& tasks = pool ? *pool : serialTaskSystem();

  Progress progress(scene.frames, opt.quiet);
  if (!opt.quiet) progress.message("cleave-run: " + scene.name + " (" + opt.scene + ")");
  auto built = SceneWorld::create(scene, tasks, [&](const std::string& s) {
    if (!opt.quiet) progress.message("  " + s);
  });
  if (!built) throw Failure{2, opt.scene + ": " + built.error()};
  SceneWorld& world = *built.value();

  const bool outputs = !opt.noOutputs;
  const std::string dir = opt.out.empty() ? "out/" + scene.name : opt.out;
  TraceHeader header = makeTraceHeader(scene, world, opt.traceEvery);
  if (opt.tolerance >= 0 && !opt.record.empty()) header.positionTolerance = header.rotationTolerance = opt.tolerance;
  // Sizes the outputs before anything is written: a long run at a high rate can fill a disk unasked.
  const OutputEstimate estimate = estimateOutputs(scene, world, outputs, opt.record.empty() ? nullptr : &header);
  if (!opt.quiet && estimate.bytes > 0)
    progress.message("  outputs: about " + byteText(double(estimate.bytes)) + " (" + estimate.detail + ")");
  if (estimate.bytes > kDefaultMaxOutputBytes && !opt.allowLargeOutputs)
    throw Failure{2, opt.scene + ": the outputs would take about " + byteText(double(estimate.bytes)) + " (" +
                         estimate.detail + "), more than " + byteText(double(kDefaultMaxOutputBytes)) +
                         ": pass --allow-large-outputs to write them, or ask for fewer frames or outputs"};
  std::optional<FrameOutputs> frameOutputs;
  std::optional<StatsCsv> stats;
  if (outputs) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw Failure{3, dir + ": cannot create the output folder: " + ec.message()};
    frameOutputs.emplace(scene, dir, world);
    if (scene.outputs.stats) {
      auto s = StatsCsv::open(dir + "/stats.csv");
      if (!s) throw Failure{3, s.error()};
      stats.emplace(std::move(s).value());
    }
  }

  std::unique_ptr<TraceWriter> writer;
  if (!opt.record.empty()) {
    auto w = TraceWriter::create(opt.record, header);
    if (!w) throw Failure{3, w.error()};
    writer = std::move(w).value();
  }
  double posTol = 0, rotTol = 0;
  if (reader) {
    if (const std::string bad = compareHeaders(reader->header(), header); !bad.empty())
      throw Failure{1, opt.check + ": trace does not fit the scene: " + bad};
    posTol = opt.tolerance >= 0 ? opt.tolerance : reader->header().positionTolerance;
    rotTol = opt.tolerance >= 0 ? opt.tolerance : reader->header().rotationTolerance;
  }
  // In check mode a trace's positions_every decides which records are full.
  const TraceHeader& layout = reader ? reader->header() : header;
  // `stopping`: the last record of a run stopped early, full as a trace's last record is.
  auto trace = [&](std::int64_t step, bool stopping) {
    const bool last = step == std::int64_t(scene.frames) * scene.substeps || stopping;
    const TraceState state = captureState(world, step, layout.fullRecord(step) || (last && !reader));
    if (writer) must(writer->write(state, stopping));
    if (reader) {
      auto expected = reader->next();
      if (!expected) throw Failure{2, expected.error()};
      if (const std::string diff = compareStates(reader->header(), *expected, state, posTol, rotTol); !diff.empty())
        throw Failure{1, "check failed against " + opt.check + ": " + diff};
    }
  };

  trace(0, false);
  if (frameOutputs) frameOutputs->write(world, 0);
  double totalMs = 0;
  int events = 0;
  int debris = 0;
  std::int64_t step = 0;
  int framesRun = 0, stoppedBy = 0;
  // A frozen body no longer moves and a body asleep from its first step may never move: both are said.
  auto warn = [&](const std::string& text) {
    if (opt.quiet) std::fprintf(stderr, "cleave-run: warning: %s\n", text.c_str());
    else progress.message("warning: " + text);
  };
  std::vector<char> frozeSaid(std::size_t(world.bodyCount()), 0), asleepThroughout(std::size_t(world.bodyCount()), 1);
  auto watchBodies = [&](std::int64_t atStep) {
    for (int b = 0; b < world.bodyCount(); ++b) {
      if (world.bodyFrozen(b) && !frozeSaid[std::size_t(b)]) {
        frozeSaid[std::size_t(b)] = 1;
        warn("body " + std::to_string(b) + " (" + world.bodyName(b) + ") froze at step " + std::to_string(atStep) +
             ": its state went non-finite or beyond the body's bounds; it stays still from here (stats.csv frozen_bodies)");
      }
      if (!world.bodySleeping(b)) asleepThroughout[std::size_t(b)] = 0;
    }
  };
  std::int64_t firstOpenStep = -1, openSurfaceSteps = 0;  // steps whose topology pass left a fragment open
  for (int frame = 1; frame <= scene.frames && stoppedBy == 0; ++frame) {
    int fragments = 0;
    for (int s = 0; s < scene.substeps; ++s) {
      const WorldStepStats& st = world.step();
      ++step;
      totalMs += st.stepMs;
      events += st.fractureEvents;
      debris = st.debris;
      if (st.core.pinchedFacesLeft > 0 && firstOpenStep < 0) firstOpenStep = step;
      openSurfaceSteps += st.core.pinchedFacesLeft > 0 ? 1 : 0;
      fragments = st.fragments;
      if (stats) stats->row(step, frame, world.time(), st);
      if (st.frozenBodies > 0 || st.sleepingBodies > 0 || step == 1) watchBodies(step);
      else std::fill(asleepThroughout.begin(), asleepThroughout.end(), 0);
      // A stop is taken at the frame's last step, read once, so that step's record can be the last one.
      if (s == scene.substeps - 1 && frame < scene.frames) stoppedBy = stopSignal();
      trace(step, stoppedBy != 0);
    }
    if (frameOutputs) frameOutputs->write(world, frame);
    framesRun = frame;
    progress.update(frame, totalMs / double(step), fragments, events);
  }
  for (int b = 0; b < world.bodyCount() && step > 0; ++b)
    if (asleepThroughout[std::size_t(b)] && !frozeSaid[std::size_t(b)])
      warn("body " + std::to_string(b) + " (" + world.bodyName(b) + ") was asleep in Bullet from its first step to the last (" +
           std::to_string(step) + " steps) and never moved: its speeds stay under coupling.linearSleepingThreshold "
           "(m/s) or it is too large for Bullet's broadphase; \"coupling\": {\"sleeping\": false} keeps it awake "
           "(stats.csv sleeping_bodies)");
  if (openSurfaceSteps > 0)
    warn("the surface topology pass left a fragment's surface open (a surface edge shared by more than two of its "
         "faces after the pinch split) in " + std::to_string(openSurfaceSteps) + " of the steps that rebuilt it, the "
         "first at step " + std::to_string(firstOpenStep) + ": not expected (docs/limits.md, pinched surface edges); "
         "surface outputs after it may not be closed");
  progress.finish();
  for (const std::string& p : world.eventProblems()) std::fprintf(stderr, "cleave-run: warning: %s\n", p.c_str());
  if (frameOutputs) frameOutputs->finish();
  if (stats) must(stats->close());
  if (writer) must(stoppedBy ? writer->closeAfter(framesRun) : writer->close());
  const std::string debrisNote = debris > 0 ? ", " + std::to_string(debris) + " debris bodies" : "";
  const std::string outputsNote = outputs ? ", outputs in " + dir : "";
  if (stoppedBy) {
    // Said even with --quiet: the run did not do what was asked, and this is what it left.
    std::string wrote = "stopped by " + std::string(signalName(stoppedBy)) + " after frame " + std::to_string(framesRun) +
                        " of " + std::to_string(scene.frames) + " (" + std::to_string(step) + " steps)";
    if (stats) wrote += ", " + std::to_string(step) + " rows in " + dir + "/stats.csv";
    if (outputs) wrote += ", outputs of frames 0.." + std::to_string(framesRun) + " in " + dir;
    if (writer) wrote += ", trace " + opt.record + " of " + std::to_string(framesRun) + " frames";
    std::printf("%s\n", wrote.c_str());
    if (reader)
      std::printf("check stopped: %lld steps of %s match %s so far\n", static_cast<long long>(step), scene.name.c_str(),
                  opt.check.c_str());
    return 128 + stoppedBy;
  }
  if (!opt.quiet)
    std::printf("done: %d frames, %lld steps, %.1f ms/step, %d fracture events%s%s%s\n", scene.frames,
                static_cast<long long>(step), totalMs / double(step > 0 ? step : 1), events, debrisNote.c_str(),
                outputsNote.c_str(), writer ? (", trace " + opt.record).c_str() : "");
  if (reader)
    std::printf("check passed: %lld steps of %s match %s within %.3g m / %.3g rad\n", static_cast<long long>(step),
                scene.name.c_str(), opt.check.c_str(), posTol, rotTol);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  CLI::App app{"cleave-run: run a cleave JSON scene headless in a Bullet world"};
  app.add_option("scene", opt.scene, "scene file (JSON)")->required();
  app.add_option("--out", opt.out, "output folder (default out/<scene name>)");
  app.add_option("--frames", opt.frames, "number of frames to run (overrides the scene's duration)")
      ->check(CLI::Range(1, kMaxFrames));
  app.add_option("--record", opt.record, "write a regression trace of every step to this file");
  app.add_option("--check", opt.check, "replay and compare with this trace; exit 1 at the first difference");
  app.add_option("--trace-every", opt.traceEvery, "full particle positions every K steps in --record (summary every step)")
      ->check(CLI::Range(1, 1'000'000));
  app.add_option("--tolerance", opt.tolerance, "position (m) and rotation (rad) tolerance for --check / stored by --record")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--set", opt.overrides, "override a scene value: key.path=JSON, e.g. bodies[0].settings.iterations=29")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app.add_flag("--no-outputs", opt.noOutputs, "write no outputs (traces only)");
  app.add_flag("--allow-large-outputs", opt.allowLargeOutputs,
               "write outputs (files and trace) estimated above 2 GiB, which are refused otherwise");
  app.add_option("--threads", opt.threads, "threads for the core solver (results are identical for any count)")
      ->check(CLI::Range(1, 256));
  app.add_flag("--quiet", opt.quiet, "no progress output");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  if (!opt.record.empty() && !opt.check.empty()) {
    std::fprintf(stderr, "cleave-run: --record and --check exclude each other\n");
    return 2;
  }
  installStopHandlers();
  try {
    return runScene(opt);
  } catch (const Failure& f) {
    std::fflush(stdout);
    std::fprintf(stderr, "\ncleave-run: %s\n", f.message.c_str());
    return f.code;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "\ncleave-run: out of memory\n");
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\ncleave-run: %s\n", e.what());
    return 3;
  }
}
