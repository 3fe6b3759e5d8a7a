#include "session.h"

#include <filesystem>
#include <fstream>

#include "scene_parser.h"
#include "trace_capture.h"

namespace cleave::view {

namespace fs = std::filesystem;

void Session::start(const run::SceneWorld& world) {
  states_.clear();
  states_.push_back(run::captureState(world, world.stepCount(), true));
}

void Session::stepped(const run::SceneWorld& world) {
  const std::int64_t step = world.stepCount();
  states_.push_back(run::captureState(world, step, step % every_ == 0));
}

void Session::rigidAdded(const run::SceneWorld& world) {
  const auto pose = run::captureState(world, world.stepCount(), false).rigids.back();
  for (run::TraceState& s : states_)
    while (static_cast<int>(s.rigids.size()) < world.rigidCount()) s.rigids.push_back(pose);
}

Result<std::string> Session::write(const std::string& folder, const run::Scene& scene,
                                   const run::SceneWorld& world) const {
  const std::int64_t steps = world.stepCount();
  if (steps % scene.substeps != 0) return Error{"the session is between two substeps of a frame"};
  for (const run::SceneEvent& e : scene.events)
    if (e.step > steps)
      return Error{"the scene's " + e.keyPath + " comes at step " + std::to_string(e.step) +
                   ", after the session's last step " + std::to_string(steps) + "; run past it first"};
  const int frames = static_cast<int>(steps / scene.substeps);
  if (frames < 1) return Error{"nothing to write yet: run at least one frame"};
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) return Error{folder + ": cannot create the session folder: " + ec.message()};

  const std::string scenePath = folder + "/session.json";
  auto text = run::sessionSceneText(scene, world.addedEvents(), frames);
  if (!text) return Error{text.error()};
  {
    std::ofstream out(scenePath, std::ios::binary);
    out << text.value();
    if (!out) return Error{scenePath + ": write failed"};
  }

  run::Scene replayed = scene;
  replayed.frames = frames;
  const run::TraceHeader header = run::makeTraceHeader(replayed, world, every_);
  auto writer = run::TraceWriter::create(folder + "/session.trace", header);
  if (!writer) return Error{writer.error()};
  if (states_.size() != std::size_t(steps + 1)) return Error{"the session's record does not cover every step"};
  for (std::int64_t s = 0; s < steps; ++s)
    if (auto w = writer.value()->write(states_[std::size_t(s)]); !w) return Error{w.error()};
  // The last record is a full one (the trace format's rule): the world is still at that step.
  if (auto w = writer.value()->write(run::captureState(world, steps, true)); !w) return Error{w.error()};
  if (auto closed = writer.value()->close(); !closed) return Error{closed.error()};

  for (int b = 0; b < world.bodyCount(); ++b) {
    const std::string path = folder + "/body" + std::to_string(b) + ".snapshot";
    const std::vector<std::uint8_t> bytes = world.body(b).saveState();
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    if (!out) return Error{path + ": write failed"};
  }
  return scenePath;
}

}  // namespace cleave::view
