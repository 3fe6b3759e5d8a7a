// BCC lattice mesher (lattice layout after Labelle & Shewchuk 2007, "Isosurface stuffing"; the selection,
// repair and guarded snapping here are simpler than their stencils but never invert a tet).
#include "lattice_mesher.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

namespace cleave {

namespace {

constexpr int kPad = 2;                 // lattice cells beyond the shape's bounds on every side
constexpr long long kMaxLatticeVertices = 40'000'000;  // refuse absurd resolutions instead of exhausting memory
constexpr int kMaxRepairRounds = 200;

// Outward faces of a positive tet, face f opposite vertex f (same convention as buildTetMesh).
Tri tetFace(const Tet& t, int f) {
  switch (f) {
    case 0: return {t[1], t[2], t[3]};
    case 1: return {t[0], t[3], t[2]};
    case 2: return {t[0], t[1], t[3]};
    default: return {t[0], t[2], t[1]};
  }
}

double relativeVolume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const double l2 = std::max({(a - b).squaredNorm(), (a - c).squaredNorm(), (a - d).squaredNorm(),
                              (b - c).squaredNorm(), (b - d).squaredNorm(), (c - d).squaredNorm()});
  if (!(l2 > 0)) return 0;
  return 6.0 * signedTetVolume(a, b, c, d) / (l2 * std::sqrt(l2));
}

struct Lattice {
  std::vector<Vec3> positions;
  std::vector<Tet> tets;
  std::vector<int> neighbor;  // 4 per tet: tet across face f, or -1 at the lattice border
  std::vector<int> starOffsets, star;  // tets around each lattice vertex (CSR)
};

Result<Lattice> buildLattice(const Eigen::AlignedBox3d& bounds, double h, const std::string& source) {
  const Vec3 size = bounds.sizes();
  // Counted in double first: at a tiny cell size the cell counts overflow 64-bit products.
  double cells[3];
  for (int a = 0; a < 3; ++a) cells[a] = std::ceil(size[a] / h) + 2 * kPad;
  const double needed = (cells[0] + 1) * (cells[1] + 1) * (cells[2] + 1) + cells[0] * cells[1] * cells[2];
  if (!(needed <= double(kMaxLatticeVertices))) {
    std::ostringstream s;
    s << source << ": cell size " << h << " needs " << needed << " lattice vertices, more than "
      << kMaxLatticeVertices;
    return Error{s.str()};
  }
  long long n[3];
  for (int a = 0; a < 3; ++a) n[a] = static_cast<long long>(cells[a]);
  const long long corners = (n[0] + 1) * (n[1] + 1) * (n[2] + 1);
  const long long centres = n[0] * n[1] * n[2];
  const int nx = static_cast<int>(n[0]), ny = static_cast<int>(n[1]), nz = static_cast<int>(n[2]);
  // Centred on the shape, each position as centre + h·(offset from the middle): the offsets are exact, so a
  // shape symmetric about its centre's axis planes gets a lattice mirror-symmetric to the bit.
  const Vec3 middle = bounds.center(), half = 0.5 * Vec3(nx, ny, nz);
  Lattice L;
  L.positions.resize(static_cast<size_t>(corners + centres));
  auto corner = [&](int i, int j, int k) { return i + (nx + 1) * (j + (ny + 1) * k); };
  const int firstCentre = static_cast<int>(corners);
  auto centre = [&](int i, int j, int k) { return firstCentre + i + nx * (j + ny * k); };
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) L.positions[corner(i, j, k)] = middle + h * (Vec3(i, j, k) - half);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        L.positions[centre(i, j, k)] = middle + h * (Vec3(i + 0.5, j + 0.5, k + 0.5) - half);
  // Each pair of face-adjacent cube centres and the four corners of their shared square give four tets.
  const int dims[3] = {nx, ny, nz};
  L.tets.reserve(static_cast<size_t>(centres) * 12);
  for (int axis = 0; axis < 3; ++axis) {
    const int b = (axis + 1) % 3, c = (axis + 2) % 3;
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          int idx[3] = {i, j, k};
          if (idx[axis] + 1 >= dims[axis]) continue;
          const int c0 = centre(i, j, k);
          int nidx[3] = {i, j, k};
          nidx[axis] += 1;
          const int c1 = centre(nidx[0], nidx[1], nidx[2]);
          int q[4];
          const int offs[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
          for (int m = 0; m < 4; ++m) {
            int g[3] = {i, j, k};
            g[axis] += 1;
            g[b] += offs[m][0];
            g[c] += offs[m][1];
            q[m] = corner(g[0], g[1], g[2]);
          }
          for (int m = 0; m < 4; ++m) {
            Tet t{c0, c1, q[m], q[(m + 1) % 4]};
            if (signedTetVolume(L.positions[t[0]], L.positions[t[1]], L.positions[t[2]], L.positions[t[3]]) < 0)
              std::swap(t[2], t[3]);
            L.tets.push_back(t);
          }
        }
  }
  // Face adjacency by sorting face keys.
  const size_t nt = L.tets.size();
  struct FaceKey {
    std::array<int, 3> key;
    int slot;  // 4·tet + face
  };
  std::vector<FaceKey> faces(nt * 4);
  for (size_t t = 0; t < nt; ++t)
    for (int f = 0; f < 4; ++f) {
      Tri tri = tetFace(L.tets[t], f);
      std::sort(tri.begin(), tri.end());
      faces[t * 4 + f] = {tri, static_cast<int>(t * 4 + f)};
    }
  std::sort(faces.begin(), faces.end(),
            [](const FaceKey& x, const FaceKey& y) { return x.key < y.key || (x.key == y.key && x.slot < y.slot); });
  L.neighbor.assign(nt * 4, -1);
  for (size_t i = 0; i + 1 < faces.size(); ++i)
    if (faces[i].key == faces[i + 1].key) {
      L.neighbor[faces[i].slot] = faces[i + 1].slot / 4;
      L.neighbor[faces[i + 1].slot] = faces[i].slot / 4;
      ++i;
    }
  // Vertex stars.
  const size_t nv = L.positions.size();
  L.starOffsets.assign(nv + 1, 0);
  for (const Tet& t : L.tets)
    for (int v : t) ++L.starOffsets[v + 1];
  for (size_t v = 0; v < nv; ++v) L.starOffsets[v + 1] += L.starOffsets[v];
  L.star.resize(nt * 4);
  std::vector<int> fill(L.starOffsets.begin(), L.starOffsets.end() - 1);
  for (size_t t = 0; t < nt; ++t)
    for (int v : L.tets[t]) L.star[fill[v]++] = static_cast<int>(t);
  return L;
}

