#include "scenes.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <utility>

#include <Eigen/Eigenvalues>

#include "cleave/surface_mesh.h"
#include "cleave/tetrahedralize.h"

namespace cleave::bench {

namespace {
// Scenes are built once per process: meshing the bunny takes seconds and must not be timed twice.
const TetMesh& orDie(const Result<TetMesh>& mesh, const char* what) {
  if (!mesh) {
    std::fprintf(stderr, "bench: cannot build %s: %s\n", what, mesh.error().c_str());
    std::exit(1);
  }
  return mesh.value();
}
}  // namespace

const TetMesh& paperDumbbell() {
  static const Result<TetMesh> mesh = makePaperDumbbell();
  return orDie(mesh, "the paper dumbbell");
}

const TetMesh& cantileverBox() {
  static const Result<TetMesh> mesh = makeBox(Vec3(0.4, 0.08, 0.08), Eigen::Vector3i(10, 2, 2));
  return orDie(mesh, "the cantilever");
}

void clampCantilever(Body& body) {
  const auto& rest = body.asset().mesh.rest;
  for (int i = 0; i < body.particleCount(); ++i)
    if (rest[i].x() < -0.2 + 1e-9) body.pin(i);
}

double cantileverTipY(const Body& body) {
  const auto& rest = body.asset().mesh.rest;
  double sum = 0;
  int n = 0;
  for (int i = 0; i < body.particleCount(); ++i)
    if (rest[i].x() > 0.2 - 1e-9) {
      sum += body.positions()[i].y();
      ++n;
    }
  return n ? sum / n : 0;
}

std::shared_ptr<const BodyAsset> cookedAsset(const TetMesh& mesh, int rings) {
  static std::map<std::pair<const TetMesh*, int>, std::shared_ptr<const BodyAsset>> cache;
  auto& a = cache[{&mesh, rings}];
  if (!a) a = cookBody(mesh, CookSettings{.density = 1000, .rings = rings}).value();
  return a;
}

double cantileverSteadySag(BodySettings settings, int rings, double dt, TaskSystem& tasks) {
  settings.linearDamping = 5;  // settles faster; the static fixed point (v = 0) does not depend on it
  Body body = Body::create(cookedAsset(cantileverBox(), rings), settings).value();
  clampCantilever(body);
  const double restY = cantileverTipY(body);
  const int steps = static_cast<int>(std::lround(1.5 / dt)), tail = static_cast<int>(std::lround(0.25 / dt));
  double sum = 0;
  for (int k = 0; k < steps; ++k) {
    body.step(dt, tasks);
    if (k >= steps - tail) sum += restY - cantileverTipY(body);
  }
  return sum / tail;
}

const TetMesh& dropBar() {
  static const Result<TetMesh> mesh = makeBox(Vec3(0.6, 0.1, 0.1), Eigen::Vector3i(12, 2, 2));
  return orDie(mesh, "the drop bar");
}

Eigen::Isometry3d dropStart() {
  // Tilted about two axes so it lands on one end's corner, then slaps down and flexes.
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(0.4, Vec3::UnitZ()) * Eigen::AngleAxisd(0.3, Vec3::UnitX())).toRotationMatrix();
  t.translation() = Vec3(0, 0.35, 0);
  return t;
}

void addFloorForces(Body& body) {
  const auto x = body.positions();
  const auto v = body.velocities();
  for (int i = 0; i < body.particleCount(); ++i)
    if (x[i].y() < 0) body.addForce(i, Vec3(0, std::max(0.0, -kFloorStiffness * x[i].y() - kFloorDamping * v[i].y()), 0));
}

double volumeRatio(const Body& body) {
  const TetMesh& mesh = body.asset().mesh;
  const auto x = body.positions();
  double v = 0;
  for (const Tet& t : mesh.tets) v += signedTetVolume(x[t[0]], x[t[1]], x[t[2]], x[t[3]]);
  return v / totalRestVolume(mesh);
}

double crackRoughness(const BodySurface& s, int* vertices) {
  // Fracture-surface vertices: corners of fracture faces, each once, grouped by fragment.
  std::vector<char> isCrack(s.positions.size(), 0);
  for (size_t f = 0; f < s.triangles.size(); ++f)
    if (static_cast<int>(s.faceKind[f]) & static_cast<int>(SurfaceFaceKind::Fracture))
      for (int v : s.triangles[f]) isCrack[v] = 1;
  double sumSq = 0;
  int used = 0;
  for (int frag = 0; frag < std::max(1, s.fragmentCount); ++frag) {
    std::vector<Vec3> pts;
    for (size_t v = 0; v < s.positions.size(); ++v)
      if (isCrack[v] && (s.vertexFragment.empty() || s.vertexFragment[v] == frag)) pts.push_back(s.positions[v]);
    if (pts.size() < 3) continue;
    Vec3 c = Vec3::Zero();
    for (const Vec3& p : pts) c += p;
    c /= static_cast<double>(pts.size());
    Mat3 cov = Mat3::Zero();
    for (const Vec3& p : pts) cov += (p - c) * (p - c).transpose();
    // The best-fit plane's normal is the covariance's smallest eigenvector; its eigenvalue is the
    // sum of squared distances from that plane.
    Eigen::SelfAdjointEigenSolver<Mat3> eig(cov);
    sumSq += std::max(0.0, eig.eigenvalues()(0));
    used += static_cast<int>(pts.size());
  }
  if (vertices) *vertices = used;
  return used >= 3 ? std::sqrt(sumSq / used) : 0;
}

const TetMesh& fallingSphere() {
  static const Result<TetMesh> mesh = makeSphere(0.15, 0.03);
  return orDie(mesh, "the falling sphere");
}

const TetMesh& bunny() {
  static const Result<TetMesh> mesh = []() -> Result<TetMesh> {
    auto surface = readObj(CLEAVE_BENCH_ASSETS "/bunny.obj");
    if (!surface) return Error{surface.error()};
    for (Vec3& v : surface->vertices) v *= 0.03;  // 9.65 units tall → 0.29 m
    TetrahedralizeOptions options;
    options.targetVertexCount = 4910;  // the paper's bunny size
    return tetrahedralizeSurface(*surface, options);
  }();
  return orDie(mesh, "the bunny");
}

double restDiagonal(const TetMesh& mesh) {
  Vec3 lo = mesh.rest[0], hi = mesh.rest[0];
  for (const Vec3& p : mesh.rest) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return (hi - lo).norm();
}

}  // namespace cleave::bench
