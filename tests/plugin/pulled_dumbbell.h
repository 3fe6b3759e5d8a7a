// The plugin tests' fracture scene: a dumbbell (2 rings unless told) standing on a Bullet floor, its lower ball pinned
// and its upper ball pulled up at 0.5 m/s until the bar breaks (test_bullet_fragments, test_bullet_debris).
#pragma once

#include <memory>

#include "plugin_test_world.h"

namespace cleave::bullet::test {

struct PulledDumbbell {
  DumbbellShape shape{.ballRadius = 0.1, .barRadius = 0.05, .barLength = 0.2};
  double half = shape.barLength / 2 + 2 * shape.ballRadius;  // m: the dumbbell's half height
  std::shared_ptr<const BodyAsset> asset;
  BodySettings settings;
  BulletCouplingSettings coupling;

  // spacing: m, the lattice cell of the mesh (≈ particle spacing); rings: the clusters' size in edge hops.
  explicit PulledDumbbell(double spacing, int rings = 2) {
    asset = cookBody(makeDumbbell(shape, spacing).value(), CookSettings{.density = 1000, .rings = rings}).value();
    settings.iterations = 10;
    settings.rotationMethod = RotationMethod::WarmQuaternion;
    settings.fracture.enabled = true;
    settings.fracture.toughness = 0.2;
    settings.fracture.deformationLimit = 0.6;
    coupling.regionSize = 0.1;
    coupling.rollingFriction = 0.05;  // the pieces are balls with a stub: without it they roll on and on
  }

  // Adds a floor (static plane y = 0) to `w` and the body standing on it, with its balls pinned.
  std::unique_ptr<FractureBody> addTo(TestWorld& w) const {
    w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
    auto body = makeBody(asset, btVector3(0, btScalar(half + coupling.margin), 0), settings, coupling);
    body->addToWorld(w.world.get());
    const auto& rest = asset->mesh.rest;
    for (int i = 0; i < body->particleCount(); ++i) {
      if (rest[i].y() < -(half - 0.07)) body->pin(i);                      // lower ball held
      if (rest[i].y() > half - 0.07) body->pin(i, btVector3(0, 0.5f, 0));  // upper ball pulled up
    }
    return body;
  }
};

}  // namespace cleave::bullet::test
