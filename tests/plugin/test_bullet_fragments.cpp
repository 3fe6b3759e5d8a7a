// Fragments of a broken body collide with each other through their Bullet proxies.
//
// Scene: a dumbbell stands upright on a static plane; its lower ball is held still and its upper ball
// pulled up (plugin pins) until the bar breaks; then every pin is released and the upper piece falls
// back onto the lower one and both settle on the floor. Crack surfaces are on, so every fragment has a
// closed surface.
//
// Measure, every 4th step of the 6 s after the release: the deepest particle of one particle group
// (fragment) inside the closed surface of another (winding number for inside, distance to the nearest
// triangle for depth). Asserted for the two pieces the bar broke into (≥ kPiece particles each; they
// must have touched); chips broken off the crack are reported, not asserted: right after the break a
// chip's particles can lie inside a piece's surface (small groups and surface fragments do not match one
// to one, docs/limits.md L1). The control runs the same scene with fragment-fragment collision masked out.
#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include "body/body_internals.h"  // surface vertex → particle (FractureGeometry::vertexParent)
#include "plugin_test_world.h"
#include "pulled_dumbbell.h"

namespace cleave::bullet::test {
namespace {

constexpr btScalar kDt = btScalar(1.0 / 60.0);
// m: lattice cell of the dumbbell mesh, ≈ particle spacing. At 0.03 m the mirror-symmetric mesh's bar sheds
// chips for 374 steps before its halves part (docs/limits.md); at 0.035 m it parts cleanly at step 9.
constexpr double kSpacing = 0.035;
constexpr int kPiece = 100;        // fragments with fewer particles are chips broken off the crack
// Stated tolerance: half a particle spacing (17.5 mm). Bullet keeps the proxies (hulls of the particles,
// 1 cm margin) apart, but a fragment's crack faces have vertices on the cut edges, up to one spacing
// beyond the particles its proxy hulls enclose.
constexpr double kPenetrationTolerance = 0.5 * kSpacing;

// Solid angle of triangle (a, b, c) seen from the origin (Van Oosterom & Strackee 1983).
double solidAngle(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  return 2 * std::atan2(a.dot(b.cross(c)), la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb);
}

double segmentDistance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

// Distance from p to triangle (a, b, c); crack surfaces can hold needle or zero-area triangles, for
// which the Voronoi-region formula divides by zero: those use their edges.
double triangleDistance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const double area2 = (b - a).cross(c - a).norm();
  const double longest = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
  if (area2 > 1e-9 * longest) return closestOnTriangleDistance(p, a, b, c);
  return std::min({segmentDistance(p, a, b), segmentDistance(p, b, c), segmentDistance(p, c, a)});
}

struct Penetration {
  double depth = 0;  // m: deepest particle of one group inside another group's fragment surface
  int particle = -1, intoGroup = -1;
};

// The deepest point of any particle inside the closed surface of a surface fragment that belongs to
// another particle group. A surface fragment belongs to the group of the particles its vertices follow.
struct Interpenetration {
  Penetration pieces;  // a particle of a piece (≥ kPiece particles) inside another piece
  Penetration any;     // any particle inside any other fragment, chips included
};

Interpenetration deepestInterpenetration(const FractureBody& fb) {
  const Body& body = fb.body();
  const BodySurface& s = body.surface();
  const std::vector<int>& vertexParent = BodyInternals::state(body).fracture.geometry.vertexParent;
  const std::vector<int>& groups = fb.particleGroupIds();
  const int nf = s.fragmentCount;
  std::vector<int> fragmentGroup(nf, -1);
  std::vector<std::vector<Tri>> tris(nf);
  std::vector<Eigen::AlignedBox3d> box(nf);
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    const int f = s.triangleFragment[t];
    tris[f].push_back(s.triangles[t]);
    for (int v : s.triangles[t]) {
      box[f].extend(s.positions[v]);
      const int g = groups[vertexParent[v]];
      EXPECT_TRUE(fragmentGroup[f] < 0 || fragmentGroup[f] == g) << "surface fragment " << f << " spans two groups";
      fragmentGroup[f] = g;
    }
  }
  std::vector<int> size(fb.particleGroupCount(), 0);
  for (int g : groups) ++size[g];
  Interpenetration worst;
  const auto x = body.positions();
  for (int i = 0; i < body.particleCount(); ++i)
    for (int f = 0; f < nf; ++f) {
      if (fragmentGroup[f] < 0 || fragmentGroup[f] == groups[i] || !box[f].contains(x[i])) continue;
      double winding = 0, d = 1e300;
      for (const Tri& t : tris[f]) {
        const Vec3 a = s.positions[t[0]] - x[i], b = s.positions[t[1]] - x[i], c = s.positions[t[2]] - x[i];
        winding += solidAngle(a, b, c);
        d = std::min(d, triangleDistance(Vec3::Zero(), a, b, c));
      }
      if (!(std::abs(winding) > 2 * M_PI)) continue;  // |winding| ≈ 4π inside, ≈ 0 outside
      if (d > worst.any.depth) worst.any = {d, i, fragmentGroup[f]};
      if (d > worst.pieces.depth && size[groups[i]] >= kPiece && size[fragmentGroup[f]] >= kPiece)
        worst.pieces = {d, i, fragmentGroup[f]};
    }
  return worst;
}

