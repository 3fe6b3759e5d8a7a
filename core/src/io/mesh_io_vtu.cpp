// VTK XML UnstructuredGrid (.vtu) writer and a reader for the ASCII tetra files it writes.
#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "cleave/mesh_io.h"
#include "mesh_file_checks.h"
#include "text_scanner.h"

namespace cleave {

namespace {

using detail::TextScanner;

constexpr int kVtkTetra = 10;

std::string xmlEscaped(std::string_view s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

void appendRealArray(std::string& out, const std::vector<double>& values, int perLine) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    detail::appendReal(out, values[i]);
    out += (static_cast<int>(i % static_cast<std::size_t>(perLine)) == perLine - 1) ? '\n' : ' ';
  }
}

// A tag's text from '<' to '>' and the offset where its content begins.
struct XmlTag {
  std::string_view text;
  std::size_t contentBegin = 0;
};

std::optional<XmlTag> findTag(std::string_view xml, std::string_view name, std::size_t from) {
  std::string open(1, '<');
  open.append(name);
  for (std::size_t at = xml.find(open, from); at != std::string_view::npos; at = xml.find(open, at + 1)) {
    const std::size_t after = at + open.size();
    if (after < xml.size() && xml[after] != ' ' && xml[after] != '>' && xml[after] != '/' && xml[after] != '\n')
      continue;  // a longer tag name sharing the prefix
    const std::size_t close = xml.find('>', after);
    if (close == std::string_view::npos) return std::nullopt;
    return XmlTag{xml.substr(at, close + 1 - at), close + 1};
  }
  return std::nullopt;
}

std::optional<std::string_view> attribute(std::string_view tag, std::string_view key) {
  std::string pattern(1, ' ');
  pattern.append(key).append("=\"");
  const std::size_t at = tag.find(pattern);
  if (at == std::string_view::npos) return std::nullopt;
  const std::size_t begin = at + pattern.size();
  const std::size_t end = tag.find('"', begin);
  if (end == std::string_view::npos) return std::nullopt;
  return tag.substr(begin, end - begin);
}

class VtuReader {
 public:
  VtuReader(std::string_view xml, std::string name) : xml_(xml), name_(std::move(name)) {}

