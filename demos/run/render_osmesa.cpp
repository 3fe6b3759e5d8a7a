#include "render_osmesa.h"

#include <algorithm>
#include <cmath>

#include <GL/osmesa.h>
#include <GL/gl.h>

namespace cleave::run {

struct Renderer::Context {
  OSMesaContext gl = nullptr;
  std::vector<std::uint8_t> rgba;  // OSMesa draws straight into this buffer (bottom row first)
};

namespace {

// Column-major view matrix of a camera at `eye` looking at `target` (what gluLookAt builds).
void lookAt(const Camera& c, GLdouble m[16]) {
  const Vec3 f = (c.target - c.eye).normalized();
  const Vec3 s = f.cross(c.up).normalized();
  const Vec3 u = s.cross(f);
  const GLdouble v[16] = {s.x(), u.x(), -f.x(), 0, s.y(), u.y(), -f.y(), 0, s.z(), u.z(), -f.z(), 0,
                          -s.dot(c.eye), -u.dot(c.eye), f.dot(c.eye), 1};
  std::copy(v, v + 16, m);
}

void triangle(const Vec3& a, const Vec3& b, const Vec3& c) {
  // Flat shading from the face normal: crack faces have duplicated vertices, so vertex normals on
  // their rims would blend the two sides.
  const Vec3 n = (b - a).cross(c - a);
  const double len = n.norm();
  if (!(len > 0)) return;
  glNormal3d(n.x() / len, n.y() / len, n.z() / len);
  glVertex3d(a.x(), a.y(), a.z());
  glVertex3d(b.x(), b.y(), b.z());
  glVertex3d(c.x(), c.y(), c.z());
}

void drawPlane(const RigidShape& shape, double tile, const Vec3& around) {
  const Vec3 n = shape.normal, u = n.unitOrthogonal(), v = n.cross(u);
  const Vec3 origin = shape.offset * n;
  const double cu = std::floor((around - origin).dot(u) / tile), cv = std::floor((around - origin).dot(v) / tile);
  constexpr int kTiles = 40;
  glBegin(GL_TRIANGLES);
  for (int i = -kTiles; i < kTiles; ++i)
    for (int j = -kTiles; j < kTiles; ++j) {
      const bool dark = ((i + j) & 1) != 0;
      glColor3f(dark ? 0.55f : 0.68f, dark ? 0.57f : 0.70f, dark ? 0.55f : 0.66f);
      const Vec3 p = origin + (cu + i) * tile * u + (cv + j) * tile * v;
      const Vec3 a = p, b = p + tile * u, c = p + tile * (u + v), d = p + tile * v;
      triangle(a, b, c);  // u × v = n: counter-clockwise seen from the +n side
      triangle(a, c, d);
    }
  glEnd();
}

}  // namespace

Result<std::unique_ptr<Renderer>> Renderer::create(int width, int height) {
  std::unique_ptr<Renderer> r(new Renderer());
  r->ctx_ = std::make_unique<Context>();
  r->width_ = width;
  r->height_ = height;
  r->ctx_->gl = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  if (!r->ctx_->gl) return Error{"OSMesa: cannot create an off-screen OpenGL context"};
  r->ctx_->rgba.assign(std::size_t(4 * width * height), 0);
  if (!OSMesaMakeCurrent(r->ctx_->gl, r->ctx_->rgba.data(), GL_UNSIGNED_BYTE, width, height))
    return Error{"OSMesa: cannot bind the off-screen buffer"};
  return r;
}

Renderer::~Renderer() {
  if (ctx_ && ctx_->gl) OSMesaDestroyContext(ctx_->gl);
}

Image Renderer::render(const SceneWorld& world, const FrameSurface& s, const Camera& camera) {
  OSMesaMakeCurrent(ctx_->gl, ctx_->rgba.data(), GL_UNSIGNED_BYTE, width_, height_);
  glViewport(0, 0, width_, height_);
  glClearColor(0.93f, 0.95f, 0.98f, 1);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_LIGHTING);
  glEnable(GL_LIGHT0);
  glEnable(GL_NORMALIZE);
  glEnable(GL_COLOR_MATERIAL);
  glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
  glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);  // open or inverted pieces still read as surfaces
  glShadeModel(GL_FLAT);
  const GLfloat ambient[4] = {0.35f, 0.35f, 0.35f, 1}, diffuse[4] = {0.75f, 0.75f, 0.75f, 1};
  glLightfv(GL_LIGHT0, GL_AMBIENT, ambient);
  glLightfv(GL_LIGHT0, GL_DIFFUSE, diffuse);

  const double distance = (camera.eye - camera.target).norm();
  const double nearZ = std::max(1e-4, 0.01 * distance), farZ = 200 * distance + 100;
  const double top = nearZ * std::tan(0.5 * camera.fovDegrees * M_PI / 180);
  const double aspect = double(width_) / double(height_);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glFrustum(-top * aspect, top * aspect, -top, top, nearZ, farZ);
  glMatrixMode(GL_MODELVIEW);
  GLdouble view[16];
  lookAt(camera, view);
  glLoadMatrixd(view);
  // Light from above, behind the camera's right shoulder (directional, given in world space).
  const Vec3 toLight = (0.4 * (camera.eye - camera.target).normalized() + Vec3(0.3, 1, 0.2)).normalized();
  const GLfloat lightDir[4] = {float(toLight.x()), float(toLight.y()), float(toLight.z()), 0};
  glLightfv(GL_LIGHT0, GL_POSITION, lightDir);

  const double tile = std::pow(10.0, std::round(std::log10(std::max(distance, 1e-3) / 8)));
  for (int r = 0; r < world.rigidCount(); ++r) {
    if (!world.rigidInWorld(r)) continue;  // a body an event adds later
    const RigidSpec& spec = world.rigidSpec(r);
    if (spec.shape.kind == RigidShape::Kind::Plane) {
      drawPlane(spec.shape, tile, camera.target);
      continue;
    }
    const Eigen::Isometry3d t = world.rigidTransform(r);
    const RenderMesh& m = world.rigidMesh(r);
    glColor3f(0.35f, 0.45f, 0.62f);
    glBegin(GL_TRIANGLES);
    for (const Tri& tri : m.triangles) triangle(t * m.vertices[tri[0]], t * m.vertices[tri[1]], t * m.vertices[tri[2]]);
    glEnd();
  }
  glBegin(GL_TRIANGLES);
  for (std::size_t k = 0; k < s.triangles.size(); ++k) {
    if (s.kind[k] == SurfaceFaceKind::Fracture) {
      glColor3f(0.85f, 0.25f, 0.15f);
    } else {
      glColor3f(0.82f, 0.80f, 0.74f);
    }
    const Tri& tri = s.triangles[k];
    triangle(s.positions[tri[0]], s.positions[tri[1]], s.positions[tri[2]]);
  }
  glEnd();
  glFinish();

  Image im;
  im.width = width_;
  im.height = height_;
  im.rgb.resize(std::size_t(3 * width_ * height_));
  for (int y = 0; y < height_; ++y)  // GL's first row is the bottom one
    for (int x = 0; x < width_; ++x)
      for (int c = 0; c < 3; ++c)
        im.rgb[std::size_t(3 * (y * width_ + x) + c)] = ctx_->rgba[std::size_t(4 * ((height_ - 1 - y) * width_ + x) + c)];
  return im;
}

}  // namespace cleave::run