// Marks tets reachable from seeds through faces, staying within tets where allowed[t] is set.
std::vector<char> flood(const Lattice& L, const std::vector<char>& allowed, const std::vector<int>& seeds) {
  std::vector<char> reached(L.tets.size(), 0);
  std::vector<int> stack;
  for (int s : seeds)
    if (allowed[s] && !reached[s]) {
      reached[s] = 1;
      stack.push_back(s);
    }
  while (!stack.empty()) {
    const int t = stack.back();
    stack.pop_back();
    for (int f = 0; f < 4; ++f) {
      const int u = L.neighbor[t * 4 + f];
      if (u >= 0 && allowed[u] && !reached[u]) {
        reached[u] = 1;
        stack.push_back(u);
      }
    }
  }
  return reached;
}

// Keeps only the largest face-connected piece of the selection; returns the number of tets removed.
int keepLargestPiece(const Lattice& L, std::vector<char>& selected) {
  const int nt = static_cast<int>(L.tets.size());
  std::vector<int> piece(nt, -1);
  int bestPiece = -1, bestSize = 0, pieces = 0;
  std::vector<int> stack;
  for (int s = 0; s < nt; ++s) {
    if (!selected[s] || piece[s] >= 0) continue;
    int count = 0;
    piece[s] = pieces;
    stack.push_back(s);
    while (!stack.empty()) {
      const int t = stack.back();
      stack.pop_back();
      ++count;
      for (int f = 0; f < 4; ++f) {
        const int u = L.neighbor[t * 4 + f];
        if (u >= 0 && selected[u] && piece[u] < 0) {
          piece[u] = pieces;
          stack.push_back(u);
        }
      }
    }
    if (count > bestSize) {
      bestSize = count;
      bestPiece = pieces;
    }
    ++pieces;
  }
  int removed = 0;
  for (int t = 0; t < nt; ++t)
    if (selected[t] && piece[t] != bestPiece) {
      selected[t] = 0;
      ++removed;
    }
  return removed;
}

