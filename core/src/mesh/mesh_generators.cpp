// Mesh generators: Kuhn-split box grid, and exact-SDF primitives (sphere, capsule, dumbbell) for the lattice mesher.
#include "cleave/mesh_generators.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "lattice_mesher.h"

namespace cleave {

namespace {

constexpr double kSnapQuality = TetrahedralizeOptions{}.minSnapQuality;
constexpr long long kMaxBoxVertices = 40'000'000;

// std::isfinite first: an ordered comparison with NaN raises FE_INVALID.
bool positiveFinite(double x) { return std::isfinite(x) && x > 0; }
bool finite3(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

// Unit direction of v, or a fixed axis when v is zero (the closest point is then any surface point).
Vec3 directionOr(const Vec3& v, const Vec3& fallback) {
  const double n = v.norm();
  return n > 0 ? Vec3(v / n) : fallback;
}

// Sphere around centre c: distance |p − c| − r, closest point c + r·(p − c)/|p − c|.
ClosestPoint sphereClosest(const Vec3& p, const Vec3& c, double r) {
  const Vec3 d = p - c;
  return {c + r * directionOr(d, Vec3::UnitX()), d.norm() - r};
}

// Capped cylinder along Y, radius a, |y| <= halfHeight, centred at the origin.
ClosestPoint cylinderClosest(const Vec3& p, double a, double halfHeight) {
  const Vec3 radial(p.x(), 0, p.z());
  const double rho = radial.norm();
  const Vec3 dir = directionOr(radial, Vec3::UnitX());
  const double dr = rho - a, dy = std::abs(p.y()) - halfHeight;
  const double ySign = p.y() < 0 ? -1.0 : 1.0;
  if (dr > 0 || dy > 0) {  // outside: clamp into the solid
    const Vec3 q = std::min(rho, a) * dir + Vec3(0, std::clamp(p.y(), -halfHeight, halfHeight), 0);
    return {q, (p - q).norm()};
  }
  if (dr > dy) return {a * dir + Vec3(0, p.y(), 0), dr};  // side is nearer
  return {Vec3(radial + Vec3(0, ySign * halfHeight, 0)), dy};
}

// Box grid of (n+1)³ corners, 6 Kuhn tets per cube.
Result<TetMesh> boxMesh(const Vec3& size, const Eigen::Vector3i& n) {
  const std::string source = "generator box";
  if (!positiveFinite(size.x()) || !positiveFinite(size.y()) || !positiveFinite(size.z()))
    return Error{source + ": size must be positive and finite"};
  if (n.minCoeff() < 1) return Error{source + ": every axis needs at least one cell"};
  const long long corners = (n.x() + 1LL) * (n.y() + 1LL) * (n.z() + 1LL);
  if (corners > kMaxBoxVertices) return Error{source + ": too many cells"};
  const Vec3 lo = -0.5 * size;
  std::vector<Vec3> vertices;
  vertices.reserve(static_cast<size_t>(corners));
  auto coord = [&](int axis, int i) {
    // Hit ±size/2 exactly at the ends so the volume is exact to rounding.
    return i == n[axis] ? 0.5 * size[axis] : lo[axis] + size[axis] * (static_cast<double>(i) / n[axis]);
  };
  auto id = [&](int i, int j, int k) { return i + (n.x() + 1) * (j + (n.y() + 1) * k); };
  for (int k = 0; k <= n.z(); ++k)
    for (int j = 0; j <= n.y(); ++j)
      for (int i = 0; i <= n.x(); ++i) vertices.emplace_back(coord(0, i), coord(1, j), coord(2, k));
  // Kuhn split: one tet per axis order (a, b, c), along the path 000 → e_a → e_a+e_b → 111, mirrored along
  // each axis in which the cube's index is odd, so the grid is mirror-symmetric about every vertex plane.
  // With one diagonal for all cubes its masses and 1-ring clusters lean along it and a slab standing on
  // its edge topples (docs/coupling.md, "A standing wall").
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  std::vector<Tet> tets;
  tets.reserve(static_cast<size_t>(n.x()) * n.y() * n.z() * 6);
  for (int k = 0; k < n.z(); ++k)
    for (int j = 0; j < n.y(); ++j)
      for (int i = 0; i < n.x(); ++i)
        for (const auto& perm : perms) {
          const int cube[3] = {i, j, k};
          int g[3] = {0, 0, 0};  // the path's corner in the cube, 0 or 1 per axis
          auto corner = [&] {
            int q[3];
            for (int a = 0; a < 3; ++a) q[a] = cube[a] + (cube[a] % 2 == 1 ? 1 - g[a] : g[a]);
            return id(q[0], q[1], q[2]);
          };
          Tet t;
          t[0] = corner();
          g[perm[0]] = 1;
          t[1] = corner();
          g[perm[1]] = 1;
          t[2] = corner();
          g[perm[2]] = 1;
          t[3] = corner();
          if (signedTetVolume(vertices[t[0]], vertices[t[1]], vertices[t[2]], vertices[t[3]]) < 0)
            std::swap(t[2], t[3]);
          tets.push_back(t);
        }
  return buildTetMesh(std::move(vertices), std::move(tets), source);
}

}  // namespace

Result<TetMesh> makeBox(const Vec3& size, const Eigen::Vector3i& cells) { return boxMesh(size, cells); }

Result<TetMesh> makeBox(const Vec3& size, double cellSize) {
  if (!positiveFinite(cellSize)) return Error{"generator box: cell size must be positive and finite"};
  if (!finite3(size)) return Error{"generator box: size must be positive and finite"};
  Eigen::Vector3i cells;
  for (int a = 0; a < 3; ++a) {
    const double c = std::round(size[a] / cellSize);
    if (!(c < 1e6)) return Error{"generator box: too many cells"};
    cells[a] = std::max(1, static_cast<int>(c));
  }
  return boxMesh(size, cells);
}

Result<TetMesh> makeSphere(double radius, double cellSize, LatticeMeshReport* report) {
  if (!positiveFinite(radius)) return Error{"generator sphere: radius must be positive and finite"};
  ShapeQuery shape;
  shape.closest = [radius](const Vec3& p) { return sphereClosest(p, Vec3::Zero(), radius); };
  shape.bounds = Eigen::AlignedBox3d(Vec3::Constant(-radius), Vec3::Constant(radius));
  return meshShape(shape, cellSize, kSnapQuality, "generator sphere", report);
}

Result<TetMesh> makeCapsule(double radius, double cylinderLength, double cellSize, LatticeMeshReport* report) {
  if (!positiveFinite(radius)) return Error{"generator capsule: radius must be positive and finite"};
  if (!std::isfinite(cylinderLength) || cylinderLength < 0)
    return Error{"generator capsule: cylinder length must be finite and >= 0"};
  const double half = 0.5 * cylinderLength;
  ShapeQuery shape;
  shape.closest = [radius, half](const Vec3& p) {
    return sphereClosest(p, Vec3(0, std::clamp(p.y(), -half, half), 0), radius);  // nearest point on the axis segment
  };
  shape.bounds = Eigen::AlignedBox3d(Vec3(-radius, -half - radius, -radius), Vec3(radius, half + radius, radius));
  return meshShape(shape, cellSize, kSnapQuality, "generator capsule", report);
}

double dumbbellVolume(const DumbbellShape& s) {
  const double R = s.ballRadius, a = s.barRadius;
  const double rise = std::sqrt(std::max(0.0, R * R - a * a));
  // Bar inside one ball, from its centre outward: πa²·rise + ∫_rise^R π(R² − y²) dy.
  const double overlap =
      M_PI * a * a * rise + M_PI * ((R * R * R - R * R * R / 3.0) - (R * R * rise - rise * rise * rise / 3.0));
  return 2.0 * (4.0 / 3.0) * M_PI * R * R * R + M_PI * a * a * (s.barLength + 2.0 * R) - 2.0 * overlap;
}

Result<TetMesh> makeDumbbell(const DumbbellShape& s, double cellSize, LatticeMeshReport* report) {
  const std::string source = "generator dumbbell";
  if (!positiveFinite(s.ballRadius) || !positiveFinite(s.barRadius))
    return Error{source + ": ball and bar radii must be positive and finite"};
  if (!(s.barRadius < s.ballRadius)) return Error{source + ": bar radius must be smaller than the ball radius"};
  if (!std::isfinite(s.barLength) || s.barLength < 0) return Error{source + ": bar length must be finite and >= 0"};
  const double R = s.ballRadius, a = s.barRadius;
  const double yc = 0.5 * s.barLength + R;                  // ball centres at ±yc
  const double creaseY = yc - std::sqrt(R * R - a * a);     // where the bar's side enters a ball
  ShapeQuery shape;
  shape.closest = [R, a, yc, creaseY](const Vec3& p) {
    const ClosestPoint parts[3] = {sphereClosest(p, Vec3(0, yc, 0), R), sphereClosest(p, Vec3(0, -yc, 0), R),
                                   cylinderClosest(p, a, yc)};
    auto inside = [&](const Vec3& q, int except) {  // strictly inside a part other than `except`
      const double tol = 1e-12 * R;
      if (except != 0 && (q - Vec3(0, yc, 0)).norm() < R - tol) return true;
      if (except != 1 && (q - Vec3(0, -yc, 0)).norm() < R - tol) return true;
      if (except != 2 && Vec3(q.x(), 0, q.z()).norm() < a - tol && std::abs(q.y()) < yc - tol) return true;
      return false;
    };
    int nearest = 0;
    for (int i = 1; i < 3; ++i)
      if (parts[i].distance < parts[nearest].distance) nearest = i;
    if (parts[nearest].distance >= 0) return parts[nearest];  // outside the union: nearest part's point is exposed
    // Inside: nearest exposed point among the parts' closest points and the two crease circles.
    ClosestPoint best{p, -INFINITY};
    auto offer = [&](const Vec3& q) {
      const double d = -(p - q).norm();
      if (d > best.distance) best = {q, d};
    };
    for (int i = 0; i < 3; ++i)
      if (!inside(parts[i].point, i)) offer(parts[i].point);
    const Vec3 dir = directionOr(Vec3(p.x(), 0, p.z()), Vec3::UnitX());
    offer(a * dir + Vec3(0, creaseY, 0));
    offer(a * dir - Vec3(0, creaseY, 0));
    return best;
  };
  shape.bounds = Eigen::AlignedBox3d(Vec3(-R, -yc - R, -R), Vec3(R, yc + R, R));
  return meshShape(shape, cellSize, kSnapQuality, source, report);
}

Result<TetMesh> makePaperDumbbell(LatticeMeshReport* report) {
  return makeDumbbell(DumbbellShape{}, kPaperDumbbellCellSize, report);
}

}  // namespace cleave
