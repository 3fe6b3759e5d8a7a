// One function per hostile-input reader, shared by the libFuzzer harnesses (tests/fuzz/fuzz_*.cpp)
// and the GoogleTest that replays the committed crash files (tests/core/io/test_fuzz_regressions.cpp),
// so a regression file exercises exactly the code path the fuzzer found it on.
//
// Each function accepts any bytes. An accepted input is checked for the reader's own promises
// (indices in range, positive tets, finite coordinates); a broken promise aborts, which the fuzzer
// reports like a crash.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cleave/body.h"
#include "cleave/body_asset.h"
#include "cleave/mesh_generators.h"
#include "cleave/mesh_io.h"
#include "cleave/surface_mesh.h"
#include "cleave/tet_mesh.h"

namespace cleave::fuzz {

// abort() rather than assert(): the check must stay in Release/fuzz builds.
inline void require(bool condition, const char* what) {
  if (!condition) {
    std::fprintf(stderr, "fuzz invariant broken: %s\n", what);
    std::abort();
  }
}

inline std::string_view asText(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// The promises of buildTetMesh: every accepted mesh is usable by cookBody without further checks.
inline void checkMesh(const Result<TetMesh>& r) {
  if (!r) {
    require(!r.error().empty(), "a rejected mesh has an empty message");
    return;
  }
  const TetMesh& m = r.value();
  require(m.vertexCount() > 0 && m.tetCount() > 0, "accepted mesh is empty");
  for (const Vec3& x : m.rest) require(isFinite(x), "accepted mesh has a non-finite vertex");
  for (const Tet& t : m.tets) {
    for (int v : t) require(v >= 0 && v < m.vertexCount(), "accepted mesh has a tet index out of range");
    require(signedTetVolume(m.rest[t[0]], m.rest[t[1]], m.rest[t[2]], m.rest[t[3]]) > 0,
            "accepted mesh has a non-positive tet");
  }
  require(static_cast<int>(m.neighborOffsets.size()) == m.vertexCount() + 1, "neighbour offsets have the wrong size");
}

// TetGen needs two files: the input is "<node text>\0<ele text>" (no NUL: all of it is both).
inline int tetgenOne(const std::uint8_t* data, std::size_t size) {
  const std::string_view all = asText(data, size);
  const std::size_t split = all.find('\0');
  const std::string_view node = split == std::string_view::npos ? all : all.substr(0, split);
  const std::string_view ele = split == std::string_view::npos ? all : all.substr(split + 1);
  checkMesh(parseTetGen(node, ele, "fuzz"));
  return 0;
}

inline int gmshOne(const std::uint8_t* data, std::size_t size) {
  checkMesh(parseGmsh(asText(data, size), "fuzz.msh"));
  return 0;
}

inline int meditOne(const std::uint8_t* data, std::size_t size) {
  checkMesh(parseMedit(asText(data, size), "fuzz.mesh"));
  return 0;
}

inline int vtuOne(const std::uint8_t* data, std::size_t size) {
  checkMesh(parseVtu(asText(data, size), "fuzz.vtu"));
  return 0;
}

inline int objOne(const std::uint8_t* data, std::size_t size) {
  // Small limits so the fuzzer explores the limit checks instead of allocating gigabytes.
  const ObjLimits limits{.maxFileBytes = 1 << 20, .maxVertices = 100'000, .maxTriangles = 200'000, .maxFaceCorners = 64};
  const auto r = parseObj(asText(data, size), "fuzz.obj", limits);
  if (!r) return 0;
  const int nv = static_cast<int>(r->vertices.size());
  require(nv <= limits.maxVertices && static_cast<long long>(r->triangles.size()) <= limits.maxTriangles,
          "parseObj exceeded its limits");
  for (const Vec3& x : r->vertices) require(isFinite(x), "parseObj accepted a non-finite vertex");
  for (const Tri& t : r->triangles)
    for (int v : t) require(v >= 0 && v < nv, "parseObj accepted a corner out of range");
  if (isClosedSurface(*r)) (void)enclosedVolume(*r);
  return 0;
}

// The snapshot loader needs a body of the asset the snapshot was saved from: a 2×2×2-cell box
// (27 particles), small enough that a step after a successful restore costs microseconds.
inline std::shared_ptr<const BodyAsset> snapshotAsset() {
  static const std::shared_ptr<const BodyAsset> asset =
      cookBody(makeBox(Vec3(1, 1, 1), Eigen::Vector3i(2, 2, 2)).value(), CookSettings{.density = 1000, .rings = 1}).value();
  return asset;
}

inline BodySettings snapshotSettings() {
  BodySettings s;
  s.iterations = 2;
  s.fracture.enabled = true;
  s.fracture.toughness = 0.05;
  s.fracture.deformationLimit = 0.1;
  return s;
}

// Snapshot seeds for the corpus: a fresh body, and bodies stretched until they broke (pieces, cracks).
inline std::vector<std::vector<std::uint8_t>> snapshotSeeds() {
  std::vector<std::vector<std::uint8_t>> seeds;
  Body body = Body::create(snapshotAsset(), snapshotSettings()).value();
  seeds.push_back(body.saveState());
  for (int i = 0; i < body.particleCount(); ++i)
    body.setVelocity(i, Vec3(body.positions()[static_cast<std::size_t>(i)].x() > 0 ? 20 : -20, 0, 0));
  for (int k = 0; k < 6; ++k) {
    body.step(1.0 / 60);
    (void)body.surface();
    if (k % 2 == 1) seeds.push_back(body.saveState());
  }
  return seeds;
}

// A restored snapshot must step and give a surface without crashing, and never spread non-finite
// values: either the body froze, or its positions and surface are finite.
inline int snapshotOne(const std::uint8_t* data, std::size_t size) {
  Body body = Body::create(snapshotAsset(), snapshotSettings()).value();
  const auto r = body.restoreState(std::span<const std::uint8_t>(data, size));
  if (!r) return 0;
  for (int k = 0; k < 2; ++k) body.step(1.0 / 60);
  const BodySurface& s = body.surface();
  const int ns = static_cast<int>(s.positions.size());
  for (const Tri& t : s.triangles)
    for (int v : t) require(v >= 0 && v < ns, "surface triangle index out of range");
  if (!body.isFrozen())
    for (const Vec3& x : body.positions()) require(isFinite(x), "restored body produced a non-finite position");
  return 0;
}

}  // namespace cleave::fuzz
