#include "cleave/tet_mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <sstream>

namespace cleave {

double signedTetVolume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return (b - a).cross(c - a).dot(d - a) / 6.0;  // triple product
}

double totalRestVolume(const TetMesh& mesh) {
  double v = 0;
  for (const Tet& t : mesh.tets) v += signedTetVolume(mesh.rest[t[0]], mesh.rest[t[1]], mesh.rest[t[2]], mesh.rest[t[3]]);
  return v;
}

double meanEdgeLength(const TetMesh& mesh) {
  double s = 0;
  for (const Edge& e : mesh.edges) s += (mesh.rest[e[0]] - mesh.rest[e[1]]).norm();
  return mesh.edges.empty() ? 1.0 : s / static_cast<double>(mesh.edges.size());
}

namespace {

Error fail(const std::string& source, const std::string& what) { return Error{source + ": " + what}; }

double longestEdge(const Vec3* p) {
  double l = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) l = std::max(l, (p[i] - p[j]).norm());
  return l;
}

}  // namespace

Result<TetMesh> buildTetMesh(std::vector<Vec3> vertices, std::vector<Tet> tets, const std::string& source,
                             const MeshBuildOptions& options, MeshReport* report) {
  MeshReport rep;
  if (vertices.empty()) return fail(source, "mesh has no vertices");
  if (tets.empty()) return fail(source, "mesh has no tetrahedra");
  const int nv = static_cast<int>(vertices.size());
  for (int i = 0; i < nv; ++i) {
    if (!isFinite(vertices[i])) {
      std::ostringstream s;
      s << "vertex " << i << " has a non-finite coordinate";
      return fail(source, s.str());
    }
  }
  for (size_t t = 0; t < tets.size(); ++t) {
    Tet& tet = tets[t];
    for (int k = 0; k < 4; ++k) {
      if (tet[k] < 0 || tet[k] >= nv) {
        std::ostringstream s;
        s << "tet " << t << " references vertex " << tet[k] << ", outside 0.." << nv - 1;
        return fail(source, s.str());
      }
      for (int j = 0; j < k; ++j)
        if (tet[j] == tet[k]) {
          std::ostringstream s;
          s << "tet " << t << " uses vertex " << tet[k] << " twice";
          return fail(source, s.str());
        }
    }
  }
  // Drop unused vertices.
  std::vector<int> used(nv, 0);
  for (const Tet& tet : tets)
    for (int v : tet) used[v] = 1;
  std::vector<int> remap(nv, -1);
  int kept = 0;
  for (int i = 0; i < nv; ++i)
    if (used[i]) remap[i] = kept++;
  if (kept != nv) {
    if (!options.dropUnusedVertices) {
      const int first = static_cast<int>(std::find(used.begin(), used.end(), 0) - used.begin());
      std::ostringstream s;
      s << "vertex " << first << " is used by no tet (" << nv - kept << " unused vertices)";
      return fail(source, s.str());
    }
    rep.droppedVertices = nv - kept;
    std::vector<Vec3> compact(kept);
    for (int i = 0; i < nv; ++i)
      if (remap[i] >= 0) compact[remap[i]] = vertices[i];
    vertices.swap(compact);
    for (Tet& tet : tets)
      for (int& v : tet) v = remap[v];
  }
  // Orientation and degeneracy.
  rep.minRelativeVolume = INFINITY;
  for (size_t t = 0; t < tets.size(); ++t) {
    Tet& tet = tets[t];
    const Vec3 p[4] = {vertices[tet[0]], vertices[tet[1]], vertices[tet[2]], vertices[tet[3]]};
    const double v6 = 6.0 * signedTetVolume(p[0], p[1], p[2], p[3]);
    const double l = longestEdge(p);
    const double l3 = l * l * l;
    // Checked before dividing: coincident corners or coordinates so small that l³ underflows.
    const double rel = l3 > 1e-290 ? std::abs(v6) / l3 : 0.0;
    if (!(rel >= options.degenerateTolerance)) {
      std::ostringstream s;
      s << "tet " << t << " is degenerate (6|V|/l_max^3 = " << rel << " < tolerance "
        << options.degenerateTolerance << ")";
      return fail(source, s.str());
    }
    rep.minRelativeVolume = std::min(rep.minRelativeVolume, rel);
    if (v6 < 0) {
      std::swap(tet[2], tet[3]);
      ++rep.flippedTets;
    }
  }

  TetMesh mesh;
  mesh.rest = std::move(vertices);
  mesh.tets = std::move(tets);
  const int n = mesh.vertexCount();

  // Adjacency without sorting per-tet records (at 100k particles those transients, 12 directed edges
  // and 4 faces per tet, were the process's peak): everything is derived from the tets around each vertex.
  // Tets around each vertex, ascending: a counting sort over the tets in index order.
  mesh.vertexTetOffsets.assign(n + 1, 0);
  for (const Tet& tet : mesh.tets)
    for (int v : tet) ++mesh.vertexTetOffsets[v + 1];
  for (int v = 0; v < n; ++v) mesh.vertexTetOffsets[v + 1] += mesh.vertexTetOffsets[v];
  mesh.vertexTets.resize(mesh.tets.size() * 4);
  {
    std::vector<int> cursor(mesh.vertexTetOffsets.begin(), mesh.vertexTetOffsets.end() - 1);
    for (int t = 0; t < mesh.tetCount(); ++t)
      for (int v : mesh.tets[t]) mesh.vertexTets[cursor[v]++] = t;
  }
  // Neighbours of v: the other corners of its tets, ascending, once each; edges (v, w > v) in that order
  // are the edges sorted lexicographically.
  mesh.neighborOffsets.assign(n + 1, 0);
  {
    std::vector<int> around;
    for (int v = 0; v < n; ++v) {
      around.clear();
      for (int e = mesh.vertexTetOffsets[v]; e < mesh.vertexTetOffsets[v + 1]; ++e)
        for (int w : mesh.tets[mesh.vertexTets[e]])
          if (w != v) around.push_back(w);
      std::sort(around.begin(), around.end());
      around.erase(std::unique(around.begin(), around.end()), around.end());
      mesh.neighbors.insert(mesh.neighbors.end(), around.begin(), around.end());
      mesh.neighborOffsets[v + 1] = static_cast<int>(mesh.neighbors.size());
    }
  }
  mesh.neighbors.shrink_to_fit();
  mesh.edges.reserve(mesh.neighbors.size() / 2);
  for (int v = 0; v < n; ++v)
    for (int e = mesh.neighborOffsets[v]; e < mesh.neighborOffsets[v + 1]; ++e)
      if (mesh.neighbors[e] > v) mesh.edges.push_back({v, mesh.neighbors[e]});

  // Boundary faces: faces of positively oriented tet (a,b,c,d) with outward normals that no other tet
  // has. The tets holding a face are those around all three of its corners.
  std::array<int, 3> badKey{};
  int badCount = 0;  // a face held by more than two tets: the lowest one by sorted corners is reported
  for (const Tet& t : mesh.tets) {
    const Tri f[4] = {{t[1], t[2], t[3]}, {t[0], t[3], t[2]}, {t[0], t[1], t[3]}, {t[0], t[2], t[1]}};
    for (const Tri& tri : f) {
      const int a = tri[0], b = tri[1], c = tri[2];
      auto i = mesh.vertexTets.begin() + mesh.vertexTetOffsets[a], ie = mesh.vertexTets.begin() + mesh.vertexTetOffsets[a + 1];
      auto j = mesh.vertexTets.begin() + mesh.vertexTetOffsets[b], je = mesh.vertexTets.begin() + mesh.vertexTetOffsets[b + 1];
      int holders = 0;
      while (i != ie && j != je) {  // both ascend
        if (*i < *j) {
          ++i;
        } else if (*j < *i) {
          ++j;
        } else {
          const Tet& u = mesh.tets[*i];
          holders += u[0] == c || u[1] == c || u[2] == c || u[3] == c;
          ++i, ++j;
        }
      }
      if (holders == 1) mesh.boundaryFaces.push_back(tri);
      if (holders > 2) {
        std::array<int, 3> key = tri;
        std::sort(key.begin(), key.end());
        if (badCount == 0 || key < badKey) badKey = key, badCount = holders;
      }
    }
  }
  if (badCount > 0) {
    std::ostringstream s;
    s << "face (" << badKey[0] << ", " << badKey[1] << ", " << badKey[2] << ") is shared by " << badCount
      << " tets (overlapping or duplicated tets)";
    return fail(source, s.str());
  }
  std::sort(mesh.boundaryFaces.begin(), mesh.boundaryFaces.end());
  if (report) *report = rep;
  return mesh;
}

bool isClosedManifold(const std::vector<Tri>& faces) {
  if (faces.empty()) return false;
  // Each directed edge must appear exactly once and its reverse exactly once.
  std::vector<std::pair<int, int>> directed;
  directed.reserve(faces.size() * 3);
  for (const Tri& f : faces) {
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) return false;
    for (int k = 0; k < 3; ++k) directed.emplace_back(f[k], f[(k + 1) % 3]);
  }
  std::sort(directed.begin(), directed.end());
  for (size_t i = 1; i < directed.size(); ++i)
    if (directed[i] == directed[i - 1]) return false;
  for (const auto& e : directed)
    if (!std::binary_search(directed.begin(), directed.end(), std::make_pair(e.second, e.first))) return false;
  return true;
}

}  // namespace cleave
