#include "mesh_file_checks.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

namespace cleave::detail {

namespace {

double longestEdgeCubed(const Vec3 p[4]) {
  double l = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) l = std::max(l, (p[i] - p[j]).norm());
  return l * l * l;
}

}  // namespace

Result<TetMesh> buildFileTetMesh(std::vector<Vec3> vertices, std::vector<Tet> tets, const std::string& name,
                                 const MeshBuildOptions& options, MeshReport* report) {
  const std::size_t nv = vertices.size();
  // Duplicates: the same four corners in any order (a permuted or inverted copy overlaps its original).
  std::vector<std::array<int, 4>> keys(tets.size());
  for (std::size_t t = 0; t < tets.size(); ++t) {
    keys[t] = {tets[t][0], tets[t][1], tets[t][2], tets[t][3]};
    std::sort(keys[t].begin(), keys[t].end());
  }
  std::vector<std::size_t> order(tets.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return keys[a] < keys[b]; });
  for (std::size_t k = 1; k < order.size(); ++k)
    if (keys[order[k]] == keys[order[k - 1]])
      return Error{name + ": tets " + std::to_string(order[k - 1]) + " and " + std::to_string(order[k]) +
                   " (from 0, in file order) have the same four nodes: a tet is listed twice"};
  // Orientation: degenerate and out-of-range tets are left to buildTetMesh, which names them.
  std::size_t negative = 0, positive = 0, firstNegative = 0, firstPositive = 0;
  for (std::size_t t = 0; t < tets.size(); ++t) {
    bool inRange = true;
    for (int v : tets[t]) inRange = inRange && v >= 0 && std::size_t(v) < nv;
    if (!inRange) continue;
    const Vec3 p[4] = {vertices[tets[t][0]], vertices[tets[t][1]], vertices[tets[t][2]], vertices[tets[t][3]]};
    const double v6 = 6.0 * signedTetVolume(p[0], p[1], p[2], p[3]);
    const double l3 = longestEdgeCubed(p);
    if (!(l3 > 1e-290) || !(std::abs(v6) / l3 >= options.degenerateTolerance)) continue;
    if (v6 < 0 && negative++ == 0) firstNegative = t;
    if (v6 > 0 && positive++ == 0) firstPositive = t;
  }
  if (negative > 0 && positive > 0) {
    const bool fewInverted = negative <= positive;
    return Error{name + ": " + std::to_string(fewInverted ? negative : positive) + " of " +
                 std::to_string(negative + positive) + " tets are " + (fewInverted ? "inverted" : "positive") +
                 ", the others not (first: tet " + std::to_string(fewInverted ? firstNegative : firstPositive) +
                 ", from 0 in file order): a mesh of mixed orientation is refused, as a moved or cut-short "
                 "vertex inverts its tets and flipping them would leave overlapping tets"};
  }
  return buildTetMesh(std::move(vertices), std::move(tets), name, options, report);
}

Result<void> checkNotCutShort(std::string_view text, const std::string& name) {
  if (text.empty()) return {};
  const char last = text.back();
  if (!((last >= '0' && last <= '9') || last == '.' || last == 'e' || last == 'E' || last == '+' || last == '-'))
    return {};
  std::size_t begin = text.size();
  while (begin > 0 && text[begin - 1] != ' ' && text[begin - 1] != '\t' && text[begin - 1] != '\n' &&
         text.size() - begin < 40)
    --begin;
  const std::string token(text.substr(begin));
  // Only a token that is a number: a last keyword or tag without a newline is merely untidy.
  if (token.find_first_not_of("0123456789.eE+-") != std::string::npos) return {};
  const long long line = 1 + std::count(text.begin(), text.end(), '\n');
  return Error{name + ":" + std::to_string(line) + ": the file ends inside the number '" + token +
               "' with no newline after it: it looks cut short (a complete file ends with a newline)"};
}

}  // namespace cleave::detail
