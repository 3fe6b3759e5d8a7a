// Gmsh ASCII .msh reader for format versions 2.2 and 4.1; keeps only 4-node tetrahedra.
#include <string>
#include <unordered_map>
#include <vector>

#include "cleave/mesh_io.h"
#include "mesh_file_checks.h"
#include "text_scanner.h"

namespace cleave {

namespace {

using detail::TextScanner;

constexpr long long kTetra4 = 4;

bool isHigherOrderTet(long long elementType) {
  return elementType == 11 || elementType == 29 || elementType == 30 || elementType == 31;
}

enum class MshVersion { v22, v41 };

struct GmshMesh {
  std::vector<Vec3> positions;
  std::unordered_map<long long, int> nodeIndexByTag;
  std::vector<Tet> tets;
  bool haveNodes = false;
  bool haveElements = false;
};

bool expectToken(TextScanner& s, std::string_view expected) {
  std::string_view token;
  if (!s.readToken(token, expected)) return false;
  if (token != expected) return s.fail("expected " + std::string(expected) + ", got " + detail::quoted(token));
  return true;
}

bool readFormat(TextScanner& s, MshVersion& version) {
  std::string_view token;
  if (!s.readToken(token, "$MeshFormat")) return false;
  if (token != "$MeshFormat") return s.fail("missing $MeshFormat (got " + detail::quoted(token) + ")");
  std::string_view versionText;
  if (!s.readToken(versionText, "format version")) return false;
  int fileType = 0;
  if (!s.readIntInRange(fileType, 0, 1, "file type")) return false;
  if (fileType == 1) return s.fail("binary .msh files are not supported (export as ASCII)");
  if (versionText == "2.2") {
    version = MshVersion::v22;
  } else if (versionText == "4.1") {
    version = MshVersion::v41;
  } else {
    return s.fail("unsupported .msh version " + detail::quoted(versionText) + " (supported: 2.2, 4.1)");
  }
  long long dataSize = 0;
  if (!s.readInt(dataSize, "data size")) return false;
  return expectToken(s, "$EndMeshFormat");
}

bool addNode(TextScanner& s, GmshMesh& mesh, long long tag, const Vec3& position) {
  if (tag <= 0) return s.fail("node tag " + std::to_string(tag) + " must be positive");
  if (!mesh.nodeIndexByTag.emplace(tag, static_cast<int>(mesh.positions.size())).second)
    return s.fail("duplicate node tag " + std::to_string(tag));
  mesh.positions.push_back(position);
  return true;
}

bool readPosition(TextScanner& s, Vec3& p) {
  return s.readCoordinate(p.x(), "x coordinate") && s.readCoordinate(p.y(), "y coordinate") &&
         s.readCoordinate(p.z(), "z coordinate");
}

bool readTetCorners(TextScanner& s, const GmshMesh& mesh, long long elementTag, Tet& tet) {
  for (int& corner : tet) {
    long long tag = 0;
    if (!s.readInt(tag, "node tag")) return false;
    const auto found = mesh.nodeIndexByTag.find(tag);
    if (found == mesh.nodeIndexByTag.end())
      return s.fail("element " + std::to_string(elementTag) + " references unknown node tag " + std::to_string(tag));
    corner = found->second;
  }
  if (detail::hasRepeatedCorner(tet)) return s.fail("element " + std::to_string(elementTag) + " uses a node twice");
  return s.expectEndOfLine("element", elementTag);
}

bool readNodes22(TextScanner& s, GmshMesh& mesh) {
  long long count = 0;
  if (!s.readCount(count, 4, "node count")) return false;
  mesh.positions.reserve(static_cast<std::size_t>(count));
  for (long long i = 0; i < count; ++i) {
    long long tag = 0;
    Vec3 p;
    if (!s.readInt(tag, "node tag") || !readPosition(s, p) || !addNode(s, mesh, tag, p)) return false;
    if (!s.expectEndOfLine("node", tag)) return false;
  }
  return expectToken(s, "$EndNodes");
}

// The rest of an element's line after its tag: a linear tet's corners, anything else skipped.
bool readOrSkipElement(TextScanner& s, GmshMesh& mesh, long long tag, long long type) {
  if (type != kTetra4) {
    s.skipRestOfLine();
    return true;
  }
  Tet tet;
  if (!readTetCorners(s, mesh, tag, tet)) return false;
  mesh.tets.push_back(tet);
  return true;
}

bool readElements22(TextScanner& s, GmshMesh& mesh) {
  long long count = 0;
  if (!s.readCount(count, 3, "element count")) return false;
  for (long long i = 0; i < count; ++i) {
    long long tag = 0;
    long long type = 0;
    int tagCount = 0;
    if (!s.readInt(tag, "element tag") || !s.readInt(type, "element type") ||
        !s.readIntInRange(tagCount, 0, 1000, "element tag count"))
      return false;
    long long ignored = 0;
    for (int k = 0; k < tagCount; ++k)
      if (!s.readInt(ignored, "element tag")) return false;
    if (isHigherOrderTet(type)) return s.fail("second-order tets are not supported (element type " + std::to_string(type) + ")");
    if (!readOrSkipElement(s, mesh, tag, type)) return false;
  }
  return expectToken(s, "$EndElements");
}

// A version 4.1 section's header: "numEntityBlocks numItems minTag maxTag"; `item` is "node" or "element",
// tokensPerItem the fewest tokens each item takes in the file (bounds the count by what is left to read).
bool readBlockSectionHeader41(TextScanner& s, const std::string& item, long long tokensPerItem, long long& blocks,
                              long long& count) {
  long long minTag = 0;
  long long maxTag = 0;
  return s.readCount(blocks, 4, item + " block count") && s.readCount(count, tokensPerItem, item + " count") &&
         s.readInt(minTag, "minimum " + item + " tag") && s.readInt(maxTag, "maximum " + item + " tag");
}

// Adds a block of inBlock items to the seen ones, refusing more than the header declared.
bool claimBlock41(TextScanner& s, const std::string& item, long long inBlock, long long count, long long& seen) {
  if (inBlock > count - seen)
    return s.fail(item + " blocks hold more than the declared " + std::to_string(count) + " " + item + "s");
  seen += inBlock;
  return true;
}

bool expectSectionEnd41(TextScanner& s, const std::string& item, long long seen, long long count, std::string_view end) {
  if (seen != count)
    return s.fail(item + " blocks hold " + std::to_string(seen) + " " + item + "s, the header declares " +
                  std::to_string(count));
  return expectToken(s, end);
}

bool readNodes41(TextScanner& s, GmshMesh& mesh) {
  long long blocks = 0;
  long long count = 0;
  if (!readBlockSectionHeader41(s, "node", 4, blocks, count)) return false;
  mesh.positions.reserve(static_cast<std::size_t>(count));
  long long seen = 0;
  std::vector<long long> tags;
  for (long long b = 0; b < blocks; ++b) {
    int entityDim = 0;
    long long entityTag = 0;
    int parametric = 0;
    long long inBlock = 0;
    if (!s.readIntInRange(entityDim, 0, 3, "entity dimension") || !s.readInt(entityTag, "entity tag") ||
        !s.readIntInRange(parametric, 0, 1, "parametric flag"))
      return false;
    const int parameters = parametric ? entityDim : 0;
    if (!s.readCount(inBlock, 4 + parameters, "nodes in block") || !claimBlock41(s, "node", inBlock, count, seen))
      return false;
    tags.resize(static_cast<std::size_t>(inBlock));
    for (long long& tag : tags)
      if (!s.readInt(tag, "node tag") || !s.expectEndOfLine("a node tag")) return false;
    for (long long tag : tags) {
      Vec3 p;
      if (!readPosition(s, p)) return false;
      double parameter = 0;
      for (int k = 0; k < parameters; ++k)
        if (!s.readReal(parameter, "parametric coordinate")) return false;
      if (!addNode(s, mesh, tag, p) || !s.expectEndOfLine("node", tag)) return false;
    }
  }
  return expectSectionEnd41(s, "node", seen, count, "$EndNodes");
}

bool readElements41(TextScanner& s, GmshMesh& mesh) {
  long long blocks = 0;
  long long count = 0;
  if (!readBlockSectionHeader41(s, "element", 2, blocks, count)) return false;
  long long seen = 0;
  for (long long b = 0; b < blocks; ++b) {
    int entityDim = 0;
    long long entityTag = 0;
    long long type = 0;
    long long inBlock = 0;
    if (!s.readIntInRange(entityDim, 0, 3, "entity dimension") || !s.readInt(entityTag, "entity tag") ||
        !s.readInt(type, "element type") || !s.readCount(inBlock, 2, "elements in block") ||
        !claimBlock41(s, "element", inBlock, count, seen))
      return false;
    if (isHigherOrderTet(type)) return s.fail("second-order tets are not supported (element type " + std::to_string(type) + ")");
    if (type == kTetra4) {
      if (!s.checkCount(inBlock, 5, "elements in block")) return false;
      mesh.tets.reserve(mesh.tets.size() + static_cast<std::size_t>(inBlock));
    }
    for (long long e = 0; e < inBlock; ++e) {
      long long tag = 0;
      if (!s.readInt(tag, "element tag") || !readOrSkipElement(s, mesh, tag, type)) return false;
    }
  }
  return expectSectionEnd41(s, "element", seen, count, "$EndElements");
}

bool skipSection(TextScanner& s, std::string_view section) {
  const std::string end = "$End" + std::string(section);
  const int startLine = s.line();
  std::string_view token;
  while (!s.atEnd()) {
    s.readToken(token, end);
    if (token == end) return true;
  }
  return s.failAt(startLine, "section $" + std::string(section) + " has no " + end);
}

bool parseSections(TextScanner& s, GmshMesh& mesh) {
  MshVersion version = MshVersion::v22;
  if (!readFormat(s, version)) return false;
  while (!s.atEnd()) {
    std::string_view token;
    s.readToken(token, "section");
    if (token.size() < 2 || token[0] != '$') return s.fail("expected a $Section, got " + detail::quoted(token));
    const std::string_view section = token.substr(1);
    if (section == "Nodes") {
      if (mesh.haveNodes) return s.fail("second $Nodes section");
      if (!(version == MshVersion::v22 ? readNodes22(s, mesh) : readNodes41(s, mesh))) return false;
      mesh.haveNodes = true;
    } else if (section == "Elements") {
      if (!mesh.haveNodes) return s.fail("$Elements before $Nodes");
      if (mesh.haveElements) return s.fail("second $Elements section");
      if (!(version == MshVersion::v22 ? readElements22(s, mesh) : readElements41(s, mesh))) return false;
      mesh.haveElements = true;
    } else if (section == "MeshFormat") {
      return s.fail("second $MeshFormat section");
    } else if (!skipSection(s, section)) {
      return false;
    }
  }
  if (!mesh.haveNodes) return s.fail("missing $Nodes section");
  if (!mesh.haveElements) return s.fail("missing $Elements section");
  if (mesh.tets.empty()) return s.fail("no 4-node tetrahedra (element type 4) in $Elements");
  return true;
}

}  // namespace

Result<TetMesh> parseGmsh(std::string_view text, const std::string& name, MeshReport* report,
                          const MeshBuildOptions& options) {
  TextScanner scanner(text, name);
  GmshMesh mesh;
  if (!parseSections(scanner, mesh)) return scanner.error();
  return detail::buildFileTetMesh(std::move(mesh.positions), std::move(mesh.tets), name, options, report);
}

Result<TetMesh> readGmsh(const std::string& path, MeshReport* report, const MeshBuildOptions& options) {
  Result<std::string> text = detail::loadTextFile(path);
  if (!text) return Error{text.error()};
  return parseGmsh(*text, path, report, options);
}

}  // namespace cleave