// Selects the unselected tets no path of unselected tets connects to the lattice border (internal voids).
int fillVoids(const Lattice& L, std::vector<char>& selected) {
  const int nt = static_cast<int>(L.tets.size());
  std::vector<char> free(nt);
  std::vector<int> seeds;
  for (int t = 0; t < nt; ++t) {
    free[t] = !selected[t];
    if (free[t])
      for (int f = 0; f < 4; ++f)
        if (L.neighbor[t * 4 + f] < 0) {
          seeds.push_back(t);
          break;
        }
  }
  const std::vector<char> outside = flood(L, free, seeds);
  int added = 0;
  for (int t = 0; t < nt; ++t)
    if (free[t] && !outside[t]) {
      selected[t] = 1;
      ++added;
    }
  return added;
}

// Boundary vertices whose boundary-face link is not one simple cycle (non-manifold edges or vertices).
std::vector<int> nonManifoldVertices(const Lattice& L, const std::vector<char>& selected) {
  // Link edge (y→z) of vertex x for each outward boundary face (x, y, z).
  struct LinkEdge {
    int vertex, from, to;
  };
  std::vector<LinkEdge> link;
  const int nt = static_cast<int>(L.tets.size());
  for (int t = 0; t < nt; ++t) {
    if (!selected[t]) continue;
    for (int f = 0; f < 4; ++f) {
      const int u = L.neighbor[t * 4 + f];
      if (u >= 0 && selected[u]) continue;
      const Tri tri = tetFace(L.tets[t], f);
      for (int k = 0; k < 3; ++k) link.push_back({tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]});
    }
  }
  std::sort(link.begin(), link.end(), [](const LinkEdge& a, const LinkEdge& b) {
    return a.vertex < b.vertex || (a.vertex == b.vertex && a.from < b.from);
  });
  std::vector<int> bad;
  for (size_t i = 0; i < link.size();) {
    size_t j = i;
    while (j < link.size() && link[j].vertex == link[i].vertex) ++j;
    const size_t n = j - i;
    bool ok = true;
    for (size_t a = i + 1; a < j && ok; ++a) ok = link[a].from != link[a - 1].from;  // each start once
    if (ok) {
      // Walk the cycle from the first edge; it must return after visiting all n edges.
      size_t steps = 0;
      int at = link[i].to;
      const int start = link[i].from;
      while (ok && steps < n) {
        ++steps;
        if (at == start) break;
        const auto it = std::lower_bound(link.begin() + static_cast<long>(i), link.begin() + static_cast<long>(j), at,
                                         [](const LinkEdge& e, int v) { return e.from < v; });
        if (it == link.begin() + static_cast<long>(j) || it->from != at) ok = false;
        else at = it->to;
      }
      ok = ok && at == start && steps == n;
    }
    if (!ok) bad.push_back(link[i].vertex);
    i = j;
  }
  return bad;
}

void dihedralAngles(const Vec3* p, double* minAngle) {
  // Outward normals of the faces opposite each vertex; the dihedral at the edge shared by faces k and l is
  // π − angle(n_k, n_l).
  const Tet local{0, 1, 2, 3};
  Vec3 n[4];
  for (int f = 0; f < 4; ++f) {
    const Tri tri = tetFace(local, f);
    const Vec3 c = (p[tri[1]] - p[tri[0]]).cross(p[tri[2]] - p[tri[0]]);
    const double len = c.norm();
    n[f] = len > 0 ? Vec3(c / len) : Vec3::Zero();
  }
  for (int k = 0; k < 4; ++k)
    for (int l = k + 1; l < 4; ++l) {
      const double angle = M_PI - std::acos(std::clamp(n[k].dot(n[l]), -1.0, 1.0));
      *minAngle = std::min(*minAngle, angle);
    }
}

}  // namespace

double minDihedralDegrees(const std::vector<Vec3>& vertices, const std::vector<Tet>& tets) {
  double m = M_PI;
  for (const Tet& t : tets) {
    const Vec3 p[4] = {vertices[t[0]], vertices[t[1]], vertices[t[2]], vertices[t[3]]};
    dihedralAngles(p, &m);
  }
  return m * 180.0 / M_PI;
}

