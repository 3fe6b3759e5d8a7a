// Input scripts: timed keyboard and mouse events for cleave-view, so a test (or a scripted picture)
// drives the viewer as a user would. One event per line, '#' starts a comment:
//
//   <frame> click <x> <y>                      left click at pixel (x, y) from the top left: shoots a ball
//   <frame> press|release left|right|middle <x> <y>
//   <frame> move <x> <y>                       the cursor moves (drags while a button is held)
//   <frame> scroll <steps>                     mouse wheel, > 0 zooms in
//   <frame> key <name>                         a key: a letter or digit, space, [ ] - = , . or esc
//
// Events fire, in file order, before the viewer advances past `frame` (0 = before the first step).
#pragma once

#include <string>
#include <vector>

#include "cleave/result.h"

namespace cleave::view {

struct InputEvent {
  enum class Kind { Press, Release, Move, Scroll, Key };
  Kind kind = Kind::Key;
  int frame = 0;
  int button = 0;   // 0 left, 1 right, 2 middle (GLFW's numbering)
  double x = 0, y = 0;  // pixels; scroll: steps in y
  int key = 0;      // GLFW key code
  int line = 0;     // in the script, for messages
};

// Parses the script; errors name the file and line.
Result<std::vector<InputEvent>> parseInputScript(const std::string& text, const std::string& name);
Result<std::vector<InputEvent>> loadInputScript(const std::string& path);

// The GLFW key code of a script key name, or -1.
int keyFromName(const std::string& name);

}  // namespace cleave::view
