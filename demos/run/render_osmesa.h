// Headless pictures through OSMesa (software OpenGL, legacy fixed-function pipeline): the bodies'
// surfaces shaded with one light, fracture faces in another colour, Bullet's rigid bodies in blue-grey
// and ground planes as a checkerboard, seen from the scene's fixed camera.
#pragma once

#include <memory>

#include "camera_fit.h"
#include "cleave/result.h"
#include "png_image.h"
#include "scene.h"
#include "scene_world.h"
#include "surface_frame.h"

namespace cleave::run {

class Renderer {
 public:
  static Result<std::unique_ptr<Renderer>> create(int width, int height);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  Image render(const SceneWorld& world, const FrameSurface& surface, const Camera& camera);

 private:
  Renderer() = default;
  struct Context;
  std::unique_ptr<Context> ctx_;
  int width_ = 0, height_ = 0;
};

}  // namespace cleave::run