Result<LatticeSelection> selectLatticeTets(const ShapeQuery& shape, double cellSize, const std::string& source) {
  if (!std::isfinite(cellSize) || !(cellSize > 0)) return Error{source + ": cell size must be positive and finite"};
  if (shape.bounds.isEmpty()) return Error{source + ": shape has empty bounds"};
  Result<Lattice> built = buildLattice(shape.bounds, cellSize, source);
  if (!built) return Error{built.error()};
  const Lattice& L = *built;
  const int nv = static_cast<int>(L.positions.size());
  const int nt = static_cast<int>(L.tets.size());
  std::vector<ClosestPoint> closest(nv);
  for (int v = 0; v < nv; ++v) closest[v] = shape.closest(L.positions[v]);

  LatticeSelection out;
  std::vector<char> selected(nt, 0);
  for (int t = 0; t < nt; ++t) {
    const Tet& tet = L.tets[t];
    // Mean corner distance approximates the distance at the centroid: keep the tet when it is inside.
    const double mean = closest[tet[0]].distance + closest[tet[1]].distance + closest[tet[2]].distance +
                        closest[tet[3]].distance;
    selected[t] = mean < 0;
    out.selectedTets += selected[t];
  }
  if (out.selectedTets == 0) {
    std::ostringstream s;
    s << source << ": no lattice tet lies inside the shape at cell size " << cellSize << " (shape too thin)";
    return Error{s.str()};
  }
  out.droppedTets = keepLargestPiece(L, selected);
  bool clean = false;
  for (int round = 0; round < kMaxRepairRounds && !clean; ++round) {
    out.repairTets += fillVoids(L, selected);
    const std::vector<int> bad = nonManifoldVertices(L, selected);
    clean = bad.empty();
    for (int v : bad)
      for (int i = L.starOffsets[v]; i < L.starOffsets[v + 1]; ++i)
        if (!selected[L.star[i]]) {
          selected[L.star[i]] = 1;
          ++out.repairTets;
        }
  }
  if (!clean) return Error{source + ": could not make the lattice boundary manifold"};
  // Compact.
  std::vector<int> remap(nv, -1);
  for (int t = 0; t < nt; ++t) {
    if (!selected[t]) continue;
    Tet tet = L.tets[t];
    for (int& v : tet) {
      if (remap[v] < 0) {
        remap[v] = static_cast<int>(out.vertices.size());
        out.vertices.push_back(L.positions[v]);
        out.closest.push_back(closest[v]);
      }
      v = remap[v];
    }
    out.tets.push_back(tet);
  }
  return out;
}

