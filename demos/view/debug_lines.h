// DebugLines: a btIDebugDraw that collects Bullet's debug lines (and contact points as short normals)
// into a GlDraw line array, so the viewer shows what Bullet's own debug drawing shows.
#pragma once

#include <vector>

#include <LinearMath/btIDebugDraw.h>

namespace cleave::view {

class DebugLines : public btIDebugDraw {
 public:
  explicit DebugLines(std::vector<float>& out, int mode) : out_(out), mode_(mode) {}
  void drawLine(const btVector3& from, const btVector3& to, const btVector3& colour) override;
  void drawContactPoint(const btVector3& point, const btVector3& normal, btScalar distance, int lifeTime,
                        const btVector3& colour) override;
  void reportErrorWarning(const char*) override {}
  void draw3dText(const btVector3&, const char*) override {}
  void setDebugMode(int mode) override { mode_ = mode; }
  int getDebugMode() const override { return mode_; }

 private:
  std::vector<float>& out_;
  int mode_;
};

}  // namespace cleave::view
