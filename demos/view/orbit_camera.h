// OrbitCamera: a camera turning around a target point (yaw, pitch, distance; Y up), as in Bullet's
// example browser: its matrices, and the conversions between window pixels and world rays.
#pragma once

#include <algorithm>

#include <Eigen/Core>

#include "cleave/types.h"
#include "scene.h"

namespace cleave::view {

struct OrbitCamera {
  Vec3 target = Vec3::Zero();  // m, world
  double yaw = 0;              // rad, about +Y; 0 looks along −Z
  double pitch = 0.3;          // rad, above the horizon
  double distance = 3;         // m
  double fovDegrees = 40;      // vertical

  static OrbitCamera from(const run::Camera& camera);
  Vec3 eye() const;
  Eigen::Matrix4f view() const;
  Eigen::Matrix4f projection(double aspect) const;
  double nearZ() const { return std::max(1e-4, 0.01 * distance); }
  double farZ() const { return 200 * distance + 100; }

  void orbit(double dxPixels, double dyPixels);                // a drag of the left button
  void pan(double dxPixels, double dyPixels, int windowHeight);  // the target follows the cursor
  void zoom(double wheelSteps);                                // > 0 moves closer

  // The ray from the eye through pixel (x, y) (origin at the window's top left): a unit direction.
  Vec3 rayDirection(double x, double y, int width, int height) const;
  // Pixel (x, y) of a world point and whether it lies in front of the eye.
  bool project(const Vec3& p, int width, int height, double& x, double& y) const;
};

}  // namespace cleave::view
