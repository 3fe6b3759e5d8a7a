#include "scene_drawing.h"

#include <cmath>

#include "debug_lines.h"
#include "surface_frame.h"

namespace cleave::view {

namespace {

void vertex(std::vector<float>& out, const Vec3& p, const Vec3& n, const Vec3& c) {
  out.insert(out.end(), {float(p.x()), float(p.y()), float(p.z()), float(n.x()), float(n.y()), float(n.z()),
                         float(c.x()), float(c.y()), float(c.z())});
}

// Flat shading from the face normal: crack faces have duplicated vertices, so vertex normals on their
// rims would blend the two sides (as cleave-run's pictures).
void triangle(std::vector<float>& out, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& colour) {
  const Vec3 n = (b - a).cross(c - a);
  const double len = n.norm();
  if (!(len > 0)) return;
  for (const Vec3* p : {&a, &b, &c}) vertex(out, *p, n / len, colour);
}

void line(std::vector<float>& out, const Vec3& a, const Vec3& b, const Vec3& c) {
  for (const Vec3* p : {&a, &b}) out.insert(out.end(), {float(p->x()), float(p->y()), float(p->z()), float(c.x()), float(c.y()), float(c.z())});
}

void cross(std::vector<float>& out, const Vec3& p, double size, const Vec3& c) {
  for (int a = 0; a < 3; ++a) line(out, p - size * Vec3::Unit(a), p + size * Vec3::Unit(a), c);
}

void plane(std::vector<float>& out, const run::RigidShape& shape, double tile, const Vec3& around) {
  const Vec3 n = shape.normal, u = n.unitOrthogonal(), v = n.cross(u);
  const Vec3 origin = shape.offset * n;
  const double cu = std::floor((around - origin).dot(u) / tile), cv = std::floor((around - origin).dot(v) / tile);
  constexpr int kTiles = 40;
  for (int i = -kTiles; i < kTiles; ++i)
    for (int j = -kTiles; j < kTiles; ++j) {
      const bool dark = ((i + j) & 1) != 0;
      const Vec3 colour = dark ? Vec3(0.55, 0.57, 0.55) : Vec3(0.68, 0.70, 0.66);
      const Vec3 p = origin + (cu + i) * tile * u + (cv + j) * tile * v;
      triangle(out, p, p + tile * u, p + tile * (u + v), colour);
      triangle(out, p, p + tile * (u + v), p + tile * v, colour);
    }
}

double bodyDiagonal(const Body& b) {
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (const Vec3& x : b.positions()) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  return lo.x() <= hi.x() ? (hi - lo).norm() : 1.0;
}

}  // namespace

SceneGeometry drawScene(run::SceneWorld& world, const Layers& layers, const Vec3& around, double tile,
                        std::pair<int, int> dragged) {
  SceneGeometry g;
  for (int r = 0; r < world.rigidCount(); ++r) {
    if (!world.rigidInWorld(r)) continue;
    const run::RigidSpec& spec = world.rigidSpec(r);
    if (spec.shape.kind == run::RigidShape::Kind::Plane) {
      plane(g.triangles, spec.shape, tile, around);
      continue;
    }
    const Eigen::Isometry3d t = world.rigidTransform(r);
    const run::RenderMesh& m = world.rigidMesh(r);
    for (const Tri& tri : m.triangles)
      triangle(g.triangles, t * m.vertices[tri[0]], t * m.vertices[tri[1]], t * m.vertices[tri[2]], Vec3(0.35, 0.45, 0.62));
  }
  const run::FrameSurface s = run::collectSurface(world);
  for (std::size_t k = 0; k < s.triangles.size(); ++k) {
    const Vec3 colour = s.kind[k] == SurfaceFaceKind::Fracture ? Vec3(0.85, 0.25, 0.15) : Vec3(0.82, 0.80, 0.74);
    const Tri& tri = s.triangles[k];
    triangle(g.triangles, s.positions[tri[0]], s.positions[tri[1]], s.positions[tri[2]], colour);
  }

  std::vector<double> size(std::size_t(world.bodyCount()));
  for (int b = 0; b < world.bodyCount(); ++b) size[std::size_t(b)] = bodyDiagonal(world.body(b));
  if (layers.clusters)
    for (int b = 0; b < world.bodyCount(); ++b)
      for (const Vec3& c : world.body(b).clusterCentres()) cross(g.lines, c, 0.01 * size[std::size_t(b)], Vec3(1.0, 0.5, 0.0));
  if (layers.cracks)
    for (const run::CrackPlane& c : world.cracks()) {
      const double h = 0.04 * size[std::size_t(c.body)];
      const Vec3 u = c.normal.unitOrthogonal(), v = c.normal.cross(u);
      const Vec3 corner[4] = {c.position + h * (u + v), c.position + h * (v - u), c.position - h * (u + v),
                              c.position + h * (u - v)};
      for (int k = 0; k < 4; ++k) line(g.lines, corner[k], corner[(k + 1) % 4], Vec3(0.95, 0.75, 0.1));
      line(g.lines, c.position, c.position + h * c.normal, Vec3(0.95, 0.75, 0.1));
    }
  int mode = 0;
  if (layers.proxies) mode |= btIDebugDraw::DBG_DrawWireframe;
  if (layers.contacts) mode |= btIDebugDraw::DBG_DrawContactPoints;
  if (layers.bulletLines)
    mode |= btIDebugDraw::DBG_DrawWireframe | btIDebugDraw::DBG_DrawAabb | btIDebugDraw::DBG_DrawContactPoints |
            btIDebugDraw::DBG_DrawConstraints;
  if (mode != 0) {
    DebugLines drawer(g.lines, mode);
    world.debugDraw(drawer);
  }
  if (dragged.first >= 0) {
    const Vec3 p = world.body(dragged.first).positions()[std::size_t(dragged.second)];
    cross(g.marks, p, 0.03 * size[std::size_t(dragged.first)], Vec3(0.1, 0.6, 1.0));
  }
  return g;
}

}  // namespace cleave::view
