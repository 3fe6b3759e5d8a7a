#include "orbit_camera.h"

#include <algorithm>
#include <cmath>

namespace cleave::view {

namespace {

// The camera's right, up and forward axes in world space.
void axes(const OrbitCamera& c, Vec3& right, Vec3& up, Vec3& forward) {
  forward = (c.target - c.eye()).normalized();
  right = forward.cross(Vec3::UnitY()).normalized();
  up = right.cross(forward);
}

}  // namespace

OrbitCamera OrbitCamera::from(const run::Camera& camera) {
  OrbitCamera c;
  c.target = camera.target;
  c.fovDegrees = camera.fovDegrees;
  const Vec3 offset = camera.eye - camera.target;
  c.distance = std::max(offset.norm(), 1e-3);
  c.yaw = std::atan2(offset.x(), offset.z());
  c.pitch = std::asin(std::clamp(offset.y() / c.distance, -1.0, 1.0));
  return c;
}

Vec3 OrbitCamera::eye() const {
  return target + distance * Vec3(std::cos(pitch) * std::sin(yaw), std::sin(pitch), std::cos(pitch) * std::cos(yaw));
}

Eigen::Matrix4f OrbitCamera::view() const {
  Vec3 s, u, f;
  axes(*this, s, u, f);
  const Vec3 e = eye();
  Eigen::Matrix4d m;  // what gluLookAt builds
  m << s.x(), s.y(), s.z(), -s.dot(e), u.x(), u.y(), u.z(), -u.dot(e), -f.x(), -f.y(), -f.z(), f.dot(e), 0, 0, 0, 1;
  return m.cast<float>();
}

Eigen::Matrix4f OrbitCamera::projection(double aspect) const {
  const double n = nearZ(), fz = farZ(), t = 1 / std::tan(0.5 * fovDegrees * M_PI / 180);
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();  // what gluPerspective builds
  m(0, 0) = t / aspect;
  m(1, 1) = t;
  m(2, 2) = (fz + n) / (n - fz);
  m(2, 3) = 2 * fz * n / (n - fz);
  m(3, 2) = -1;
  return m.cast<float>();
}

void OrbitCamera::orbit(double dxPixels, double dyPixels) {
  yaw -= 0.008 * dxPixels;
  pitch = std::clamp(pitch + 0.008 * dyPixels, -1.55, 1.55);
}

void OrbitCamera::pan(double dxPixels, double dyPixels, int windowHeight) {
  Vec3 s, u, f;
  axes(*this, s, u, f);
  const double metresPerPixel = 2 * distance * std::tan(0.5 * fovDegrees * M_PI / 180) / std::max(windowHeight, 1);
  target += metresPerPixel * (-dxPixels * s + dyPixels * u);
}

void OrbitCamera::zoom(double wheelSteps) { distance = std::clamp(distance * std::pow(0.9, wheelSteps), 1e-3, 1e5); }

Vec3 OrbitCamera::rayDirection(double x, double y, int width, int height) const {
  Vec3 s, u, f;
  axes(*this, s, u, f);
  const double t = std::tan(0.5 * fovDegrees * M_PI / 180), aspect = double(width) / std::max(height, 1);
  const double ndcX = 2 * (x + 0.5) / width - 1, ndcY = 1 - 2 * (y + 0.5) / height;
  return (f + ndcX * t * aspect * s + ndcY * t * u).normalized();
}

bool OrbitCamera::project(const Vec3& p, int width, int height, double& x, double& y) const {
  Vec3 s, u, f;
  axes(*this, s, u, f);
  const Vec3 d = p - eye();
  const double depth = d.dot(f);
  if (!(depth > nearZ())) return false;
  const double t = std::tan(0.5 * fovDegrees * M_PI / 180), aspect = double(width) / std::max(height, 1);
  const double ndcX = d.dot(s) / (depth * t * aspect), ndcY = d.dot(u) / (depth * t);
  x = 0.5 * (ndcX + 1) * width - 0.5;
  y = 0.5 * (1 - ndcY) * height - 0.5;
  return true;
}

}  // namespace cleave::view