  bool read(std::vector<Vec3>& positions, std::vector<Tet>& tets) {
    const std::optional<XmlTag> piece = findTag(xml_, "Piece", 0);
    if (!piece) return fail(0, "no <Piece> element");
    long long pointCount = 0;
    long long cellCount = 0;
    if (!countAttribute(*piece, "NumberOfPoints", 3, pointCount) ||
        !countAttribute(*piece, "NumberOfCells", 6, cellCount))
      return false;
    const std::optional<XmlTag> points = findTag(xml_, "Points", piece->contentBegin);
    if (!points) return fail(piece->contentBegin, "no <Points> element");
    const std::optional<XmlTag> pointArray = findTag(xml_, "DataArray", points->contentBegin);
    if (!pointArray) return fail(points->contentBegin, "no point coordinate <DataArray>");
    if (attribute(pointArray->text, "NumberOfComponents").value_or("") != "3")
      return fail(pointArray->contentBegin, "point coordinates need NumberOfComponents=\"3\"");

    if (!isAscii(*pointArray)) return false;
    TextScanner coordinates = arrayScanner(*pointArray);
    positions.resize(static_cast<std::size_t>(pointCount));
    for (Vec3& p : positions)
      if (!coordinates.readCoordinate(p.x(), "x coordinate") || !coordinates.readCoordinate(p.y(), "y coordinate") ||
          !coordinates.readCoordinate(p.z(), "z coordinate"))
        return error(coordinates);
    if (!endOfArray(coordinates, "NumberOfPoints")) return false;

    const std::optional<XmlTag> cells = findTag(xml_, "Cells", piece->contentBegin);
    if (!cells) return fail(piece->contentBegin, "no <Cells> element");
    std::optional<XmlTag> connectivity;
    std::optional<XmlTag> offsets;
    std::optional<XmlTag> types;
    const std::size_t cellsEnd = xml_.find("</Cells>", cells->contentBegin);
    for (std::optional<XmlTag> a = findTag(xml_, "DataArray", cells->contentBegin); a && a->contentBegin < cellsEnd;
         a = findTag(xml_, "DataArray", a->contentBegin)) {
      const std::string_view arrayName = attribute(a->text, "Name").value_or("");
      if (arrayName == "connectivity") connectivity = a;
      if (arrayName == "offsets") offsets = a;
      if (arrayName == "types") types = a;
    }
    if (!connectivity || !offsets || !types)
      return fail(cells->contentBegin, "<Cells> needs connectivity, offsets and types arrays");
    if (!isAscii(*connectivity) || !isAscii(*offsets) || !isAscii(*types)) return false;

    TextScanner corners = arrayScanner(*connectivity);
    tets.resize(static_cast<std::size_t>(cellCount));
    for (std::size_t t = 0; t < tets.size(); ++t) {
      for (int& corner : tets[t])
        if (!corners.readIntInRange(corner, 0, pointCount - 1, "point index")) return error(corners);
      if (detail::hasRepeatedCorner(tets[t])) {
        corners.fail("cell " + std::to_string(t) + " uses a point twice");
        return error(corners);
      }
    }
    if (!endOfArray(corners, "4 × NumberOfCells")) return false;
    TextScanner offsetValues = arrayScanner(*offsets);
    TextScanner typeValues = arrayScanner(*types);
    for (long long t = 0; t < cellCount; ++t) {
      long long offset = 0;
      long long type = 0;
      if (!offsetValues.readInt(offset, "offset")) return error(offsetValues);
      if (offset != 4 * (t + 1)) {
        offsetValues.fail("cell " + std::to_string(t) + " is not a 4-point cell (offset " + std::to_string(offset) + ")");
        return error(offsetValues);
      }
      if (!typeValues.readInt(type, "cell type")) return error(typeValues);
      if (type != kVtkTetra) {
        typeValues.fail("cell " + std::to_string(t) + " has VTK type " + std::to_string(type) + ", only tetra (10) is read");
        return error(typeValues);
      }
    }
    return endOfArray(offsetValues, "NumberOfCells") && endOfArray(typeValues, "NumberOfCells");
  }

  Error failure() const { return Error{error_}; }

 private:
  int lineAt(std::size_t offset) const {
    return 1 + static_cast<int>(std::count(xml_.begin(), xml_.begin() + static_cast<std::ptrdiff_t>(offset), '\n'));
  }

  bool fail(std::size_t offset, const std::string& problem) {
    error_ = name_ + ":" + std::to_string(lineAt(offset)) + ": " + problem;
    return false;
  }

  bool error(const TextScanner& s) {
    error_ = s.error().message;
    return false;
  }

  TextScanner arrayScanner(const XmlTag& tag) const {
    const std::size_t end = std::min(xml_.find("</DataArray>", tag.contentBegin), xml_.size());
    return TextScanner(xml_.substr(tag.contentBegin, end - tag.contentBegin), name_, '\0', lineAt(tag.contentBegin));
  }

  bool isAscii(const XmlTag& tag) {
    if (attribute(tag.text, "format").value_or("") == "ascii") return true;
    return fail(tag.contentBegin, "only format=\"ascii\" data arrays are supported");
  }

  bool countAttribute(const XmlTag& tag, std::string_view key, long long tokensPerRecord, long long& count) {
    const std::optional<std::string_view> value = attribute(tag.text, key);
    if (!value) return fail(tag.contentBegin, "<Piece> has no " + std::string(key));
    TextScanner s(*value, name_, '\0', lineAt(tag.contentBegin));
    long long parsed = 0;
    if (!s.readInt(parsed, key)) return error(s);
    // The check against the file size is made on the whole document, not on the attribute text.
    TextScanner whole(xml_.substr(tag.contentBegin), name_, '\0', lineAt(tag.contentBegin));
    if (!whole.checkCount(parsed, tokensPerRecord, key)) return error(whole);
    count = parsed;
    return true;
  }

