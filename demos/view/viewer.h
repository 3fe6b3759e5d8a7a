// Viewer: cleave-view's state and what each key and mouse action does — a SceneWorld (the same scene
// code as cleave-run) stepped a whole frame at a time, the orbit camera, the ball gun, the particle
// drag, live settings and the session it records. Input arrives in window pixels (origin top left)
// and GLFW key codes, from the window or an input script alike.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "cleave/tasks.h"
#include "gl_draw.h"
#include "orbit_camera.h"
#include "scene.h"
#include "scene_drawing.h"
#include "scene_world.h"
#include "session.h"

namespace cleave::view {

struct ViewerOptions {
  std::string scenePath;
  std::vector<std::string> overrides;  // --set edits, as cleave-run's
  std::string sessionFolder;           // where W writes the session (default out/<scene name>-session)
  int traceEvery = 10;                 // full positions every K steps in the session's trace
  int width = 1280, height = 720;      // window pixels, for picking before the first draw
};

class Viewer {
 public:
  static Result<std::unique_ptr<Viewer>> create(const ViewerOptions& options, TaskSystem& tasks);

  void key(int key);
  void mouseButton(int button, bool press, double x, double y, bool shift);
  void mouseMove(double x, double y);
  void scroll(double steps);

  // Interactive pacing: runs the frames `realSeconds` of wall time hold at the current speed
  // (at most two per call, so a slow scene runs slower instead of piling up).
  void advanceRealTime(double realSeconds);
  // One frame unless paused (scripted runs: frame counts are exact).
  void advanceFrame();
  void draw(GlDraw& gl, int width, int height);

  bool quitRequested() const { return quit_; }
  int frame() const { return frame_; }
  // The overlay's figures as JSON (what --screenshot writes beside the picture).
  std::string overlayJson() const;
  // Writes the session (W); the message says where or why not.
  Result<std::string> writeSession();

 private:
  Viewer(const ViewerOptions& options, TaskSystem& tasks) : options_(options), tasks_(tasks), session_(options.traceEvery) {}
  Result<void> restart();
  void stepFrame();
  void frameBodies();
  void shoot(double x, double y);
  void startDrag(double x, double y);
  void endDrag();
  void changeSettings(int iterationsDelta, double stiffnessDelta, double toughnessFactor);
  std::vector<std::string> overlayLines() const;
  void say(const std::string& message);

  ViewerOptions options_;
  TaskSystem& tasks_;
  run::Scene scene_;
  std::unique_ptr<run::SceneWorld> world_;
  Session session_;
  OrbitCamera camera_;
  Layers layers_;
  int width_ = 1280, height_ = 720;

  bool paused_ = false, help_ = false, quit_ = false;
  int speedLevel_ = 0;  // slow motion: 1, 1/4, 1/16 of real time
  double pending_ = 0;  // s of simulated time owed to real time
  int frame_ = 0;

  double ballMass_ = 1, ballSpeed_ = 10, ballRadius_ = 0.1;  // kg, m/s, m
  int shots_ = 0;

  // Mouse: left drags orbit (a left click shoots), middle or shift-left drags pan, right drags a particle.
  int button_ = -1;
  double pressX_ = 0, pressY_ = 0, lastX_ = 0, lastY_ = 0;
  bool moved_ = false;
  int dragBody_ = -1, dragParticle_ = -1;
  Vec3 dragPlanePoint_ = Vec3::Zero();
  bool shift_ = false;

  // Figures of the last frame (sums over its substeps) and of the run.
  run::WorldStepStats frameStats_;
  int fractureEvents_ = 0, frameEvents_ = 0;
  std::string message_;
};

}  // namespace cleave::view
