#include "camera_fit.h"

#include <algorithm>
#include <cmath>

namespace cleave::run {

Camera fitCamera(const SceneWorld& world, double fovDegrees) {
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (int b = 0; b < world.bodyCount(); ++b)
    for (const Vec3& x : world.body(b).positions()) {
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
  for (int r = 0; r < world.rigidCount(); ++r) {
    if (world.rigidSpec(r).shape.kind == RigidShape::Kind::Plane || !world.rigidInWorld(r)) continue;
    const Eigen::Isometry3d t = world.rigidTransform(r);
    for (const Vec3& v : world.rigidMesh(r).vertices) {
      lo = lo.cwiseMin(t * v);
      hi = hi.cwiseMax(t * v);
    }
  }
  Camera c;
  c.automatic = true;
  c.fovDegrees = fovDegrees;
  if (!(lo.x() <= hi.x())) return c;
  c.target = 0.5 * (lo + hi);
  const double radius = std::max(0.5 * (hi - lo).norm(), 1e-3);
  const double distance = 1.15 * radius / std::sin(0.5 * fovDegrees * M_PI / 180);
  c.eye = c.target + distance * Vec3(0.45, 0.35, 1).normalized();
  c.up = Vec3::UnitY();
  return c;
}

}  // namespace cleave::run