  bool endOfArray(TextScanner& s, std::string_view declared) {
    if (s.atEnd()) return true;
    std::string_view token;
    s.readToken(token, "");
    s.fail("more values than " + std::string(declared) + " declares (" + detail::quoted(token) + ")");
    return error(s);
  }

  std::string_view xml_;
  std::string name_;
  std::string error_;
};

}  // namespace

Result<void> writeVtu(const std::string& path, const std::vector<Vec3>& positions, const std::vector<Tet>& tets,
                      const std::vector<VtuPointArray>& pointData) {
  const long long pointCount = static_cast<long long>(positions.size());
  for (std::size_t t = 0; t < tets.size(); ++t)
    for (int v : tets[t])
      if (v < 0 || v >= pointCount)
        return Error{path + ": tet " + std::to_string(t) + " references point " + std::to_string(v) + ", outside 0.." +
                     std::to_string(pointCount - 1)};
  for (const VtuPointArray& array : pointData)
    if (array.components < 1 || array.values.size() != static_cast<std::size_t>(array.components) * positions.size())
      return Error{path + ": point array '" + array.name + "' has " + std::to_string(array.values.size()) +
                   " values, expected " + std::to_string(array.components) + " per point"};

  std::string out =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      "<UnstructuredGrid>\n";
  out += "<Piece NumberOfPoints=\"" + std::to_string(positions.size()) + "\" NumberOfCells=\"" +
         std::to_string(tets.size()) + "\">\n";
  if (!pointData.empty()) {
    out += "<PointData>\n";
    for (const VtuPointArray& array : pointData) {
      out += "<DataArray type=\"Float64\" Name=\"" + xmlEscaped(array.name) + "\" NumberOfComponents=\"" +
             std::to_string(array.components) + "\" format=\"ascii\">\n";
      appendRealArray(out, array.values, array.components);
      out += "</DataArray>\n";
    }
    out += "</PointData>\n";
  }
  out += "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const Vec3& p : positions) {
    for (int k = 0; k < 3; ++k) {
      detail::appendReal(out, p[k]);
      out += k == 2 ? '\n' : ' ';
    }
  }
  out += "</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n";
  for (const Tet& tet : tets)
    out += std::to_string(tet[0]) + ' ' + std::to_string(tet[1]) + ' ' + std::to_string(tet[2]) + ' ' +
           std::to_string(tet[3]) + '\n';
  out += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t t = 0; t < tets.size(); ++t) out += std::to_string(4 * (t + 1)) + '\n';
  out += "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (std::size_t t = 0; t < tets.size(); ++t) out += std::to_string(kVtkTetra) + '\n';
  out += "</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  return detail::saveTextFile(path, out);
}

Result<void> writeVtu(const std::string& path, const TetMesh& mesh, const std::vector<VtuPointArray>& pointData) {
  return writeVtu(path, mesh.rest, mesh.tets, pointData);
}

Result<TetMesh> parseVtu(std::string_view text, const std::string& name, MeshReport* report,
                         const MeshBuildOptions& options) {
  VtuReader reader(text, name);
  std::vector<Vec3> positions;
  std::vector<Tet> tets;
  if (!reader.read(positions, tets)) return reader.failure();
  return detail::buildFileTetMesh(std::move(positions), std::move(tets), name, options, report);
}

Result<TetMesh> readVtu(const std::string& path, MeshReport* report, const MeshBuildOptions& options) {
  Result<std::string> text = detail::loadTextFile(path);
  if (!text) return Error{text.error()};
  return parseVtu(*text, path, report, options);
}

}  // namespace cleave
