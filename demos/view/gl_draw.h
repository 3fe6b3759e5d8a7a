// GlDraw: the viewer's whole use of OpenGL 3.3 core — lit triangles, coloured lines and 2D text
// quads, each streamed from a float array per draw — and reading the frame back for screenshots.
// Needs a current OpenGL 3.3 core context (GLFW's window).
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "cleave/result.h"
#include "cleave/types.h"
#include "png_image.h"

namespace cleave::view {

class GlDraw {
 public:
  static Result<std::unique_ptr<GlDraw>> create();
  ~GlDraw();
  GlDraw(const GlDraw&) = delete;
  GlDraw& operator=(const GlDraw&) = delete;

  // Clears the frame; `toLight` is the unit direction towards the light (world space).
  void begin(int width, int height, const Eigen::Matrix4f& viewProjection, const Vec3& toLight);
  // 9 floats per vertex (position, normal, colour), 3 vertices per triangle; lit from both sides.
  void triangles(const std::vector<float>& vertices);
  // 6 floats per vertex (position, colour), 2 vertices per line; unlit, `onTop` ignores depth.
  void lines(const std::vector<float>& vertices, bool onTop = false);
  // 5 floats per vertex (x, y in pixels from the top left, colour), 3 per triangle; drawn over everything.
  void overlay(const std::vector<float>& vertices);
  // The frame drawn so far, top row first.
  run::Image read() const;

 private:
  GlDraw() = default;
  void stream(const std::vector<float>& vertices, const std::vector<int>& sizes);
  unsigned mesh_ = 0, line_ = 0, flat_ = 0;  // programs
  unsigned vao_ = 0, vbo_ = 0;
  int width_ = 0, height_ = 0;
};

}  // namespace cleave::view
