// cleave-view's orbit camera (demos/view/orbit_camera.h): the ray through a pixel projects back onto
// that pixel, the window's centre looks at the target, the view matrix maps the eye to the origin and
// the target onto −Z, orbiting keeps the distance, panning moves eye and target together, and a scene
// camera converts to an orbit with the same eye — for several poses and window shapes.
#include <gtest/gtest.h>

#include <cmath>

#include "orbit_camera.h"

namespace cleave::view {
namespace {

std::vector<OrbitCamera> poses() {
  std::vector<OrbitCamera> out;
  for (double yaw : {0.0, 0.7, -2.5})
    for (double pitch : {-0.4, 0.3, 1.2}) {
      OrbitCamera c;
      c.target = Vec3(0.3, -1.2, 4);
      c.yaw = yaw;
      c.pitch = pitch;
      c.distance = 2.5 + yaw * yaw;
      c.fovDegrees = 30 + 20 * pitch;
      out.push_back(c);
    }
  return out;
}

TEST(OrbitCamera, RayThroughAPixelProjectsBackOntoIt) {
  for (const OrbitCamera& c : poses())
    for (const auto& [w, h] : {std::pair{640, 480}, std::pair{300, 900}})
      for (const auto& [x, y] : {std::pair{0.0, 0.0}, std::pair{123.0, 77.0}, std::pair{w - 1.0, h - 1.0}}) {
        const Vec3 p = c.eye() + 3.7 * c.rayDirection(x, y, w, h);
        double px, py;
        ASSERT_TRUE(c.project(p, w, h, px, py));
        EXPECT_NEAR(px, x, 1e-9);
        EXPECT_NEAR(py, y, 1e-9);
      }
}

TEST(OrbitCamera, TheCentreLooksAtTheTargetAndBehindIsNotProjected) {
  for (const OrbitCamera& c : poses()) {
    double px, py;
    ASSERT_TRUE(c.project(c.target, 640, 480, px, py));
    EXPECT_NEAR(px, 319.5, 1e-9);
    EXPECT_NEAR(py, 239.5, 1e-9);
    EXPECT_FALSE(c.project(2 * c.eye() - c.target, 640, 480, px, py));
    EXPECT_NEAR((c.eye() - c.target).norm(), c.distance, 1e-12);
  }
}

TEST(OrbitCamera, ViewMatrixPutsTheEyeAtTheOriginLookingDownMinusZ) {
  for (const OrbitCamera& c : poses()) {
    const Eigen::Matrix4d v = c.view().cast<double>();
    const Eigen::Vector4d eye = v * c.eye().homogeneous(), target = v * c.target.homogeneous();
    EXPECT_NEAR(eye.head<3>().norm(), 0, 1e-5);
    EXPECT_NEAR(target.x(), 0, 1e-5);
    EXPECT_NEAR(target.y(), 0, 1e-5);
    EXPECT_NEAR(target.z(), -c.distance, 1e-5 * c.distance);
    // The projection puts the target's depth inside the clip volume.
    const Eigen::Vector4d clip = c.projection(4.0 / 3).cast<double>() * target;
    EXPECT_LT(std::abs(clip.z() / clip.w()), 1.0);
  }
}

TEST(OrbitCamera, OrbitKeepsTheDistancePanMovesEyeAndTargetTogether) {
  for (OrbitCamera c : poses()) {
    const Vec3 target = c.target, eye = c.eye();
    c.orbit(40, -25);
    EXPECT_EQ(c.target, target);
    EXPECT_NEAR((c.eye() - c.target).norm(), c.distance, 1e-12);
    EXPECT_GT((c.eye() - eye).norm(), 1e-3);
    OrbitCamera p = c;
    p.pan(30, 10, 480);
    EXPECT_NEAR(((p.eye() - c.eye()) - (p.target - c.target)).norm(), 0, 1e-12);
    EXPECT_NEAR((p.target - c.target).dot(c.target - c.eye()), 0, 1e-9);  // in the view plane
    const double d = c.distance;
    c.zoom(2);
    EXPECT_LT(c.distance, d);
  }
}

TEST(OrbitCamera, ASceneCameraKeepsItsEyeAndTarget) {
  run::Camera s;
  s.eye = Vec3(3.0, 1.8, 3.5);
  s.target = Vec3(0, 0.7, -0.3);
  s.fovDegrees = 40;
  const OrbitCamera c = OrbitCamera::from(s);
  EXPECT_NEAR((c.eye() - s.eye).norm(), 0, 1e-12);
  EXPECT_EQ(c.target, s.target);
  EXPECT_EQ(c.fovDegrees, 40);
}

}  // namespace
}  // namespace cleave::view
