// OBJ reading: "v" and "f" statements into a TriangleSurface, with errors naming file and line.
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cleave/surface_mesh.h"
#include "mesh_file_checks.h"

namespace cleave {

namespace {

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// Splits a line into whitespace-separated tokens, stopping at a '#' comment.
std::vector<std::string_view> tokens(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && isSpace(line[i])) ++i;
    if (i >= line.size() || line[i] == '#') break;
    size_t j = i;
    while (j < line.size() && !isSpace(line[j]) && line[j] != '#') ++j;
    out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

// Whole-token number parse; from_chars rejects a leading '+', which OBJ writers sometimes emit.
template <class T>
bool parseNumber(std::string_view s, T& value) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), value);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

}  // namespace

Result<TriangleSurface> parseObj(std::string_view text, const std::string& name, const ObjLimits& limits) {
  TriangleSurface surface;
  int lineNo = 0;
  size_t pos = 0;
  std::vector<int> corners;
  auto fail = [&](const std::string& what) { return Error{name + ":" + std::to_string(lineNo) + ": " + what}; };
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++lineNo;
    const std::vector<std::string_view> tok = tokens(line);
    if (tok.empty()) continue;
    if (tok[0] == "v") {
      if (tok.size() < 4) return fail("vertex needs three coordinates, got " + std::to_string(tok.size() - 1));
      Vec3 p;
      for (int k = 0; k < 3; ++k) {
        double x = 0;
        if (!parseNumber(tok[1 + k], x)) return fail("malformed or out-of-range coordinate '" + std::string(tok[1 + k]) + "'");
        if (!std::isfinite(x)) return fail("non-finite coordinate '" + std::string(tok[1 + k]) + "'");
        p[k] = x;
      }
      if (static_cast<long long>(surface.vertices.size()) >= limits.maxVertices)
        return fail("more than " + std::to_string(limits.maxVertices) + " vertices");
      surface.vertices.push_back(p);
    } else if (tok[0] == "f") {
      const size_t n = tok.size() - 1;
      if (n < 3) return fail("face has " + std::to_string(n) + " corners, needs at least 3");
      if (n > static_cast<size_t>(limits.maxFaceCorners))
        return fail("face has " + std::to_string(n) + " corners, more than " + std::to_string(limits.maxFaceCorners));
      corners.clear();
      const long long nv = static_cast<long long>(surface.vertices.size());
      for (size_t c = 1; c <= n; ++c) {
        const std::string_view corner = tok[c];
        const std::string_view vpart = corner.substr(0, corner.find('/'));
        long long idx = 0;
        if (!parseNumber(vpart, idx)) return fail("malformed face corner '" + std::string(corner) + "'");
        // OBJ indices are 1-based; negative ones count back from the latest vertex (-1 = last).
        const long long zeroBased = idx > 0 ? idx - 1 : nv + idx;
        if (idx == 0 || zeroBased < 0 || zeroBased >= nv)
          return fail("face corner '" + std::string(corner) + "' references a vertex outside 1.." + std::to_string(nv));
        const int v = static_cast<int>(zeroBased);
        for (int u : corners)
          if (u == v) return fail("face repeats vertex " + std::to_string(v + 1));
        corners.push_back(v);
      }
      const long long newTris = static_cast<long long>(n) - 2;
      if (static_cast<long long>(surface.triangles.size()) + newTris > limits.maxTriangles)
        return fail("more than " + std::to_string(limits.maxTriangles) + " triangles");
      for (size_t k = 1; k + 1 < corners.size(); ++k) surface.triangles.push_back({corners[0], corners[k], corners[k + 1]});
    }
    // vt, vn, o, g, s, usemtl, mtllib and unknown statements carry nothing a solid needs.
  }
  if (surface.triangles.empty()) return Error{name + ": no faces"};
  return surface;
}

Result<TriangleSurface> readObj(const std::string& path, const ObjLimits& limits) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return Error{path + ": is a directory, not an OBJ file"};
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return Error{path + ": cannot open file"};
  const std::streamoff size = in.tellg();
  if (size < 0) return Error{path + ": cannot determine file size"};
  if (size > limits.maxFileBytes)
    return Error{path + ": file has " + std::to_string(size) + " bytes, more than the limit " +
                 std::to_string(limits.maxFileBytes)};
  std::string text(static_cast<size_t>(size), '\0');
  in.seekg(0);
  if (!in.read(text.data(), size)) return Error{path + ": read failed"};
  if (auto cut = detail::checkNotCutShort(text, path); !cut) return Error{cut.error()};
  return parseObj(text, path, limits);
}

}  // namespace cleave