Result<TetMesh> snapAndBuild(const ShapeQuery& shape, LatticeSelection selection, double minSnapQuality,
                             const std::string& source, LatticeMeshReport* report) {
  std::vector<Vec3>& x = selection.vertices;
  const std::vector<Tet>& tets = selection.tets;
  const int nv = static_cast<int>(x.size());
  const int nt = static_cast<int>(tets.size());
  // Boundary vertices: those on a face used by one tet.
  std::vector<std::array<int, 3>> keys;
  keys.reserve(static_cast<size_t>(nt) * 4);
  for (const Tet& t : tets)
    for (int f = 0; f < 4; ++f) {
      Tri tri = tetFace(t, f);
      std::sort(tri.begin(), tri.end());
      keys.push_back(tri);
    }
  std::sort(keys.begin(), keys.end());
  std::vector<char> onBoundary(nv, 0);
  for (size_t i = 0; i < keys.size();) {
    size_t j = i;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    if (j - i == 1)
      for (int v : keys[i]) onBoundary[v] = 1;
    i = j;
  }
  // Tets around each vertex, for the local validity check of a move.
  std::vector<int> offsets(nv + 1, 0), around(static_cast<size_t>(nt) * 4);
  for (const Tet& t : tets)
    for (int v : t) ++offsets[v + 1];
  for (int v = 0; v < nv; ++v) offsets[v + 1] += offsets[v];
  {
    std::vector<int> fill(offsets.begin(), offsets.end() - 1);
    for (int t = 0; t < nt; ++t)
      for (int v : tets[t]) around[fill[v]++] = t;
  }
  auto quality = [&](const Tet& t) { return relativeVolume(x[t[0]], x[t[1]], x[t[2]], x[t[3]]); };
  auto localMinQuality = [&](int v) {
    double q = INFINITY;
    for (int i = offsets[v]; i < offsets[v + 1]; ++i) q = std::min(q, quality(tets[around[i]]));
    return q;
  };
  // Jacobi moves, so the result does not depend on vertex order (a symmetric shape stays symmetric):
  // every vertex in `movers` goes at once to position(v, level[v]); while some fail `keeps(v)` with all the
  // others moved, those step one level down (the last level is where they started). Returns the movers
  // that moved, with their final levels in `level`.
  std::vector<Vec3> start;
  auto moveTogether = [&](std::vector<int>& movers, std::vector<int>& level, int stay, auto&& position,
                          auto&& keeps) {
    for (int v : movers) start[v] = x[v];
    for (;;) {
      for (int v : movers) x[v] = level[v] < stay ? position(v, level[v]) : start[v];
      std::vector<int> failing;
      for (int v : movers)
        if (level[v] < stay && !keeps(v)) failing.push_back(v);
      if (failing.empty()) break;
      for (int v : failing) ++level[v];
    }
    movers.erase(std::remove_if(movers.begin(), movers.end(), [&](int v) { return level[v] >= stay; }),
                 movers.end());
  };
  std::vector<Vec3> target(nv);
  std::vector<char> done(nv, 1);
  start.resize(nv);
  int boundaryCount = 0;
  for (int v = 0; v < nv; ++v)
    if (onBoundary[v]) {
      target[v] = selection.closest[v].point;
      done[v] = 0;
      ++boundaryCount;
    }
  // Snap sweeps: each not yet snapped boundary vertex moves the largest fraction of the way to its
  // surface point that keeps every incident tet's 6V/l³ >= minSnapQuality; a vertex blocked in one sweep may
  // be freed once its neighbours have moved.
  const double fractions[] = {1.0, 0.5, 0.25};
  auto snapStep = [&](int v, const Vec3& from, int l) {
    return l == 0 ? target[v] : Vec3(from + fractions[l] * (target[v] - from));
  };
  std::vector<int> level(nv, 0);
  auto keepsSnapQuality = [&](int v) {
    for (int i = offsets[v]; i < offsets[v + 1]; ++i)
      if (!(quality(tets[around[i]]) >= minSnapQuality)) return false;
    return true;
  };
  auto snapSweeps = [&] {
    for (int sweep = 0; sweep < 4; ++sweep) {
      // First each vertex on its own (the neighbours where they are), then all of them together.
      std::vector<int> movers;
      for (int v = 0; v < nv; ++v) {
        if (done[v]) continue;
        const Vec3 at = x[v];
        level[v] = 0;
        for (; level[v] < 3; ++level[v]) {
          x[v] = snapStep(v, at, level[v]);
          if (keepsSnapQuality(v)) break;
        }
        x[v] = at;
        if (level[v] < 3) movers.push_back(v);
      }
      moveTogether(movers, level, 3, [&](int v, int l) { return snapStep(v, start[v], l); }, keepsSnapQuality);
      for (int v : movers) done[v] = level[v] == 0;
      if (movers.empty()) break;
    }
  };
  // Smart Laplacian smoothing: move a vertex to its neighbours' mean (snapped boundary vertices: projected back
  // onto the surface) only when that raises the worst incident tet; it frees blocked snaps and lifts quality.
  std::vector<Vec3> smoothed(nv);
  std::vector<double> before(nv);
  auto smoothSweep = [&] {
    std::vector<int> movers;
    for (int v = 0; v < nv; ++v) {
      if (onBoundary[v] && !done[v]) continue;
      Vec3 mean = Vec3::Zero();
      int count = 0;
      for (int i = offsets[v]; i < offsets[v + 1]; ++i)
        for (int u : tets[around[i]])
          if (u != v && (!onBoundary[v] || onBoundary[u])) {
            mean += x[u];
            ++count;
          }
      if (count == 0) continue;
      mean /= count;
      smoothed[v] = onBoundary[v] ? shape.closest(mean).point : mean;
      movers.push_back(v);
    }
    for (int v : movers) before[v] = localMinQuality(v);
    // First each move on its own (the neighbours where they are), then all the accepted ones together.
    std::vector<int> accepted;
    for (int v : movers) {
      const Vec3 at = x[v];
      x[v] = smoothed[v];
      if (localMinQuality(v) > before[v]) accepted.push_back(v);
      x[v] = at;
    }
    for (int v : accepted) level[v] = 0;
    moveTogether(accepted, level, 1, [&](int v, int) { return smoothed[v]; },
                 [&](int v) { return localMinQuality(v) > before[v]; });
  };
  for (int round = 0; round < 4; ++round) {
    snapSweeps();
    smoothSweep();
    smoothSweep();
  }
  snapSweeps();
  double gap = 0, gapSum = 0;
  int snapped = 0;
  for (int v = 0; v < nv; ++v)
    if (onBoundary[v]) {
      if (done[v]) {
        ++snapped;
        continue;
      }
      const double g = std::abs(shape.closest(x[v]).distance);
      gap = std::max(gap, g);
      gapSum += g;
    }
  const double minDihedral = minDihedralDegrees(x, tets);
  MeshReport built;
  Result<TetMesh> mesh = buildTetMesh(std::move(selection.vertices), selection.tets, source, {}, &built);
  if (!mesh) return mesh;
  if (report) {
    report->selectedTets = selection.selectedTets;
    report->repairTets = selection.repairTets;
    report->droppedTets = selection.droppedTets;
    report->boundaryVertices = boundaryCount;
    report->snappedVertices = snapped;
    report->maxSurfaceGap = gap;
    report->meanSurfaceGap = boundaryCount > 0 ? gapSum / boundaryCount : 0.0;
    report->minRelativeVolume = built.minRelativeVolume;
    report->minDihedralDegrees = minDihedral;
  }
  return mesh;
}

