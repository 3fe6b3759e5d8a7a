// Body snapshot: save/restore of the whole mutable state, and the state hash.
#include <algorithm>
#include <cmath>

#include "body_state.h"
#include "io/byte_stream.h"

namespace cleave {

namespace {

constexpr char kMagic[8] = {'C', 'L', 'E', 'A', 'V', 'E', 'S', 'N'};
constexpr std::uint32_t kVersion = 2;  // 2: fragment ids of the pieces (1 is still read)

std::uint64_t assetFingerprint(const BodyAsset& a) {
  std::uint64_t h = fnv1aArray(a.mesh.rest, 1469598103934665603ull);
  h = fnv1aArray(a.mesh.tets, h);
  return fnv1aArray(a.mass, h);
}

bool monotoneOffsets(const std::vector<int>& off, size_t total) {
  if (off.empty() || off.front() != 0 || static_cast<size_t>(off.back()) != total) return false;
  return std::is_sorted(off.begin(), off.end());
}

bool indicesBelow(const std::vector<int>& idx, int limit) {
  return std::all_of(idx.begin(), idx.end(), [&](int i) { return i >= 0 && i < limit; });
}

}  // namespace

std::vector<std::uint8_t> Body::saveState() const {
  const BodyState& s = *state_;
  ByteWriter w;
  for (char c : kMagic) w.put(c);
  w.put(kVersion);
  w.put(assetFingerprint(*asset_));
  w.putArray(s.x);
  w.putArray(s.v);
  w.putArray(s.force);
  w.putArray(s.held);
  w.putArray(s.pinVelocity);
  w.putArray(s.clusters->memberOffsets);
  w.putArray(s.clusters->members);
  w.putArray(s.clusters->weights);
  w.putArray(s.clusters->seeds);
  w.putArray(s.clusters->tetOffsets);
  w.putArray(s.clusters->tets);
  w.putArray(s.warmRotation);
  w.putArray(s.rotation);
  w.putArray(s.centre);
  w.put(s.stepCount);
  w.put(static_cast<std::uint8_t>(s.frozen));
  const FractureState& f = s.fracture;
  w.putArray(f.cooling);
  w.putArray(f.cracks);
  w.putArray(f.geometry.nodeRest);
  w.putArray(f.geometry.pieces);
  w.putArray(f.geometry.faceTag);
  w.putArray(f.geometry.origin);
  w.putArray(f.geometry.anchor);
  w.put(f.geometry.cutCount);
  w.putArray(f.geometry.pieceFragment);
  w.put(f.geometry.pieces.empty() ? 0 : f.geometry.fragmentCount);  // without pieces: the uncut surface's, derived
  w.putArray(s.plastic);
  w.putArray(s.plasticStrain);
  return std::move(w.bytes);
}

Result<void> Body::restoreState(std::span<const std::uint8_t> bytes) {
  auto fail = [](const std::string& m) { return Error{"restoreState: " + m}; };
  ByteReader r(bytes);
  char magic[8] = {};
  for (char& c : magic) r.get(c, "magic");
  if (!r.error.empty() || !std::equal(magic, magic + 8, kMagic)) return fail("not a cleave body snapshot");
  std::uint32_t version = 0;
  std::uint64_t fingerprint = 0;
  r.get(version, "version");
  r.get(fingerprint, "asset fingerprint");
  if (!r.error.empty()) return fail(r.error);
  if (version != kVersion && version != 1) return fail("unsupported snapshot version " + std::to_string(version));
  if (fingerprint != assetFingerprint(*asset_)) return fail("snapshot was saved from a different asset");
  const std::uint64_t n = asset_->mesh.rest.size();
  BodyState t;
  Clusters tc;
  r.getArray(t.x, "positions", n);
  r.getArray(t.v, "velocities", n);
  r.getArray(t.force, "forces", n);
  r.getArray(t.held, "pins", n);
  r.getArray(t.pinVelocity, "pin velocities", n);
  r.getArray(tc.memberOffsets, "cluster offsets");
  r.getArray(tc.members, "cluster members");
  r.getArray(tc.weights, "cluster weights", tc.members.size());
  const std::uint64_t nc = tc.memberOffsets.empty() ? 0 : tc.memberOffsets.size() - 1;
  r.getArray(tc.seeds, "cluster seeds", nc);
  r.getArray(tc.tetOffsets, "cluster tet offsets", nc + 1);
  r.getArray(tc.tets, "cluster tets");
  r.getArray(t.warmRotation, "cluster warm rotations", nc);
  r.getArray(t.rotation, "cluster rotations", nc);
  r.getArray(t.centre, "cluster centres", nc);
  std::uint8_t frozen = 0;
  r.get(t.stepCount, "step count");
  r.get(frozen, "frozen flag");
  FractureState& f = t.fracture;
  FractureGeometry& g = f.geometry;
  r.getArray(f.cooling, "cluster cooling flags", nc);
  r.getArray(f.cracks, "crack planes");
  r.getArray(g.nodeRest, "fracture nodes");
  r.getArray(g.pieces, "pieces");
  r.getArray(g.faceTag, "piece face tags", g.pieces.size());
  r.getArray(g.origin, "piece origins", g.pieces.size());
  r.getArray(g.anchor, "piece anchors", g.pieces.size());
  r.get(g.cutCount, "cut count");
  if (version >= 2) {  // version 1 has none: the restored body numbers its fragments afresh
    r.getArray(g.pieceFragment, "piece fragment ids");
    r.get(g.fragmentCount, "fragment count");
  }
  r.getArray(t.plastic, "plastic deformations");
  r.getArray(t.plasticStrain, "plastic strains", t.plastic.size());
  if (!r.error.empty()) return fail(r.error);
  if (!t.plastic.empty() && t.plastic.size() != nc) return fail("plastic deformations have the wrong length");
  for (const Mat3& fp : t.plastic)
    if (!isFiniteWithin(fp, 1e3) || !(fp.determinant() > 0)) return fail("plastic deformations are corrupt");
  for (double e : t.plasticStrain)
    if (!finiteBits(e) || !(e >= 0 && e <= 1e6)) return fail("plastic strains are corrupt");
  if (!r.atEnd()) return fail("trailing bytes after the snapshot");
  const int nv = static_cast<int>(n);
  if (!monotoneOffsets(tc.memberOffsets, tc.members.size()) ||
      !indicesBelow(tc.members, nv))
    return fail("cluster membership is corrupt");
  if (!monotoneOffsets(tc.tetOffsets, tc.tets.size()) ||
      !indicesBelow(tc.tets, asset_->mesh.tetCount()))
    return fail("cluster tet map is corrupt");
  // Finite and within physical bounds, so a corrupted snapshot cannot overflow the next step.
  auto bounded = [](const auto& a, double limit) {
    return std::all_of(a.begin(), a.end(), [&](const auto& e) { return isFiniteWithin(e, limit); });
  };
  if (!bounded(t.x, kMaxCoordinate) || !bounded(t.v, kMaxSpeed) || !bounded(t.force, kMaxForce) ||
      !bounded(t.pinVelocity, kMaxSpeed) || !bounded(t.centre, kMaxCoordinate) || !bounded(t.rotation, 1 + 1e-9))
    return fail("particle or cluster state is not finite or out of bounds");
  constexpr std::uint8_t kHeldBits = kHeldByPin | static_cast<std::uint8_t>(Body::Hold::Asleep) |
                                     static_cast<std::uint8_t>(Body::Hold::Carried);
  if (!std::all_of(t.held.begin(), t.held.end(), [](std::uint8_t h) { return (h & ~kHeldBits) == 0; }))
    return fail("pins hold an unknown reason");
  if (!std::all_of(t.warmRotation.begin(), t.warmRotation.end(),
                   [](const Quat& q) { return isFiniteWithin(q.coeffs(), 1.0 + 1e-6) && std::abs(q.squaredNorm() - 1) < 1e-6; }))
    return fail("cluster warm rotations are not unit quaternions");
  if (!std::all_of(tc.weights.begin(), tc.weights.end(),
                   [](double w) { return finiteBits(w) && w > 0 && w <= 1; }))
    return fail("cluster weights are corrupt");
  for (const CrackPlane& cp : f.cracks)
    if (!isFiniteWithin(cp.restPoint, kMaxCoordinate) || !isFiniteWithin(cp.restNormal, 1.0 + 1e-6) ||
        !finiteBits(cp.radius) || !(cp.radius >= 0 && cp.radius <= kMaxCoordinate))
      return fail("crack planes are corrupt");
  // Fragment ids only seed the next numbering (any values in range give valid ids).
  if (!g.pieceFragment.empty() && g.pieceFragment.size() != g.pieces.size())
    return fail("piece fragment ids have the wrong length");
  if (g.fragmentCount < 0 || static_cast<size_t>(g.fragmentCount) > g.pieces.size() ||
      !std::all_of(g.pieceFragment.begin(), g.pieceFragment.end(), [&](int k) { return k >= -1 && k < g.fragmentCount; }))
    return fail("piece fragment ids are corrupt");
  if (!g.pieces.empty()) {
    if (g.nodeRest.size() < n || !bounded(g.nodeRest, kMaxCoordinate)) return fail("fracture nodes are corrupt");
    const int nn = static_cast<int>(g.nodeRest.size());
    for (const Tet& tet : g.pieces)
      for (int v : tet)
        if (v < 0 || v >= nn) return fail("a piece references a missing node");
    for (int p = 0; p < static_cast<int>(g.pieces.size()); ++p) {
      const Tet& c = g.pieces[p];
      if (c[0] == c[1] || c[0] == c[2] || c[0] == c[3] || c[1] == c[2] || c[1] == c[3] || c[2] == c[3])
        return fail("piece " + std::to_string(p) + " repeats a node");
      if (!(g.pieceRestVolume(p) > 0)) return fail("piece " + std::to_string(p) + " is degenerate or inverted");
    }
    if (!indicesBelow(g.origin, asset_->mesh.tetCount()) || !indicesBelow(g.anchor, nv))
      return fail("piece origins or anchors are corrupt");
    for (const auto& tags : g.faceTag)
      for (std::uint8_t tag : tags)
        if (tag > 2) return fail("piece face tags are corrupt");
    g.particleCount = nv;
    g.rebuildAdjacency(asset_->mesh.tetCount());
  } else if (!g.nodeRest.empty()) {
    return fail("fracture nodes without pieces");
  }
  t.clusters = std::make_shared<const Clusters>(std::move(tc));
  t.frozen = frozen != 0;
  t.scratch.p = t.x;  // as Body::create sizes it
  std::vector<Quat> warm = t.warmRotation;
  std::vector<Mat3> rot = t.rotation;
  std::vector<Vec3> centre = t.centre;
  t.refreshClusterData(asset_->mesh.rest, asset_->mass);
  t.warmRotation = std::move(warm);
  t.rotation = std::move(rot);
  t.centre = std::move(centre);
  *state_ = std::move(t);
  return {};
}

std::uint64_t Body::stateHash() const {
  const BodyState& s = *state_;
  std::uint64_t h = fnv1aArray(s.x, 1469598103934665603ull);
  h = fnv1aArray(s.v, h);
  h = fnv1aArray(s.clusters->memberOffsets, h);
  h = fnv1aArray(s.clusters->members, h);
  h = fnv1aArray(s.fracture.geometry.pieces, h);
  return h;
}

}  // namespace cleave
