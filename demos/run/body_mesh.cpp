#include "body_mesh.h"

#include <algorithm>
#include <cstdio>

#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "cleave/mesh_io.h"
#include "cleave/surface_mesh.h"
#include "cleave/tetrahedralize.h"

namespace cleave::run {

namespace {

// A scaled file must still fit in a body (cleave/body.h), or the body would freeze at its first step.
Result<void> checkScaledExtent(const std::vector<Vec3>& points, const MeshSource& m) {
  double reach = 0;
  for (const Vec3& p : points) reach = std::max(reach, p.cwiseAbs().maxCoeff());
  if (reach * m.scale <= kMaxCoordinate) return {};
  char b[160];
  std::snprintf(b, sizeof b, ": coordinates reach %.3g m once scaled by %g, more than the %.0e m a body may hold", reach * m.scale,
                m.scale, kMaxCoordinate);
  return Error{m.file + b};
}

}  // namespace

Result<TetMesh> buildBodyMesh(const MeshSource& m) {
  switch (m.kind) {
    case MeshSource::Kind::PaperDumbbell: return makePaperDumbbell();
    case MeshSource::Kind::Dumbbell:
      return makeDumbbell(DumbbellShape{m.ballRadius, m.barRadius, m.barLength}, m.cellSize);
    case MeshSource::Kind::Sphere: return makeSphere(m.radius, m.cellSize);
    case MeshSource::Kind::Box: return makeBox(m.size, m.cellSize);
    case MeshSource::Kind::Capsule: return makeCapsule(m.radius, m.length, m.cellSize);
    case MeshSource::Kind::File: break;
  }
  if (meshFileExtension(m.file) == ".obj") {
    auto surface = readObj(m.file);
    if (!surface) return Error{surface.error()};
    if (auto fits = checkScaledExtent(surface->vertices, m); !fits) return Error{fits.error()};
    for (Vec3& v : surface->vertices) v *= m.scale;  // before meshing, so cellSize is in scene units (m)
    TetrahedralizeOptions options;
    options.targetVertexCount = m.targetVertices;
    options.cellSize = m.cellSize;
    auto mesh = tetrahedralizeSurface(*surface, options);
    if (!mesh) return Error{m.file + ": " + mesh.error()};
    return mesh;
  }
  auto mesh = readTetMeshFile(m.file);
  if (!mesh || m.scale == 1) return mesh;
  if (auto fits = checkScaledExtent(mesh->rest, m); !fits) return Error{fits.error()};
  std::vector<Vec3> rest = mesh->rest;
  for (Vec3& v : rest) v *= m.scale;
  return buildTetMesh(std::move(rest), mesh->tets, m.file);
}

}  // namespace cleave::run
