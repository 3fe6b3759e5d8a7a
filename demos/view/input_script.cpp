#include "input_script.h"

#include <GLFW/glfw3.h>

#include <fstream>
#include <sstream>

namespace cleave::view {

int keyFromName(const std::string& n) {
  if (n.size() == 1) {
    const char c = n[0];
    if (c >= 'a' && c <= 'z') return GLFW_KEY_A + (c - 'a');
    if (c >= '0' && c <= '9') return GLFW_KEY_0 + (c - '0');
    switch (c) {
      case '[': return GLFW_KEY_LEFT_BRACKET;
      case ']': return GLFW_KEY_RIGHT_BRACKET;
      case '-': return GLFW_KEY_MINUS;
      case '=': return GLFW_KEY_EQUAL;
      case ',': return GLFW_KEY_COMMA;
      case '.': return GLFW_KEY_PERIOD;
      default: return -1;
    }
  }
  if (n == "space") return GLFW_KEY_SPACE;
  if (n == "esc") return GLFW_KEY_ESCAPE;
  return -1;
}

Result<std::vector<InputEvent>> parseInputScript(const std::string& text, const std::string& name) {
  std::vector<InputEvent> events;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const std::size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    std::string action;
    InputEvent e;
    e.line = number;
    if (!(words >> e.frame)) {
      words.clear();
      if (words >> action) return Error{name + ":" + std::to_string(number) + ": expected a frame number first"};
      continue;  // blank line
    }
    const std::string where = name + ":" + std::to_string(number) + ": ";
    if (e.frame < 0) return Error{where + "the frame must be >= 0"};
    if (!(words >> action)) return Error{where + "expected an action after the frame"};
    auto readButton = [&]() -> bool {
      std::string b;
      if (!(words >> b)) return false;
      e.button = b == "left" ? 0 : b == "right" ? 1 : b == "middle" ? 2 : -1;
      return e.button >= 0;
    };
    auto readPixel = [&]() { return static_cast<bool>(words >> e.x >> e.y); };
    if (action == "click") {
      if (!readPixel()) return Error{where + "click needs a pixel: click <x> <y>"};
      e.kind = InputEvent::Kind::Press;
      events.push_back(e);
      e.kind = InputEvent::Kind::Release;
    } else if (action == "press" || action == "release") {
      e.kind = action == "press" ? InputEvent::Kind::Press : InputEvent::Kind::Release;
      if (!readButton()) return Error{where + action + " needs a button: left, right or middle"};
      if (!readPixel()) return Error{where + action + " needs a pixel after the button"};
    } else if (action == "move") {
      e.kind = InputEvent::Kind::Move;
      if (!readPixel()) return Error{where + "move needs a pixel: move <x> <y>"};
    } else if (action == "scroll") {
      e.kind = InputEvent::Kind::Scroll;
      if (!(words >> e.y)) return Error{where + "scroll needs a number of steps"};
    } else if (action == "key") {
      e.kind = InputEvent::Kind::Key;
      std::string k;
      if (!(words >> k) || (e.key = keyFromName(k)) < 0)
        return Error{where + "key needs a name: a letter, a digit, space, esc, [ ] - = , or ."};
    } else {
      return Error{where + "unknown action \"" + action + "\" (click, press, release, move, scroll, key)"};
    }
    std::string extra;
    if (words >> extra) return Error{where + "unexpected \"" + extra + "\" at the end of the line"};
    if (!events.empty() && e.frame < events.back().frame)
      return Error{where + "frame " + std::to_string(e.frame) + " comes before the previous line's"};
    events.push_back(e);
  }
  return events;
}

Result<std::vector<InputEvent>> loadInputScript(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot read the input script"};
  std::ostringstream text;
  text << in.rdbuf();
  return parseInputScript(text.str(), path);
}

}  // namespace cleave::view
