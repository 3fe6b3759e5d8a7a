#include "gl_draw.h"

#define GL_GLEXT_PROTOTYPES
#include <GL/gl.h>
#include <GL/glext.h>

#include <algorithm>
#include <string>

namespace cleave::view {

namespace {

const char* kMeshVertex = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec3 colour;
uniform mat4 viewProjection;
out vec3 vNormal;
out vec3 vColour;
void main() {
  gl_Position = viewProjection * vec4(position, 1.0);
  vNormal = normal;
  vColour = colour;
})";

// Two-sided diffuse light plus ambient, as cleave-run's pictures (open or inverted pieces still read as surfaces).
const char* kMeshFragment = R"(#version 330 core
in vec3 vNormal;
in vec3 vColour;
uniform vec3 toLight;
out vec4 colour;
void main() {
  float d = abs(dot(normalize(vNormal), toLight));
  colour = vec4(min(vColour * (0.35 + 0.75 * d), vec3(1.0)), 1.0);
})";

const char* kLineVertex = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 colour;
uniform mat4 viewProjection;
out vec3 vColour;
void main() {
  gl_Position = viewProjection * vec4(position, 1.0);
  vColour = colour;
})";

const char* kFlatVertex = R"(#version 330 core
layout(location = 0) in vec2 pixel;
layout(location = 1) in vec3 colour;
uniform vec2 viewport;
out vec3 vColour;
void main() {
  gl_Position = vec4(2.0 * pixel.x / viewport.x - 1.0, 1.0 - 2.0 * pixel.y / viewport.y, 0.0, 1.0);
  vColour = colour;
})";

const char* kColourFragment = R"(#version 330 core
in vec3 vColour;
out vec4 colour;
void main() { colour = vec4(vColour, 1.0); })";

Result<unsigned> compile(GLenum kind, const char* source) {
  const GLuint s = glCreateShader(kind);
  glShaderSource(s, 1, &source, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[1024] = {};
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    glDeleteShader(s);
    return Error{std::string("OpenGL: shader does not compile: ") + log};
  }
  return s;
}

Result<unsigned> program(const char* vertex, const char* fragment) {
  auto v = compile(GL_VERTEX_SHADER, vertex);
  if (!v) return Error{v.error()};
  auto f = compile(GL_FRAGMENT_SHADER, fragment);
  if (!f) {
    glDeleteShader(v.value());  // the vertex shader compiled: do not leak it
    return Error{f.error()};
  }
  const GLuint p = glCreateProgram();
  glAttachShader(p, v.value());
  glAttachShader(p, f.value());
  glLinkProgram(p);
  glDeleteShader(v.value());
  glDeleteShader(f.value());
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[1024] = {};
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    glDeleteProgram(p);
    return Error{std::string("OpenGL: shaders do not link: ") + log};
  }
  return p;
}

}  // namespace

Result<std::unique_ptr<GlDraw>> GlDraw::create() {
  std::unique_ptr<GlDraw> d(new GlDraw());
  const auto mesh = program(kMeshVertex, kMeshFragment);
  if (!mesh) return Error{mesh.error()};
  const auto line = program(kLineVertex, kColourFragment);
  if (!line) return Error{line.error()};
  const auto flat = program(kFlatVertex, kColourFragment);
  if (!flat) return Error{flat.error()};
  d->mesh_ = mesh.value();
  d->line_ = line.value();
  d->flat_ = flat.value();
  glGenVertexArrays(1, &d->vao_);
  glGenBuffers(1, &d->vbo_);
  return d;
}

GlDraw::~GlDraw() {
  glDeleteBuffers(1, &vbo_);
  glDeleteVertexArrays(1, &vao_);
  glDeleteProgram(mesh_);
  glDeleteProgram(line_);
  glDeleteProgram(flat_);
}

void GlDraw::begin(int width, int height, const Eigen::Matrix4f& viewProjection, const Vec3& toLight) {
  width_ = width;
  height_ = height;
  glViewport(0, 0, width, height);
  glClearColor(0.93f, 0.95f, 0.98f, 1);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  for (const unsigned p : {mesh_, line_}) {
    glUseProgram(p);
    glUniformMatrix4fv(glGetUniformLocation(p, "viewProjection"), 1, GL_FALSE, viewProjection.data());
  }
  glUseProgram(mesh_);
  glUniform3f(glGetUniformLocation(mesh_, "toLight"), float(toLight.x()), float(toLight.y()), float(toLight.z()));
}

void GlDraw::stream(const std::vector<float>& vertices, const std::vector<int>& sizes) {
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertices.size() * sizeof(float)), vertices.data(), GL_STREAM_DRAW);
  int stride = 0;
  for (const int s : sizes) stride += s;
  int offset = 0;
  for (std::size_t a = 0; a < sizes.size(); ++a) {
    glEnableVertexAttribArray(GLuint(a));
    glVertexAttribPointer(GLuint(a), sizes[a], GL_FLOAT, GL_FALSE, GLsizei(stride * sizeof(float)),
                          reinterpret_cast<const void*>(std::size_t(offset) * sizeof(float)));
    offset += sizes[a];
  }
}

void GlDraw::triangles(const std::vector<float>& vertices) {
  if (vertices.empty()) return;
  glUseProgram(mesh_);
  stream(vertices, {3, 3, 3});
  glDrawArrays(GL_TRIANGLES, 0, GLsizei(vertices.size() / 9));
}

void GlDraw::lines(const std::vector<float>& vertices, bool onTop) {
  if (vertices.empty()) return;
  glUseProgram(line_);
  if (onTop) glDisable(GL_DEPTH_TEST);
  stream(vertices, {3, 3});
  glDrawArrays(GL_LINES, 0, GLsizei(vertices.size() / 6));
  glEnable(GL_DEPTH_TEST);
}

void GlDraw::overlay(const std::vector<float>& vertices) {
  if (vertices.empty()) return;
  glUseProgram(flat_);
  glUniform2f(glGetUniformLocation(flat_, "viewport"), float(width_), float(height_));
  glDisable(GL_DEPTH_TEST);
  stream(vertices, {2, 3});
  glDrawArrays(GL_TRIANGLES, 0, GLsizei(vertices.size() / 5));
  glEnable(GL_DEPTH_TEST);
}

run::Image GlDraw::read() const {
  run::Image im;
  im.width = width_;
  im.height = height_;
  std::vector<std::uint8_t> rgb(std::size_t(3 * width_ * height_));
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width_, height_, GL_RGB, GL_UNSIGNED_BYTE, rgb.data());
  im.rgb.resize(rgb.size());
  const std::size_t row = std::size_t(3 * width_);
  for (int y = 0; y < height_; ++y)  // OpenGL's first row is the bottom one
    std::copy_n(rgb.data() + std::size_t(height_ - 1 - y) * row, row, im.rgb.data() + std::size_t(y) * row);
  return im;
}

}  // namespace cleave::view
