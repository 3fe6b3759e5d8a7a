// Test helper: the crack of a pulled body and its best-fit plane (the roughness of the paper's Fig. 7).
#pragma once

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdint>
#include <vector>

#include "body/body_internals.h"
#include "cleave/body.h"

namespace cleave {

// Rest positions of the crack: the fracture-face vertices of `particle`'s fragment whose node also lies
// on another fragment.
inline std::vector<Vec3> crackRestPoints(const Body& body, int particle) {
  const BodySurface& surface = body.surface();
  const FractureGeometry& g = BodyInternals::state(body).fracture.geometry;
  int own = -1;
  for (size_t v = 0; v < surface.positions.size() && own < 0; ++v)
    if (g.vertexNode[v] == particle) own = surface.vertexFragment[v];
  std::vector<int> fragmentsOfNode(g.nodeRest.size(), 0);
  for (size_t v = 0; v < surface.positions.size(); ++v)
    if (surface.vertexFragment[v] >= 0) fragmentsOfNode[g.vertexNode[v]] |= surface.vertexFragment[v] == own ? 1 : 2;
  std::vector<std::uint8_t> crackVertex(surface.positions.size(), 0);
  for (size_t t = 0; t < surface.triangles.size(); ++t)
    if (surface.faceKind[t] == SurfaceFaceKind::Fracture && surface.triangleFragment[t] == own)
      for (int v : surface.triangles[t]) crackVertex[v] = fragmentsOfNode[g.vertexNode[v]] == 3;
  std::vector<Vec3> points;
  for (size_t v = 0; v < crackVertex.size(); ++v)
    if (crackVertex[v]) points.push_back(g.nodeRest[g.vertexNode[v]]);
  return points;
}

struct FittedPlane {
  bool fitted = false;  // false for fewer than 3 points
  Vec3 centre = Vec3::Zero();
  Vec3 normal = Vec3::UnitY();
  double rms = 0;  // m: RMS distance of the points from the plane
};

// The least-squares plane: through the centroid, normal to the direction of least spread.
inline FittedPlane fitCrackPlane(const std::vector<Vec3>& points) {
  FittedPlane plane;
  if (points.size() < 3) return plane;
  plane.fitted = true;
  for (const Vec3& p : points) plane.centre += p / static_cast<double>(points.size());
  Mat3 cov = Mat3::Zero();
  for (const Vec3& p : points) cov += (p - plane.centre) * (p - plane.centre).transpose();
  plane.normal = Eigen::SelfAdjointEigenSolver<Mat3>(cov).eigenvectors().col(0);
  double sq = 0;
  for (const Vec3& p : points) sq += std::pow((p - plane.centre).dot(plane.normal), 2);
  plane.rms = std::sqrt(sq / static_cast<double>(points.size()));
  return plane;
}

}  // namespace cleave
