// A camera framing the bodies' current bounds and the rigid bodies in the world (planes aside), for
// scenes that give none (cleave-run's pictures, cleave-view's first view).
#pragma once

#include "scene.h"
#include "scene_world.h"

namespace cleave::run {

Camera fitCamera(const SceneWorld& world, double fovDegrees = 40);

}  // namespace cleave::run