Result<TetMesh> meshShape(const ShapeQuery& shape, double cellSize, double minSnapQuality, const std::string& source,
                          LatticeMeshReport* report) {
  Result<LatticeSelection> sel = selectLatticeTets(shape, cellSize, source);
  if (!sel) return Error{sel.error()};
  if (report) {
    report->cellSize = cellSize;
    report->evaluations = 1;
  }
  return snapAndBuild(shape, std::move(*sel), minSnapQuality, source, report);
}

Result<TetMesh> meshShapeToCount(const ShapeQuery& shape, double volume, int target, double countTolerance,
                                 double minSnapQuality, const std::string& source, LatticeMeshReport* report) {
  if (target < 8) return Error{source + ": target vertex count must be at least 8"};
  if (!(volume > 0)) return Error{source + ": shape encloses no volume"};
  // BCC has 2 vertices per cube: start where 2·V/h³ = target, then bisect on log h (count falls as h grows).
  const double h0 = std::cbrt(2.0 * volume / target);
  int evaluations = 0;
  auto count = [&](double h, Result<LatticeSelection>& sel) {
    sel = selectLatticeTets(shape, h, source);
    ++evaluations;
    return sel ? static_cast<int>(sel->vertices.size()) : -1;
  };
  Result<LatticeSelection> best = Error{""};
  double bestH = h0, bestErr = INFINITY;
  auto consider = [&](double h, Result<LatticeSelection>& sel, int n) {
    const double err = std::abs(n - target) / static_cast<double>(target);
    if (n > 0 && err < bestErr) {
      bestErr = err;
      bestH = h;
      best = std::move(sel);
    }
  };
  double lo = h0, hi = h0;  // count(lo) >= target >= count(hi)
  Result<LatticeSelection> sel = Error{""};
  int n = count(h0, sel);
  if (n < 0) return Error{sel.error()};
  consider(h0, sel, n);
  if (n >= target) {
    for (int i = 0; i < 20 && n >= target && bestErr > countTolerance; ++i) {
      lo = hi;
      hi *= 1.25;
      n = count(hi, sel);
      if (n < 0) break;
      consider(hi, sel, n);
    }
  } else {
    for (int i = 0; i < 20 && n < target && bestErr > countTolerance; ++i) {
      hi = lo;
      lo /= 1.25;
      n = count(lo, sel);
      if (n < 0) return Error{sel.error()};
      consider(lo, sel, n);
    }
  }
  for (int i = 0; i < 16 && bestErr > countTolerance; ++i) {
    const double mid = std::sqrt(lo * hi);
    n = count(mid, sel);
    if (n < 0) break;
    const bool tooMany = n >= target;
    consider(mid, sel, n);
    (tooMany ? lo : hi) = mid;
  }
  if (!best) return Error{source + ": no lattice resolution produced a mesh"};
  if (report) {
    report->cellSize = bestH;
    report->evaluations = evaluations;
  }
  return snapAndBuild(shape, std::move(*best), minSnapQuality, source, report);
}

}  // namespace cleave
