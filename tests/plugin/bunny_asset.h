// The bunny asset the plugin tests share (uses the tests' CLEAVE_ASSETS definition).
#pragma once

#include <memory>

#include "bunny_mesh.h"
#include "cleave/body_asset.h"

namespace cleave::bullet::test {

// The bunny of the bunny_ears scene (demos/assets/bunny.obj, 0.48 m tall, ~900 vertices, 2 rings), cooked once.
inline std::shared_ptr<const BodyAsset> bunnyAsset() {
  static std::shared_ptr<const BodyAsset> asset = [] {
    return cookBody(tetrahedralisedBunny(0.48, 900).value(), CookSettings{.density = 1000, .rings = 2}).value();
  }();
  return asset;
}

}  // namespace cleave::bullet::test
