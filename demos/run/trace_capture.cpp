#include "trace_capture.h"

#include <algorithm>

namespace cleave::run {

namespace {

std::uint64_t fnv(std::uint64_t h, const void* data, std::size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;  // FNV-1a 64 (Fowler, Noll, Vo)
  return h;
}

// Names are written on a header line: keep them to one printable word-ish line.
std::string cleanName(const std::string& s) {
  std::string r;
  for (std::size_t i = 0; i < s.size() && i < 200; ++i) r.push_back((s[i] >= 32 && s[i] < 127) ? s[i] : '_');
  if (r.empty()) r.push_back('_');
  return r;
}

}  // namespace

TraceHeader makeTraceHeader(const Scene& scene, const SceneWorld& world, int positionsEvery) {
  TraceHeader h;
  h.scene = cleanName(scene.name);
  h.stepSize = world.stepSize();
  h.frames = scene.frames;
  h.substeps = scene.substeps;
  h.positionsEvery = std::max(1, positionsEvery);
  for (int b = 0; b < world.bodyCount(); ++b) h.bodies.emplace_back(world.body(b).particleCount(), cleanName(world.bodyName(b)));
  for (int r = 0; r < world.rigidCount(); ++r) h.rigids.push_back(cleanName(world.rigidSpec(r).name));
  return h;
}

TraceState captureState(const SceneWorld& world, std::int64_t step, bool full) {
  TraceState s;
  s.step = step;
  for (int b = 0; b < world.bodyCount(); ++b) {
    const Body& body = world.body(b);
    TraceState::BodyState bs;
    const std::vector<int> groups = world.canonicalGroups(b);
    bs.topology = fnv(1469598103934665603ull, groups.data(), groups.size() * sizeof(int));
    bs.groups = groups.empty() ? 0 : *std::max_element(groups.begin(), groups.end()) + 1;
    bs.clusters = body.clusters().count();
    bs.centre = body.centreOfMass();
    bs.lo = Vec3::Constant(1e300);
    bs.hi = Vec3::Constant(-1e300);
    for (const Vec3& x : body.positions()) {
      bs.lo = bs.lo.cwiseMin(x);
      bs.hi = bs.hi.cwiseMax(x);
    }
    if (full) {
      bs.positions.reserve(3 * body.positions().size());
      for (const Vec3& x : body.positions())
        for (int k = 0; k < 3; ++k) bs.positions.push_back(float(x[k]));
    }
    s.bodies.push_back(std::move(bs));
  }
  for (int r = 0; r < world.rigidCount(); ++r) {
    const Eigen::Isometry3d t = world.rigidTransform(r);
    s.rigids.emplace_back(t.translation(), Quat(t.linear()).normalized());
  }
  return s;
}

}  // namespace cleave::run
