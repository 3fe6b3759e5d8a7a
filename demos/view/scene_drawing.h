// What the viewer draws of a running scene, as GlDraw vertex arrays: the bodies' surfaces (crack
// faces in their own colour), Bullet's rigid bodies and ground planes, and the layers the keys toggle
// (cluster centres, crack planes, Bullet's debug drawing of proxies, contacts and bounds).
#pragma once

#include <utility>
#include <vector>

#include "scene_world.h"

namespace cleave::view {

struct Layers {
  bool clusters = false;     // cluster centres as crosses
  bool cracks = false;       // crack planes as squares, with their normal
  bool proxies = false;      // Bullet's wireframe of every collision shape (the bodies' proxies among them)
  bool contacts = false;     // Bullet's contact points
  bool bulletLines = false;  // everything Bullet's btIDebugDraw gives (wireframes, bounds, contacts, actions)
};

struct SceneGeometry {
  std::vector<float> triangles;  // GlDraw::triangles layout
  std::vector<float> lines;      // GlDraw::lines layout, depth-tested
  std::vector<float> marks;      // lines drawn over everything (the dragged particle)
};

// `dragged` is {body, particle} of a particle held by the mouse, or {-1, -1}; the ground's tiles are
// placed around `around`, `tile` metres wide.
SceneGeometry drawScene(run::SceneWorld& world, const Layers& layers, const Vec3& around, double tile,
                        std::pair<int, int> dragged);

}  // namespace cleave::view