struct Settled {
  int brokeAt = -1;           // step at which the bar broke (two fragments of ≥ kPiece particles)
  std::vector<int> piecesAtBreak;  // particles per fragment then
  int fragments = 0, proxies = 0;  // at the end
  int contactSteps = 0;       // steps after the release with a contact between two of its fragments
  int bulletSteps = 0;        // ... of them in Bullet (a manifold with points between two of its proxies)
  int pieceContactSteps = 0;  // ... between two pieces
  Penetration worst;          // piece into piece, over the settling steps (every 4th)
  int worstStep = -1;
  Penetration worstAny;       // any fragment into any other (chips included)
  int worstAnyStep = -1;
  double lowestPiece = 1e9;   // m: lowest particle of a fragment of ≥ kPiece particles after the release
  double lowestChip = 1e9;    // m: lowest particle of a chip (< kPiece particles)
  double pieceSpeed = 0;      // m/s: fastest particle of a fragment of ≥ kPiece particles at the end
  double margin = 0;          // m: the proxies' collision margin
};

std::vector<int> fragmentSizes(const FractureBody& body) {
  std::vector<int> size(body.particleGroupCount(), 0);
  for (int g : body.particleGroupIds()) ++size[g];
  return size;
}

// fragmentsCollide false: the proxies' collision mask leaves out their own group, so fragments pass
// through each other (and still land on the static floor) — the control showing the measure can fail.
// atParticles: particle contacts on, so the fragments meet at the particles (one's particles against the
// other's proxy) and their proxies ignore each other in Bullet.
Settled settleBrokenDumbbell(bool fragmentsCollide, bool atParticles = false) {
  TestWorld w;
  PulledDumbbell scene(kSpacing);
  scene.coupling.particleContacts = atParticles;
  if (!fragmentsCollide) {
    scene.coupling.collisionGroup = 4;  // a group of its own; the floor (static, group 2) still collides with it
    scene.coupling.collisionMask = btBroadphaseProxy::StaticFilter;
  }
  const BulletCouplingSettings& coupling = scene.coupling;
  auto body = scene.addTo(w);

  Settled r;
  r.margin = coupling.margin;
  int step = 0;
  for (; step < 240 && r.brokeAt < 0; ++step) {
    w.world->stepSimulation(kDt, 0);
    const std::vector<int> size = fragmentSizes(*body);
    if (std::count_if(size.begin(), size.end(), [](int n) { return n >= kPiece; }) >= 2) {
      r.brokeAt = step;
      r.piecesAtBreak = size;
    }
  }
  if (r.brokeAt < 0) return r;
  for (int i = 0; i < body->particleCount(); ++i) body->unpin(i);

  for (int k = 0; k < 360; ++k, ++step) {  // 6 s at 240 Hz substeps: the pieces land at ≈ 3 m/s
    w.world->stepSimulation(kDt, 4, kDt / 4);
    const std::vector<int> size = fragmentSizes(*body);
    for (int i = 0; i < body->particleCount(); ++i) {
      double& low = size[body->particleGroupIds()[i]] >= kPiece ? r.lowestPiece : r.lowestChip;
      low = std::min(low, body->positions()[i].y());
    }
    if (k % 4 == 0) {
      const Interpenetration p = deepestInterpenetration(*body);
      if (p.pieces.depth > r.worst.depth) r.worst = p.pieces, r.worstStep = step;
      if (p.any.depth > r.worstAny.depth) r.worstAny = p.any, r.worstAnyStep = step;
    }
    bool contact = false, pieceContact = false;  // manifolds with contacts between two proxies of this body
    for (int m = 0; m < w.dispatcher->getNumManifolds(); ++m) {
      const btPersistentManifold* pm = w.dispatcher->getManifoldByIndexInternal(m);
      const btCollisionObject *a = pm->getBody0(), *b = pm->getBody1();
      if (pm->getNumContacts() == 0 || a->getUserPointer() != body.get() || b->getUserPointer() != body.get()) continue;
      contact = true;  // userIndex: the proxy's index
      pieceContact = pieceContact || (size[body->proxyFragment(a->getUserIndex())] >= kPiece &&
                                      size[body->proxyFragment(b->getUserIndex())] >= kPiece);
    }
    r.bulletSteps += contact;
    // At the particles: a pushing contact with a dynamic obstacle (the floor is static, so one of the body's own
    // proxies); the fragment met is the one with the particle nearest the contact point.
    const auto x = body->positions();
    const std::vector<int>& g = body->particleGroupIds();
    const std::vector<ParticleContact>& cs = body->particleContacts();
    const std::span<const Vec3> j = body->body().contactImpulses();
    for (std::size_t c = 0; c < cs.size() && c < j.size(); ++c) {
      if (!(cs[c].obstacleInverseMass > 0) || j[c].isZero()) continue;
      contact = true;
      int nearest = -1;
      for (int i = 0; i < body->particleCount(); ++i)
        if (g[i] != g[cs[c].particle] && (nearest < 0 || (x[i] - cs[c].point).squaredNorm() < (x[nearest] - cs[c].point).squaredNorm()))
          nearest = i;
      pieceContact = pieceContact || (nearest >= 0 && size[g[cs[c].particle]] >= kPiece && size[g[nearest]] >= kPiece);
    }
    r.contactSteps += contact;
    r.pieceContactSteps += pieceContact;
  }
  const std::vector<int> size = fragmentSizes(*body);
  for (int i = 0; i < body->particleCount(); ++i)
    if (size[body->particleGroupIds()[i]] >= kPiece)
      r.pieceSpeed = std::max(r.pieceSpeed, body->body().velocities()[i].norm());
  r.fragments = body->particleGroupCount();
  r.proxies = body->proxyCount();
  std::printf("[fragments%s%s] bar broke at step %d into", fragmentsCollide ? "" : ", not colliding", atParticles ? ", at the particles" : "", r.brokeAt);
  for (int n : r.piecesAtBreak) std::printf(" %d", n);
  std::printf(" particles; at the end %d fragments (%d proxies), sizes", r.fragments, r.proxies);
  for (int n : size) std::printf(" %d", n);
  std::printf("\n[fragments%s%s] %d of 360 steps with fragment-fragment contacts (%d in Bullet), %d with piece-piece contacts; deepest particle of a piece inside "
              "another piece %.4f m (%.2f spacings) at step %d, of any fragment inside another %.4f m (%.2f spacings) "
              "at step %d; lowest particle of a piece %.4f m, of a chip %.4f m; "
              "fastest particle of a piece at 6 s %.2e m/s\n",
              fragmentsCollide ? "" : ", not colliding", atParticles ? ", at the particles" : "", r.contactSteps, r.bulletSteps, r.pieceContactSteps, r.worst.depth, r.worst.depth / kSpacing,
              r.worstStep, r.worstAny.depth, r.worstAny.depth / kSpacing, r.worstAnyStep, r.lowestPiece, r.lowestChip, r.pieceSpeed);
  return r;
}

