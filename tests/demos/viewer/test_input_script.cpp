// cleave-view's input scripts (demos/view/input_script.h): every action parses to the events the
// viewer is fed, in file order; a click is a press and a release at one pixel; and every malformed
// line is refused with the script's name and line number.
#include <gtest/gtest.h>

#include <GLFW/glfw3.h>

#include "input_script.h"

namespace cleave::view {
namespace {

TEST(InputScript, ParsesEveryActionInOrder) {
  const auto s = parseInputScript(
      "# a comment line\n"
      "\n"
      "0 key f\n"
      "5 click 300 250   # shoot\n"
      "8 press right 10 20\n"
      "9 move 11.5 21\n"
      "14 release right 12 22\n"
      "15 scroll -2\n"
      "16 key space\n"
      "16 key [\n",
      "t.script");
  ASSERT_TRUE(s) << s.error();
  const std::vector<InputEvent>& e = s.value();
  ASSERT_EQ(e.size(), 9u);
  EXPECT_EQ(e[0].kind, InputEvent::Kind::Key);
  EXPECT_EQ(e[0].key, GLFW_KEY_F);
  EXPECT_EQ(e[1].kind, InputEvent::Kind::Press);
  EXPECT_EQ(e[2].kind, InputEvent::Kind::Release);
  for (int k : {1, 2}) {
    EXPECT_EQ(e[k].frame, 5);
    EXPECT_EQ(e[k].button, 0);
    EXPECT_EQ(e[k].x, 300);
    EXPECT_EQ(e[k].y, 250);
    EXPECT_EQ(e[k].line, 4);
  }
  EXPECT_EQ(e[3].kind, InputEvent::Kind::Press);
  EXPECT_EQ(e[3].button, 1);
  EXPECT_EQ(e[4].kind, InputEvent::Kind::Move);
  EXPECT_EQ(e[4].x, 11.5);
  EXPECT_EQ(e[5].kind, InputEvent::Kind::Release);
  EXPECT_EQ(e[5].button, 1);
  EXPECT_EQ(e[6].kind, InputEvent::Kind::Scroll);
  EXPECT_EQ(e[6].y, -2);
  EXPECT_EQ(e[7].key, GLFW_KEY_SPACE);
  EXPECT_EQ(e[8].key, GLFW_KEY_LEFT_BRACKET);
  EXPECT_EQ(e[8].frame, 16);
}

TEST(InputScript, EveryKeyNameTheViewerUsesIsKnown) {
  for (const char* n : {"a", "z", "0", "9", "[", "]", "-", "=", ",", ".", "space", "esc"})
    EXPECT_GE(keyFromName(n), 0) << n;
  EXPECT_EQ(keyFromName("A"), -1);
  EXPECT_EQ(keyFromName("enter"), -1);
  EXPECT_EQ(keyFromName(""), -1);
}

TEST(InputScript, MalformedLinesAreRefusedWithTheirLine) {
  const std::pair<const char*, const char*> cases[] = {
      {"click 3 4\n", "s.script:1: expected a frame number first"},
      {"0 key f\n-1 key f\n", "s.script:2: the frame must be >= 0"},
      {"3\n", "s.script:1: expected an action"},
      {"3 click 4\n", "s.script:1: click needs a pixel"},
      {"3 press up 1 2\n", "s.script:1: press needs a button"},
      {"3 release left\n", "s.script:1: release needs a pixel"},
      {"3 scroll\n", "s.script:1: scroll needs a number"},
      {"3 key enter\n", "s.script:1: key needs a name"},
      {"3 jump\n", "s.script:1: unknown action \"jump\""},
      {"3 move 1 2 3\n", "s.script:1: unexpected \"3\""},
      {"5 key f\n\n4 key f\n", "s.script:3: frame 4 comes before the previous line's"},
  };
  for (const auto& [text, message] : cases) {
    const auto s = parseInputScript(text, "s.script");
    ASSERT_FALSE(s) << text;
    EXPECT_NE(s.error().find(message), std::string::npos) << s.error();
  }
}

TEST(InputScript, AMissingFileIsNamed) {
  const auto s = loadInputScript("/nonexistent/x.script");
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("/nonexistent/x.script: cannot read"), std::string::npos);
}

}  // namespace
}  // namespace cleave::view
