// cleave-view: an interactive viewer for cleave-run's JSON scenes (GLFW + OpenGL 3.3 core). It runs
// the same scene code as cleave-run; its controls are on screen (h) and in docs/viewer.md.
//
// Scripted use: --script FILE feeds timed mouse and key events (input_script.h), --screenshot FILE
// --frames N runs exactly N frames, one per drawn frame, then writes the picture and, beside it
// (FILE with .json), the overlay's figures, and exits.
//
// Exit codes: 0 done, 2 bad scene, script or arguments, 3 no OpenGL 3.3 window or a failed write.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <GLFW/glfw3.h>

#include "cleave/thread_pool.h"
#include "gl_draw.h"
#include "input_script.h"
#include "viewer.h"

using namespace cleave;
using namespace cleave::view;

namespace {

struct Options {
  ViewerOptions viewer;
  std::string screenshot;
  int frames = -1;
  std::string script;
  int threads = 1;
};

Viewer& viewerOf(GLFWwindow* w) { return *static_cast<Viewer*>(glfwGetWindowUserPointer(w)); }

void onKey(GLFWwindow* w, int key, int, int action, int) {
  if (action == GLFW_PRESS || action == GLFW_REPEAT) viewerOf(w).key(key);
}
void onButton(GLFWwindow* w, int button, int action, int mods) {
  double x, y;
  glfwGetCursorPos(w, &x, &y);
  viewerOf(w).mouseButton(button, action == GLFW_PRESS, x, y, (mods & GLFW_MOD_SHIFT) != 0);
}
void onMove(GLFWwindow* w, double x, double y) { viewerOf(w).mouseMove(x, y); }
void onScroll(GLFWwindow* w, double, double dy) { viewerOf(w).scroll(dy); }
void onError(int code, const char* what) { std::fprintf(stderr, "cleave-view: GLFW error %d: %s\n", code, what); }

void feed(Viewer& v, const InputEvent& e) {
  switch (e.kind) {
    case InputEvent::Kind::Press:
    case InputEvent::Kind::Release:
      v.mouseMove(e.x, e.y);
      v.mouseButton(e.button, e.kind == InputEvent::Kind::Press, e.x, e.y, false);
      break;
    case InputEvent::Kind::Move: v.mouseMove(e.x, e.y); break;
    case InputEvent::Kind::Scroll: v.scroll(e.y); break;
    case InputEvent::Kind::Key: v.key(e.key); break;
  }
}

int runViewer(const Options& opt) {
  std::vector<InputEvent> script;
  if (!opt.script.empty()) {
    auto s = loadInputScript(opt.script);
    if (!s) {
      std::fprintf(stderr, "cleave-view: %s\n", s.error().c_str());
      return 2;
    }
    script = std::move(s).value();
  }
  const bool scripted = opt.frames >= 0;

  glfwSetErrorCallback(onError);
  if (!glfwInit()) {
    std::fprintf(stderr, "cleave-view: cannot start GLFW (no display? run under xvfb-run for pictures)\n");
    return 3;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_RESIZABLE, scripted ? GLFW_FALSE : GLFW_TRUE);
  GLFWwindow* window = glfwCreateWindow(opt.viewer.width, opt.viewer.height, "cleave-view", nullptr, nullptr);
  if (!window) {
    std::fprintf(stderr, "cleave-view: cannot open a window with OpenGL 3.3 core\n");
    glfwTerminate();
    return 3;
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(scripted ? 0 : 1);

  int code = 0;
  {
    auto gl = GlDraw::create();
    std::unique_ptr<ThreadPoolTaskSystem> pool;
    if (opt.threads > 1) pool = std::make_unique<ThreadPoolTaskSystem>(opt.threads);
    TaskSystem& tasks = pool ? *pool : serialTaskSystem();
    auto viewer = gl ? Viewer::create(opt.viewer, tasks) : Result<std::unique_ptr<Viewer>>(Error{gl.error()});
    if (!viewer) {
      std::fprintf(stderr, "cleave-view: %s\n", viewer.error().c_str());
      code = gl ? 2 : 3;
    } else {
      Viewer& v = *viewer.value();
      glfwSetWindowUserPointer(window, &v);
      glfwSetKeyCallback(window, onKey);
      glfwSetMouseButtonCallback(window, onButton);
      glfwSetCursorPosCallback(window, onMove);
      glfwSetScrollCallback(window, onScroll);
      std::size_t next = 0;
      auto last = std::chrono::steady_clock::now();
      while (!glfwWindowShouldClose(window) && !v.quitRequested()) {
        int w, h;
        glfwGetFramebufferSize(window, &w, &h);
        // Script events of this frame, then the frame's step, then the picture.
        for (; next < script.size() && script[next].frame <= v.frame(); ++next) feed(v, script[next]);
        if (scripted && v.frame() >= opt.frames) {
          v.draw(*gl.value(), w, h);
          if (!opt.screenshot.empty()) {
            const run::Image image = gl.value()->read();
            const std::string json = std::filesystem::path(opt.screenshot).replace_extension(".json").string();
            std::ofstream out(json);
            out << v.overlayJson();
            if (auto r = run::writePng(opt.screenshot, image); !r || !out) {
              std::fprintf(stderr, "cleave-view: %s\n", r ? (json + ": write failed").c_str() : r.error().c_str());
              code = 3;
            } else {
              std::printf("cleave-view: frame %d: %s and %s\n", v.frame(), opt.screenshot.c_str(), json.c_str());
            }
          }
          break;
        }
        const auto now = std::chrono::steady_clock::now();
        if (scripted) v.advanceFrame();
        else v.advanceRealTime(std::chrono::duration<double>(now - last).count());
        last = now;
        v.draw(*gl.value(), w, h);
        glfwSwapBuffers(window);
        glfwPollEvents();
      }
      glfwSetWindowUserPointer(window, nullptr);
    }
  }
  glfwDestroyWindow(window);
  glfwTerminate();
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  CLI::App app{"cleave-view: run a cleave JSON scene in an interactive window (h shows the controls)"};
  app.add_option("scene", opt.viewer.scenePath, "scene file (JSON), as for cleave-run")->required();
  app.add_option("--set", opt.viewer.overrides, "override a scene value: key.path=JSON, as cleave-run's --set")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app.add_option("--session", opt.viewer.sessionFolder, "folder the w key writes the session to (default out/<scene>-session)");
  app.add_option("--trace-every", opt.viewer.traceEvery, "full particle positions every K steps in the session trace")
      ->check(CLI::Range(1, 1'000'000));
  app.add_option("--script", opt.script, "timed mouse and key events to play (see docs/viewer.md)");
  app.add_option("--frames", opt.frames, "run exactly this many frames, one per drawn frame, then exit")
      ->check(CLI::Range(0, 10'000'000));
  app.add_option("--screenshot", opt.screenshot, "after --frames, write the picture here (PNG) and its figures beside it (.json)");
  app.add_option("--width", opt.viewer.width, "window width, pixels")->check(CLI::Range(64, 8192));
  app.add_option("--height", opt.viewer.height, "window height, pixels")->check(CLI::Range(64, 8192));
  app.add_option("--threads", opt.threads, "threads for the core solver (results are identical for any count)")
      ->check(CLI::Range(1, 256));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  if (!opt.screenshot.empty() && opt.frames < 0) {
    std::fprintf(stderr, "cleave-view: --screenshot needs --frames N\n");
    return 2;
  }
  return runViewer(opt);
}