TEST(Fragments, CollideWithEachOtherWhileSettling) {
  const Settled r = settleBrokenDumbbell(true);
  ASSERT_GE(r.brokeAt, 0) << "the pull did not break the bar";
  EXPECT_GT(r.pieceContactSteps, 0) << "the pieces never touched: the scene does not test their collision";
  EXPECT_LT(r.worst.depth, kPenetrationTolerance);
  // As in Rest.SphereOnPlaneSettles: no particle of a piece below the floor by more than the proxy
  // margin + 5 mm during the ≈ 3 m/s landings (measured: float 8.6 mm above, double 6.3 mm below).
  EXPECT_GT(r.lowestPiece, -(r.margin + 0.005)) << "a piece sank into the floor";
  // Not asserted: whether the pieces are at rest at 6 s depends on how the crack ran (a piece can rock
  // on its ball); reported above as "fastest particle of a piece".
}

// With particle contacts the fragments meet at the particles, never in Bullet's solve, and hold the same
// tolerance.
TEST(Fragments, AtTheParticlesCollideWithEachOtherWhileSettling) {
  const Settled r = settleBrokenDumbbell(true, true);
  ASSERT_GE(r.brokeAt, 0) << "the pull did not break the bar";
  EXPECT_GT(r.pieceContactSteps, 0) << "the pieces never touched at the particles";
  EXPECT_EQ(r.bulletSteps, 0) << "the fragments' proxies met in Bullet's solve";
  EXPECT_LT(r.worst.depth, kPenetrationTolerance);
  EXPECT_GT(r.lowestPiece, -(r.margin + 0.005)) << "a piece sank into the floor";
}

// The control: the same scene with fragment-fragment collision masked out interpenetrates far beyond
// the tolerance, so the measure above does see interpenetration.
TEST(Fragments, WithoutFragmentCollisionTheyInterpenetrate) {
  const Settled r = settleBrokenDumbbell(false);
  ASSERT_GE(r.brokeAt, 0) << "the pull did not break the bar";
  EXPECT_EQ(r.contactSteps, 0);
  EXPECT_GT(r.lowestPiece, -(r.margin + 0.005)) << "masked out of each other, the pieces still land on the floor";
  EXPECT_GT(r.worst.depth, 3 * kPenetrationTolerance);
}

}  // namespace
}  // namespace cleave::bullet::test
