#include "viewer.h"

#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "camera_fit.h"
#include "scene_parser.h"
#include "text_overlay.h"

namespace cleave::view {

namespace {

constexpr double kSpeeds[] = {1, 0.25, 0.0625};  // slow motion levels, fractions of real time

std::string fixed(double v, int digits) {
  char s[64];
  std::snprintf(s, sizeof s, "%.*f", digits, v);
  return s;
}

void add(run::WorldStepStats& into, const run::WorldStepStats& s) {
  into.stepMs += s.stepMs;
  into.bulletMs += s.bulletMs;
  into.core.predictMs += s.core.predictMs;
  into.core.shapeMatchingMs += s.core.shapeMatchingMs;
  into.core.fractureDetectionMs += s.core.fractureDetectionMs;
  into.core.splittingMs += s.core.splittingMs;
  into.core.fractureVerticesMs += s.core.fractureVerticesMs;
  into.core.surfaceRebuildMs += s.core.surfaceRebuildMs;
  into.core.clustersSplit += s.core.clustersSplit;
  into.fractureEvents += s.fractureEvents;
  into.clusters = s.clusters;
  into.fragments = s.fragments;
  into.debris = s.debris;
}

const std::vector<std::string> kHelp = {
    "mouse: left drag orbits, a left click shoots a ball, middle or shift+left drag pans, wheel zooms,",
    "       right drag pulls a particle (a pin moving it towards the cursor)",
    "space pause   n one frame   r restart   t slow motion (1, 1/4, 1/16)   f frame the bodies",
    "[ ] ball mass /2 x2   - = ball speed   , . ball radius",
    "1 2 iterations -1 +1   3 4 stiffness -0.05 +0.05   5 6 toughness /1.25 x1.25 (all bodies)",
    "c clusters   x crack planes   p proxies (Bullet wireframe)   k contacts   b all Bullet debug lines",
    "w write the session (scene + trace for cleave-run --check, snapshots)   h help   esc quit",
};

}  // namespace

Result<std::unique_ptr<Viewer>> Viewer::create(const ViewerOptions& options, TaskSystem& tasks) {
  std::unique_ptr<Viewer> v(new Viewer(options, tasks));
  v->width_ = options.width;
  v->height_ = options.height;
  auto scene = run::loadScene(options.scenePath, options.overrides);
  if (!scene) return Error{scene.error()};
  v->scene_ = std::move(scene).value();
  if (v->options_.sessionFolder.empty()) v->options_.sessionFolder = "out/" + v->scene_.name + "-session";
  if (auto r = v->restart(); !r) return Error{r.error()};
  const run::Camera c =
      v->scene_.outputs.camera.automatic ? run::fitCamera(*v->world_, v->scene_.outputs.camera.fovDegrees) : v->scene_.outputs.camera;
  v->camera_ = OrbitCamera::from(c);
  // Ball gun defaults from the scene's size: radius a tenth of the largest body, the mass of the
  // heaviest body, and a speed that crosses ten body sizes per second.
  double diagonal = 0, mass = 0;
  for (int b = 0; b < v->world_->bodyCount(); ++b) {
    const Body& body = v->world_->body(b);
    Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
    for (const Vec3& x : body.positions()) {
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
    if (lo.x() <= hi.x()) diagonal = std::max(diagonal, (hi - lo).norm());
    mass = std::max(mass, body.totalMass());
  }
  if (diagonal > 0) {
    v->ballRadius_ = 0.1 * diagonal;
    v->ballSpeed_ = 10 * diagonal;
  }
  if (mass > 0) v->ballMass_ = mass;
  return v;
}

Result<void> Viewer::restart() {
  endDrag();
  world_.reset();
  auto built = run::SceneWorld::create(scene_, tasks_, [](const std::string& s) { std::printf("  %s\n", s.c_str()); });
  if (!built) return Error{scene_.path + ": " + built.error()};
  world_ = std::move(built).value();
  session_.start(*world_);
  frame_ = 0;
  shots_ = 0;
  fractureEvents_ = frameEvents_ = 0;
  frameStats_ = run::WorldStepStats{};
  for (int b = 0; b < world_->bodyCount(); ++b) {  // before any step: what the world holds
    frameStats_.fragments += std::max(1, world_->body(b).surfaceFragmentCount());
    frameStats_.clusters += world_->body(b).clusters().count();
  }
  pending_ = 0;
  return {};
}

void Viewer::frameBodies() {
  // The deformable bodies' bounds fill the view from the current direction (rigid bodies aside).
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (int b = 0; b < world_->bodyCount(); ++b)
    for (const Vec3& x : world_->body(b).positions()) {
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
  if (!(lo.x() <= hi.x())) return;
  camera_.target = 0.5 * (lo + hi);
  camera_.distance = 1.15 * std::max(0.5 * (hi - lo).norm(), 1e-3) / std::sin(0.5 * camera_.fovDegrees * M_PI / 180);
}

void Viewer::say(const std::string& message) {
  message_ = message;
  std::printf("cleave-view: %s\n", message.c_str());
  std::fflush(stdout);
}

void Viewer::key(int key) {
  switch (key) {
    case GLFW_KEY_ESCAPE:
    case GLFW_KEY_Q: quit_ = true; break;
    case GLFW_KEY_SPACE: paused_ = !paused_; break;
    case GLFW_KEY_N:
      paused_ = true;
      stepFrame();
      break;
    case GLFW_KEY_R:
      if (auto r = restart(); !r) say(r.error());
      else say("restarted " + scene_.name);
      break;
    case GLFW_KEY_T: speedLevel_ = (speedLevel_ + 1) % 3; break;
    case GLFW_KEY_F: frameBodies(); break;
    case GLFW_KEY_LEFT_BRACKET: ballMass_ = std::max(1e-3, ballMass_ / 2); break;
    case GLFW_KEY_RIGHT_BRACKET: ballMass_ = std::min(1e9, ballMass_ * 2); break;
    case GLFW_KEY_MINUS: ballSpeed_ = std::max(0.1, ballSpeed_ / 1.25); break;
    case GLFW_KEY_EQUAL: ballSpeed_ = std::min(1e4, ballSpeed_ * 1.25); break;
    case GLFW_KEY_COMMA: ballRadius_ = std::max(1e-3, ballRadius_ / 1.25); break;
    case GLFW_KEY_PERIOD: ballRadius_ = std::min(1e3, ballRadius_ * 1.25); break;
    case GLFW_KEY_1: changeSettings(-1, 0, 1); break;
    case GLFW_KEY_2: changeSettings(+1, 0, 1); break;
    case GLFW_KEY_3: changeSettings(0, -0.05, 1); break;
    case GLFW_KEY_4: changeSettings(0, +0.05, 1); break;
    case GLFW_KEY_5: changeSettings(0, 0, 1 / 1.25); break;
    case GLFW_KEY_6: changeSettings(0, 0, 1.25); break;
    case GLFW_KEY_C: layers_.clusters = !layers_.clusters; break;
    case GLFW_KEY_X: layers_.cracks = !layers_.cracks; break;
    case GLFW_KEY_P: layers_.proxies = !layers_.proxies; break;
    case GLFW_KEY_K: layers_.contacts = !layers_.contacts; break;
    case GLFW_KEY_B: layers_.bulletLines = !layers_.bulletLines; break;
    case GLFW_KEY_H: help_ = !help_; break;
    case GLFW_KEY_W: {
      auto written = writeSession();
      say(written ? "session written: " + written.value() : "session not written: " + written.error());
      break;
    }
    default: break;
  }
}

void Viewer::changeSettings(int iterationsDelta, double stiffnessDelta, double toughnessFactor) {
  for (int b = 0; b < world_->bodyCount(); ++b) {
    const BodySettings& now = world_->body(b).settings();
    run::SceneEvent e;
    e.kind = run::SceneEvent::Kind::Settings;
    e.body = b;
    if (iterationsDelta != 0) e.iterations = std::max(1, now.iterations + iterationsDelta);
    if (stiffnessDelta != 0) e.stiffness = std::clamp(now.stiffness + stiffnessDelta, 0.0, 1.0);
    if (toughnessFactor != 1) e.toughness = now.fracture.toughness * toughnessFactor;
    if (auto r = world_->schedule(e); !r) {
      say(world_->bodyName(b) + ": setting refused: " + r.error());
      return;
    }
  }
  // Settings apply before the next step; the overlay shows them once they do.
  say("settings change scheduled for all bodies");
}

void Viewer::shoot(double x, double y) {
  run::SceneEvent e;
  e.kind = run::SceneEvent::Kind::AddRigid;
  run::RigidSpec& r = e.rigid;
  r.name = "shot" + std::to_string(++shots_);
  r.shape.kind = run::RigidShape::Kind::Sphere;
  r.shape.radius = ballRadius_;
  r.mass = ballMass_;
  r.position = camera_.eye();
  r.velocity = ballSpeed_ * camera_.rayDirection(x, y, width_, height_);
  r.friction = 0.5;
  r.restitution = 0.1;
  if (auto done = world_->schedule(e); !done) {
    say("cannot shoot: " + done.error());
    --shots_;
    return;
  }
  session_.rigidAdded(*world_);
}

void Viewer::startDrag(double x, double y) {
  // The particle nearest the cursor on screen, within 12 pixels; the nearest to the eye among those.
  const Vec3 eye = camera_.eye();
  double best = 12 * 12, bestDepth = 1e300;
  for (int b = 0; b < world_->bodyCount(); ++b) {
    const auto xs = world_->body(b).positions();
    for (int i = 0; i < static_cast<int>(xs.size()); ++i) {
      double px, py;
      if (!camera_.project(xs[std::size_t(i)], width_, height_, px, py)) continue;
      const double d2 = (px - x) * (px - x) + (py - y) * (py - y), depth = (xs[std::size_t(i)] - eye).norm();
      if (d2 < best || (d2 <= best + 4 && depth < bestDepth)) {
        if (d2 < best) best = d2;
        bestDepth = depth;
        dragBody_ = b;
        dragParticle_ = i;
      }
    }
  }
  if (dragBody_ < 0) return;
  if (world_->body(dragBody_).isPinned(dragParticle_)) {
    say("that particle is pinned by the scene");
    dragBody_ = dragParticle_ = -1;
    return;
  }
  dragPlanePoint_ = world_->body(dragBody_).positions()[std::size_t(dragParticle_)];
}

void Viewer::endDrag() {
  if (dragBody_ >= 0 && world_) {
    run::SceneEvent e;
    e.kind = run::SceneEvent::Kind::Unpin;
    e.body = dragBody_;
    e.particle = dragParticle_;
    if (auto r = world_->schedule(e); !r) say("release: " + r.error());
  }
  dragBody_ = dragParticle_ = -1;
}

void Viewer::mouseButton(int button, bool press, double x, double y, bool shift) {
  if (press) {
    if (button_ >= 0) return;  // one button at a time
    button_ = button;
    shift_ = shift;
    pressX_ = lastX_ = x;
    pressY_ = lastY_ = y;
    moved_ = false;
    if (button == GLFW_MOUSE_BUTTON_RIGHT) startDrag(x, y);
    return;
  }
  if (button != button_) return;
  if (button == GLFW_MOUSE_BUTTON_LEFT && !moved_ && !shift_) shoot(x, y);
  if (button == GLFW_MOUSE_BUTTON_RIGHT) endDrag();
  button_ = -1;
}

void Viewer::mouseMove(double x, double y) {
  const double dx = x - lastX_, dy = y - lastY_;
  lastX_ = x;
  lastY_ = y;
  if (button_ < 0) return;
  if (std::hypot(x - pressX_, y - pressY_) > 4) moved_ = true;
  if (!moved_) return;
  if (button_ == GLFW_MOUSE_BUTTON_MIDDLE || (button_ == GLFW_MOUSE_BUTTON_LEFT && shift_)) camera_.pan(dx, dy, height_);
  else if (button_ == GLFW_MOUSE_BUTTON_LEFT) camera_.orbit(dx, dy);
}

void Viewer::scroll(double steps) { camera_.zoom(steps); }

void Viewer::stepFrame() {
  if (dragBody_ >= 0) {
    // The dragged particle heads for the cursor's point on the plane through where it was grabbed,
    // facing the camera, arriving in one frame, at most at five body sizes per second.
    const Vec3 eye = camera_.eye(), dir = camera_.rayDirection(lastX_, lastY_, width_, height_);
    const Vec3 n = (camera_.target - eye).normalized();
    const double t = (dragPlanePoint_ - eye).dot(n) / std::max(dir.dot(n), 1e-6);
    const Vec3 goal = eye + t * dir;
    const Vec3 x = world_->body(dragBody_).positions()[std::size_t(dragParticle_)];
    Vec3 v = (goal - x) / scene_.timeStep;
    const Body& body = world_->body(dragBody_);
    Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
    for (const Vec3& p : body.positions()) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const double limit = 5 * std::max((hi - lo).norm(), 1e-3);
    if (v.norm() > limit) v *= limit / v.norm();
    run::SceneEvent e;
    e.kind = run::SceneEvent::Kind::Pin;
    e.body = dragBody_;
    e.particle = dragParticle_;
    e.velocity = v;
    if (auto r = world_->schedule(e); !r) {
      say("drag: " + r.error());
      dragBody_ = dragParticle_ = -1;
    }
  }
  frameStats_ = run::WorldStepStats{};
  for (int s = 0; s < scene_.substeps; ++s) {
    add(frameStats_, world_->step());
    session_.stepped(*world_);
  }
  frameEvents_ = frameStats_.fractureEvents;
  fractureEvents_ += frameEvents_;
  ++frame_;
}

void Viewer::advanceFrame() {
  if (!paused_) stepFrame();
}

void Viewer::advanceRealTime(double realSeconds) {
  if (paused_) {
    pending_ = 0;
    return;
  }
  pending_ = std::min(pending_ + realSeconds * kSpeeds[speedLevel_], 2 * scene_.timeStep);
  for (int k = 0; k < 2 && pending_ >= scene_.timeStep; ++k) {
    pending_ -= scene_.timeStep;
    stepFrame();
  }
}

std::vector<std::string> Viewer::overlayLines() const {
  const run::WorldStepStats& f = frameStats_;
  const StepStats& c = f.core;
  std::vector<std::string> l;
  l.push_back("cleave-view: " + scene_.name + "   frame " + std::to_string(frame_) + "   t " + fixed(world_->time(), 3) +
              " s   " + (paused_ ? "paused" : "running") + "   speed " +
              (speedLevel_ == 0 ? "1" : speedLevel_ == 1 ? "1/4" : "1/16"));
  l.push_back("frame " + fixed(f.stepMs, 2) + " ms: bullet+coupling " + fixed(f.bulletMs, 2) + "  predict " +
              fixed(c.predictMs, 2) + "  shape matching " + fixed(c.shapeMatchingMs, 2));
  l.push_back("    fracture: detection " +
              fixed(c.fractureDetectionMs, 2) + "  splitting " + fixed(c.splittingMs, 2) + "  vertices " +
              fixed(c.fractureVerticesMs, 2) + "  surface " + fixed(c.surfaceRebuildMs, 2));
  l.push_back("fragments " + std::to_string(f.fragments) + "   clusters " + std::to_string(f.clusters) +
              "   fracture events " + std::to_string(fractureEvents_) + " (" + std::to_string(frameEvents_) +
              " this frame)   debris " + std::to_string(f.debris) + "   shots " + std::to_string(shots_));
  l.push_back("ball " + fixed(ballMass_, 1) + " kg  " + fixed(ballSpeed_, 1) + " m/s  radius " + fixed(ballRadius_, 3) +
              " m");
  if (world_->bodyCount() > 0) {
    const BodySettings& s = world_->body(0).settings();
    l.push_back(world_->bodyName(0) + ": iterations " + std::to_string(s.iterations) + "  stiffness " +
                fixed(s.stiffness, 2) + "  toughness " + fixed(s.fracture.toughness, 4) +
                (s.fracture.enabled ? "" : " (fracture off)"));
  }
  std::string on = "layers:";
  for (const auto& [flag, name] : {std::pair{layers_.clusters, " clusters"}, std::pair{layers_.cracks, " cracks"},
                                   std::pair{layers_.proxies, " proxies"}, std::pair{layers_.contacts, " contacts"},
                                   std::pair{layers_.bulletLines, " bullet"}})
    if (flag) on += name;
  l.push_back(on + "   h: help");
  return l;
}

void Viewer::draw(GlDraw& gl, int width, int height) {
  width_ = width;
  height_ = height;
  const Eigen::Matrix4f vp = camera_.projection(double(width) / std::max(height, 1)) * camera_.view();
  const Vec3 toLight = (0.4 * (camera_.eye() - camera_.target).normalized() + Vec3(0.3, 1, 0.2)).normalized();
  gl.begin(width, height, vp, toLight);
  const double tile = std::pow(10.0, std::round(std::log10(std::max(camera_.distance, 1e-3) / 8)));
  const SceneGeometry g = drawScene(*world_, layers_, camera_.target, tile, {dragBody_, dragParticle_});
  gl.triangles(g.triangles);
  gl.lines(g.lines);
  gl.lines(g.marks, true);
  std::vector<float> text;
  const double scale = width >= 1200 ? 1.5 : 1;  // stb_easy_font's 12-pixel lines, larger on large windows
  double y = addTextPanel(text, 8, 8, overlayLines(), scale, Vec3(0.1, 0.1, 0.12));
  if (help_) addTextPanel(text, 8, y + 8, kHelp, scale, Vec3(0.1, 0.2, 0.45));
  if (!message_.empty()) addTextPanel(text, 8, height - 8 - 20 * scale, {message_}, scale, Vec3(0.45, 0.1, 0.1));
  gl.overlay(text);
}

std::string Viewer::overlayJson() const {
  const run::WorldStepStats& f = frameStats_;
  nlohmann::json j = {
      {"scene", scene_.name},
      {"frame", frame_},
      {"step", world_->stepCount()},
      {"time_s", world_->time()},
      {"fragments", f.fragments},
      {"clusters", f.clusters},
      {"fracture_events", fractureEvents_},
      {"debris", f.debris},
      {"shots", shots_},
      {"rigid_bodies_in_world", 0},
      {"frame_ms",
       {{"step_ms", f.stepMs},
        {"bullet_ms", f.bulletMs},
        {"predict_ms", f.core.predictMs},
        {"shape_matching_ms", f.core.shapeMatchingMs},
        {"fracture_detection_ms", f.core.fractureDetectionMs},
        {"splitting_ms", f.core.splittingMs},
        {"fracture_vertices_ms", f.core.fractureVerticesMs},
        {"surface_rebuild_ms", f.core.surfaceRebuildMs}}}};
  int inWorld = 0;
  for (int r = 0; r < world_->rigidCount(); ++r) inWorld += world_->rigidInWorld(r) ? 1 : 0;
  j["rigid_bodies_in_world"] = inWorld;
  return j.dump(2) + "\n";
}

Result<std::string> Viewer::writeSession() { return session_.write(options_.sessionFolder, scene_, *world_); }

}  // namespace cleave::view
