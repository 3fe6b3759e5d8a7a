// The bunny asset the plugin tests share (uses the tests' CLEAVE_ASSETS definition).
#pragma once

#include <algorithm>
#include <memory>
#include <string>

#include "cleave/body_asset.h"
#include "cleave/surface_mesh.h"
#include "cleave/tetrahedralize.h"

namespace cleave::bullet::test {

// The bunny of the bunny_ears scene (demos/assets/bunny.obj, 0.48 m tall, ~900 vertices, 2 rings), cooked once.
inline std::shared_ptr<const BodyAsset> bunnyAsset() {
  static std::shared_ptr<const BodyAsset> asset = [] {
    TriangleSurface s = readObj(std::string(CLEAVE_ASSETS) + "/bunny.obj").value();
    double lo = 1e300, hi = -1e300;
    for (const Vec3& v : s.vertices) lo = std::min(lo, v.y()), hi = std::max(hi, v.y());
    for (Vec3& v : s.vertices) v *= 0.48 / (hi - lo);
    TetrahedralizeOptions options;
    options.targetVertexCount = 900;
    return cookBody(tetrahedralizeSurface(s, options).value(), CookSettings{.density = 1000, .rings = 2}).value();
  }();
  return asset;
}

}  // namespace cleave::bullet::test
