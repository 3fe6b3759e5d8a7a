// TetGen .node/.ele reader and writer.
#include <filesystem>
#include <string>
#include <vector>

#include "cleave/mesh_io.h"
#include "mesh_file_checks.h"
#include "text_scanner.h"

namespace cleave {

namespace {

using detail::TextScanner;

// Attribute columns beyond this are not TetGen output; the cap keeps record sizes far from overflow.
constexpr long long kMaxAttributes = 1'000'000;

struct TetGenNodes {
  std::vector<Vec3> positions;
  long long firstIndex = 0;
};

bool readOptionalHeaderInt(TextScanner& s, int& value, long long low, long long high, std::string_view what) {
  if (s.atEndOfLine()) return true;
  return s.readIntInRange(value, low, high, what);
}

bool expectNothingMore(TextScanner& s, std::string_view lastRecord) {
  if (s.atEnd()) return true;
  std::string_view token;
  s.readToken(token, "");
  return s.fail("unexpected " + detail::quoted(token) + " after the last " + std::string(lastRecord) +
                " (the header's count is exhausted)");
}

bool parseNodes(TextScanner& s, TetGenNodes& nodes) {
  long long count = 0;
  int dimension = 0;
  int attributes = 0;
  int markers = 0;
  if (!s.readInt(count, "node count")) return false;
  if (!s.readIntInRange(dimension, 0, 1000, "dimension")) return false;
  if (dimension != 3) return s.fail("wrong dimension " + std::to_string(dimension) + " (tet meshes are 3-D)");
  if (!readOptionalHeaderInt(s, attributes, 0, kMaxAttributes, "attribute count")) return false;
  if (!readOptionalHeaderInt(s, markers, 0, 1, "boundary marker flag")) return false;
  if (!s.expectEndOfLine("the node header")) return false;
  if (!s.checkCount(count, 4 + attributes + markers, "node count")) return false;
  if (count == 0) return s.fail("the node file declares no nodes");

  nodes.positions.resize(static_cast<std::size_t>(count));
  for (long long i = 0; i < count; ++i) {
    long long index = 0;
    if (!s.readInt(index, "node index")) return false;
    if (i == 0) {
      if (index != 0 && index != 1) return s.fail("first node index " + std::to_string(index) + " must be 0 or 1");
      nodes.firstIndex = index;
    } else if (index != nodes.firstIndex + i) {
      return s.fail("node index " + std::to_string(index) + " out of sequence, expected " +
                    std::to_string(nodes.firstIndex + i));
    }
    Vec3& p = nodes.positions[static_cast<std::size_t>(i)];
    if (!s.readCoordinate(p.x(), "x coordinate") || !s.readCoordinate(p.y(), "y coordinate") ||
        !s.readCoordinate(p.z(), "z coordinate"))
      return false;
    double attribute = 0;
    for (int a = 0; a < attributes; ++a)
      if (!s.readReal(attribute, "node attribute")) return false;
    long long marker = 0;
    if (markers && !s.readInt(marker, "boundary marker")) return false;
    if (!s.expectEndOfLine("node", index)) return false;
  }
  return expectNothingMore(s, "node");
}

bool parseTets(TextScanner& s, const TetGenNodes& nodes, std::vector<Tet>& tets) {
  long long count = 0;
  int cornersPerTet = 0;
  int attributes = 0;
  if (!s.readInt(count, "tet count")) return false;
  if (!s.readIntInRange(cornersPerTet, 0, 1000, "nodes per tet")) return false;
  if (cornersPerTet == 10) return s.fail("second-order tets are not supported (10 nodes per tet)");
  if (cornersPerTet != 4) return s.fail("nodes per tet must be 4, got " + std::to_string(cornersPerTet));
  if (!readOptionalHeaderInt(s, attributes, 0, kMaxAttributes, "attribute count")) return false;
  if (!s.expectEndOfLine("the tet header")) return false;
  if (!s.checkCount(count, 5 + attributes, "tet count")) return false;
  if (count == 0) return s.fail("the ele file declares no tets");

  const long long first = nodes.firstIndex;
  const long long last = first + static_cast<long long>(nodes.positions.size()) - 1;
  tets.resize(static_cast<std::size_t>(count));
  for (long long t = 0; t < count; ++t) {
    long long index = 0;
    if (!s.readInt(index, "tet index")) return false;
    Tet& tet = tets[static_cast<std::size_t>(t)];
    for (int& corner : tet) {
      if (!s.readIntInRange(corner, first, last, "node index")) return false;
      corner -= static_cast<int>(first);
    }
    if (detail::hasRepeatedCorner(tet)) return s.fail("tet " + std::to_string(index) + " uses a node twice");
    double attribute = 0;
    for (int a = 0; a < attributes; ++a)
      if (!s.readReal(attribute, "tet attribute")) return false;
    if (!s.expectEndOfLine("tet", index)) return false;
  }
  return expectNothingMore(s, "tet");
}

// The two files' names: "M.NODE" → M.NODE and M.ELE; "M.node" or "M" → M.node and M.ele.
struct TetGenFiles {
  std::string node, ele;
};

TetGenFiles tetGenFiles(const std::string& path) {
  const std::string ext = meshFileExtension(path);
  if (ext != ".node" && ext != ".ele") return {path + ".node", path + ".ele"};
  const std::string base = path.substr(0, path.size() - ext.size());
  const std::string given = path.substr(base.size());
  const bool upper = given == ".NODE" || given == ".ELE";
  TetGenFiles f{base + (upper ? ".NODE" : ".node"), base + (upper ? ".ELE" : ".ele")};
  (ext == ".node" ? f.node : f.ele) = path;  // the file named is read as named
  std::error_code ec;
  std::string& other = ext == ".node" ? f.ele : f.node;
  const std::string lower = base + (ext == ".node" ? ".ele" : ".node");
  if (!std::filesystem::exists(other, ec) && std::filesystem::exists(lower, ec)) other = lower;
  return f;
}

// Messages name the two files as given (nodeName, eleName), so an upper-case M.NODE is named M.NODE.
Result<TetMesh> parseTetGenFiles(std::string_view nodeText, std::string_view eleText, const std::string& nodeName,
                                 const std::string& eleName, MeshReport* report, const MeshBuildOptions& options) {
  TextScanner nodeScanner(nodeText, nodeName, '#');
  TetGenNodes nodes;
  if (!parseNodes(nodeScanner, nodes)) return nodeScanner.error();
  TextScanner eleScanner(eleText, eleName, '#');
  std::vector<Tet> tets;
  if (!parseTets(eleScanner, nodes, tets)) return eleScanner.error();
  return detail::buildFileTetMesh(std::move(nodes.positions), std::move(tets), eleName, options, report);
}

}  // namespace

Result<TetMesh> parseTetGen(std::string_view nodeText, std::string_view eleText, const std::string& name,
                            MeshReport* report, const MeshBuildOptions& options) {
  return parseTetGenFiles(nodeText, eleText, name + ".node", name + ".ele", report, options);
}

Result<TetMesh> readTetGen(const std::string& path, MeshReport* report, const MeshBuildOptions& options) {
  const TetGenFiles files = tetGenFiles(path);
  Result<std::string> nodeText = detail::loadTextFile(files.node);
  if (!nodeText) return Error{nodeText.error()};
  Result<std::string> eleText = detail::loadTextFile(files.ele);
  if (!eleText) return Error{eleText.error()};
  return parseTetGenFiles(*nodeText, *eleText, files.node, files.ele, report, options);
}

Result<void> writeTetGen(const TetMesh& mesh, const std::string& basePath) {
  std::string node = std::to_string(mesh.vertexCount()) + " 3 0 0\n";
  for (int i = 0; i < mesh.vertexCount(); ++i) {
    node += std::to_string(i);
    for (int k = 0; k < 3; ++k) {
      node += ' ';
      detail::appendReal(node, mesh.rest[static_cast<std::size_t>(i)][k]);
    }
    node += '\n';
  }
  std::string ele = std::to_string(mesh.tetCount()) + " 4 0\n";
  for (int t = 0; t < mesh.tetCount(); ++t) {
    ele += std::to_string(t);
    for (int v : mesh.tets[static_cast<std::size_t>(t)]) ele += ' ' + std::to_string(v);
    ele += '\n';
  }
  Result<void> wroteNodes = detail::saveTextFile(basePath + ".node", node);
  if (!wroteNodes) return wroteNodes;
  return detail::saveTextFile(basePath + ".ele", ele);
}

}  // namespace cleave
