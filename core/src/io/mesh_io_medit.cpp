// Medit ASCII .mesh reader: Vertices and Tetrahedra are kept, the other known sections are skipped.
#include <algorithm>
#include <cctype>
#include <string>
#include <vector>

#include "cleave/mesh_io.h"
#include "mesh_file_checks.h"
#include "text_scanner.h"

namespace cleave {

namespace {

using detail::TextScanner;

std::string lowercase(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

// Numbers per record of the sections that are skipped; 0 when the keyword is not one of them.
int skippedRecordSize(const std::string& keyword) {
  struct Section {
    const char* name;
    int size;
  };
  static constexpr Section kSections[] = {
      {"edges", 3},           {"triangles", 4},         {"quadrilaterals", 5},       {"hexahedra", 9},
      {"prisms", 7},          {"pyramids", 6},          {"corners", 1},              {"ridges", 1},
      {"requiredvertices", 1}, {"requirededges", 1},    {"requiredtriangles", 1},    {"requiredquadrilaterals", 1},
      {"requiredtetrahedra", 1}, {"normals", 3},        {"normalatvertices", 2},     {"tangents", 3},
      {"tangentatvertices", 2}, {"tangentatedges", 3},  {"normalattrianglevertices", 3}, {"edgesp2", 4},
      {"trianglesp2", 7},
  };
  for (const Section& section : kSections)
    if (keyword == section.name) return section.size;
  return 0;
}

bool readVertices(TextScanner& s, std::vector<Vec3>& vertices) {
  long long count = 0;
  if (!s.readCount(count, 4, "vertex count")) return false;
  vertices.resize(static_cast<std::size_t>(count));
  long long reference = 0;
  for (Vec3& p : vertices)
    if (!s.readCoordinate(p.x(), "x coordinate") || !s.readCoordinate(p.y(), "y coordinate") ||
        !s.readCoordinate(p.z(), "z coordinate") || !s.readInt(reference, "vertex reference"))
      return false;
  return true;
}

bool readTetrahedra(TextScanner& s, long long vertexCount, std::vector<Tet>& tets) {
  long long count = 0;
  if (!s.readCount(count, 5, "tetrahedron count")) return false;
  tets.resize(static_cast<std::size_t>(count));
  long long reference = 0;
  for (std::size_t t = 0; t < tets.size(); ++t) {
    Tet& tet = tets[t];
    for (int& corner : tet) {
      if (!s.readIntInRange(corner, 1, vertexCount, "vertex index")) return false;
      --corner;
    }
    if (detail::hasRepeatedCorner(tet)) return s.fail("tetrahedron " + std::to_string(t + 1) + " uses a vertex twice");
    if (!s.readInt(reference, "tetrahedron reference")) return false;
  }
  return true;
}

bool skipSection(TextScanner& s, int recordSize, const std::string& keyword) {
  long long count = 0;
  if (!s.readCount(count, recordSize, keyword + " count")) return false;
  std::string_view token;
  for (long long i = 0; i < count * recordSize; ++i)
    if (!s.readToken(token, keyword + " entry")) return false;
  return true;
}

bool parseSections(TextScanner& s, std::vector<Vec3>& vertices, std::vector<Tet>& tets) {
  std::string_view token;
  if (!s.readToken(token, "MeshVersionFormatted")) return false;
  if (lowercase(token) != "meshversionformatted")
    return s.fail("expected MeshVersionFormatted, got " + detail::quoted(token));
  int version = 0;
  if (!s.readIntInRange(version, 1, 4, "mesh version")) return false;
  bool haveDimension = false;
  bool haveVertices = false;
  bool haveTets = false;
  for (;;) {
    if (s.atEnd()) return s.fail("missing End keyword");
    s.readToken(token, "keyword");
    const std::string keyword = lowercase(token);
    if (keyword == "end") break;
    if (keyword == "dimension") {
      int dimension = 0;
      if (!s.readIntInRange(dimension, 0, 1000, "dimension")) return false;
      if (dimension != 3) return s.fail("wrong dimension " + std::to_string(dimension) + " (tet meshes are 3-D)");
      haveDimension = true;
    } else if (keyword == "vertices") {
      if (!haveDimension) return s.fail("Vertices before Dimension");
      if (haveVertices) return s.fail("second Vertices section");
      if (!readVertices(s, vertices)) return false;
      haveVertices = true;
    } else if (keyword == "tetrahedra") {
      if (!haveVertices) return s.fail("Tetrahedra before Vertices");
      if (haveTets) return s.fail("second Tetrahedra section");
      if (!readTetrahedra(s, static_cast<long long>(vertices.size()), tets)) return false;
      haveTets = true;
    } else if (keyword == "tetrahedrap2") {
      return s.fail("second-order tets are not supported (TetrahedraP2)");
    } else if (const int recordSize = skippedRecordSize(keyword); recordSize > 0) {
      if (!skipSection(s, recordSize, std::string(token))) return false;
    } else {
      return s.fail("unknown keyword " + detail::quoted(token));
    }
  }
  if (!haveVertices) return s.fail("no Vertices section before End");
  if (!haveTets) return s.fail("no Tetrahedra section before End");
  return true;
}

}  // namespace

Result<TetMesh> parseMedit(std::string_view text, const std::string& name, MeshReport* report,
                           const MeshBuildOptions& options) {
  TextScanner scanner(text, name, '#');
  std::vector<Vec3> vertices;
  std::vector<Tet> tets;
  if (!parseSections(scanner, vertices, tets)) return scanner.error();
  return detail::buildFileTetMesh(std::move(vertices), std::move(tets), name, options, report);
}

Result<TetMesh> readMedit(const std::string& path, MeshReport* report, const MeshBuildOptions& options) {
  Result<std::string> text = detail::loadTextFile(path);
  if (!text) return Error{text.error()};
  return parseMedit(*text, path, report, options);
}

}  // namespace cleave
