// Session: what the viewer records while it runs, so that a session can be written as files that
// cleave-run replays — the scene with the user's events (session.json, scene_parser.h's
// sessionSceneText), the regression trace of every step (session.trace, trace.h) and the bodies'
// current state (body<i>.snapshot, Body::saveState).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cleave/result.h"
#include "scene.h"
#include "scene_world.h"
#include "trace.h"

namespace cleave::view {

class Session {
 public:
  // Full particle positions in the trace every `positionsEvery` steps (and at the last).
  explicit Session(int positionsEvery) : every_(positionsEvery) {}
  // Starts over at the world's current (initial) state.
  void start(const run::SceneWorld& world);
  // After every Bullet step.
  void stepped(const run::SceneWorld& world);
  // After a rigid body was added by SceneWorld::schedule: the earlier records get its initial pose,
  // as a replay has it from the start (SceneWorld keeps added bodies at rest until their event).
  void rigidAdded(const run::SceneWorld& world);

  // Writes session.json, session.trace and body<i>.snapshot into `folder` (created if missing);
  // returns the scene file's path. The world must be at a whole frame.
  Result<std::string> write(const std::string& folder, const run::Scene& scene, const run::SceneWorld& world) const;

 private:
  int every_;
  std::vector<run::TraceState> states_;  // one per step from step 0
};

}  // namespace cleave::view
