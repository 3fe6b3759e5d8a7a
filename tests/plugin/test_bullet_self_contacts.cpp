// Fragments of one cleave body meet each other at the particles with particle contacts on: the particles of
// the lower-indexed fragment against the other's proxy, which carries the push to its particles rigidly, and
// the body's proxies ignore each other in Bullet. Bodies pre-cut into pieces (one mesh of disconnected
// parts: each is a fragment from the start): lattice boxes at 1 and 2 rings, a tetgen box made at test time,
// the bunny. In free space a thrown piece exchanges linear momentum to float rounding and angular momentum
// within 1e-3 and no kinetic energy is gained; under gravity a piece resting on another rests; a piece never
// passes into another; a breaking throw gives the same world for 1, 2 and 4 threads and in a group.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bunny_mesh.h"
#include "cleave/bullet/fracture_body_group.h"
#include "cleave/thread_pool.h"
#include "plugin_test_world.h"
#include "tetgen_box.h"

namespace cleave::bullet::test {
namespace {

struct Piece {
  TetMesh mesh;
  Vec3 at;  // m: where its rest bounds' centre goes
};

Vec3 boundsCentre(const std::vector<Vec3>& x) {
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (const Vec3& p : x) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  return 0.5 * (lo + hi);
}

// One body of disconnected pieces, in the order given (the first is fragment 0).
std::shared_ptr<const BodyAsset> precut(const std::vector<Piece>& pieces, int rings) {
  std::vector<Vec3> vertices;
  std::vector<Tet> tets;
  for (const Piece& p : pieces) {
    const int base = int(vertices.size());
    const Vec3 shift = p.at - boundsCentre(p.mesh.rest);
    for (const Vec3& x : p.mesh.rest) vertices.push_back(x + shift);
    for (const Tet& t : p.mesh.tets) tets.push_back({t[0] + base, t[1] + base, t[2] + base, t[3] + base});
  }
  return cookBody(buildTetMesh(std::move(vertices), std::move(tets), "pre-cut pieces").value(),
                  CookSettings{.density = 1000, .rings = rings})
      .value();
}

TetMesh latticeBox(double size, int cells) { return makeBox(Vec3::Constant(size), Eigen::Vector3i::Constant(cells)).value(); }

struct Pieces {
  std::string name;
  TetMesh a, b;  // a is the target (rests below), b the thrown one (rests on top)
  int rings = 1;
  double spacing = 0.1;     // m: about the particle spacing
  double restBound = 1e-3;  // m: how far the top may move over 5 s once settled
};

std::vector<Pieces> pieceSets() {
  std::vector<Pieces> sets;
  sets.push_back({"lattice boxes, 1 ring", latticeBox(0.4, 4), latticeBox(0.3, 3), 1, 0.1});
  sets.push_back({"lattice boxes, 2 rings", latticeBox(0.4, 4), latticeBox(0.3, 3), 2, 0.1});
  Result<TetMesh> tetgen = cleave::test::tetgenBox(Vec3::Constant(0.3), 0.0005, "selfhit");
  EXPECT_TRUE(tetgen.ok()) << (tetgen ? "" : tetgen.error());
  if (tetgen) sets.push_back({"tetgen box on a lattice box, 1 ring", latticeBox(0.4, 4), std::move(tetgen).value(), 1, 0.1});
  sets.push_back({"bunny on a lattice box, 2 rings", latticeBox(0.6, 6), tetrahedralisedBunny(0.48, 900).value(), 2, 0.05, 5e-3});
  return sets;
}

int fragmentOfParticle(const FractureBody& body, int particle) { return body.particleGroupIds()[std::size_t(particle)]; }

int proxyOfFragment(const FractureBody& body, int fragment) {
  for (int k = 0; k < body.proxyCount(); ++k)
    if (body.proxyFragment(k) == fragment) return k;
  return -1;
}

struct Totals {
  Vec3 linear = Vec3::Zero(), angular = Vec3::Zero();  // N·s; N·m·s about the centre of mass
  double kinetic = 0;                                  // J
};

Totals totals(const FractureBody& body) {
  const auto x = body.positions();
  const auto v = body.body().velocities();
  const auto m = body.body().masses();
  Totals t;
  const Vec3 c = body.body().centreOfMass();
  for (int i = 0; i < body.particleCount(); ++i) {
    t.linear += m[i] * v[i];
    t.angular += (x[i] - c).cross(m[i] * v[i]);
    t.kinetic += 0.5 * m[i] * v[i].squaredNorm();
  }
  return t;
}

// The deepest particle of one fragment inside another's rest boundary (as deformed now), m: the boundary
// faces of each fragment, winding number for inside, distance to the nearest face for depth.
double deepestInOther(const FractureBody& body) {
  const auto x = body.positions();
  const std::vector<Tri>& faces = body.body().asset().mesh.boundaryFaces;
  double deepest = 0;
  for (int i = 0; i < body.particleCount(); ++i) {
    const int g = fragmentOfParticle(body, i);
    double winding = 0, d = 1e300;
    for (const Tri& f : faces) {
      if (fragmentOfParticle(body, f[0]) == g) continue;
      const Vec3 a = x[f[0]] - x[i], b = x[f[1]] - x[i], c = x[f[2]] - x[i];
      d = std::min(d, closestOnTriangleDistance(Vec3::Zero(), a, b, c));
      const double la = a.norm(), lb = b.norm(), lc = c.norm();
      winding += 2 * std::atan2(a.dot(b.cross(c)), la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb);
    }
    if (std::abs(winding) > 2 * M_PI) deepest = std::max(deepest, d);
  }
  return deepest;
}

// Contacts of the last substep between the body's particles and its own other fragments' proxies (in free
// space with no other object, every contact), and Bullet manifolds with points between two of its proxies.
int bulletManifoldsBetweenOwnProxies(const TestWorld& w, const FractureBody& body) {
  int n = 0;
  for (int m = 0; m < w.dispatcher->getNumManifolds(); ++m) {
    const btPersistentManifold* pm = w.dispatcher->getManifoldByIndexInternal(m);
    n += pm->getNumContacts() > 0 && pm->getBody0()->getUserPointer() == &body && pm->getBody1()->getUserPointer() == &body;
  }
  return n;
}

Vec3 fragmentCentre(const FractureBody& body, int fragment) {
  Vec3 c = Vec3::Zero();
  double mass = 0;
  const auto m = body.body().masses();
  for (int i = 0; i < body.particleCount(); ++i)
    if (fragmentOfParticle(body, i) == fragment) c += m[i] * body.positions()[i], mass += m[i];
  return c / mass;
}

// Free space: piece `thrown` from 15 cm beyond the other along x, `offset` m off the line in y, thrown along
// −x at `speed` by writing its proxy's velocity; 150 substeps of 1/240 s.
void throwPiece(const Pieces& set, bool thrownFirst, double speed, double offset) {
  SCOPED_TRACE(set.name + (thrownFirst ? ", thrown piece is fragment 0" : ", thrown piece is fragment 1") + ", " +
               std::to_string(speed) + " m/s, offset " + std::to_string(offset));
  TestWorld w(false, btVector3(0, 0, 0));
  auto extent = [](const TetMesh& m) {
    double lo = 1e300, hi = -1e300;
    for (const Vec3& x : m.rest) lo = std::min(lo, x.x()), hi = std::max(hi, x.x());
    return hi - lo;
  };
  const Vec3 thrownAt(0.5 * (extent(set.a) + extent(set.b)) + 0.15, offset, 0);
  const Piece target{set.a, Vec3::Zero()}, thrown{set.b, thrownAt};
  const auto asset = precut(thrownFirst ? std::vector<Piece>{thrown, target} : std::vector<Piece>{target, thrown}, set.rings);
  auto body = makeBody(asset, btVector3(0, 0, 0), weightless(), awakeAtParticles());
  body->addToWorld(w.world.get());
  ASSERT_EQ(body->particleGroupCount(), 2);
  const int thrownFragment = thrownFirst ? 0 : 1;
  const int k = proxyOfFragment(*body, thrownFragment);
  ASSERT_GE(k, 0);
  body->proxy(k)->setLinearVelocity(btVector3(btScalar(-speed), 0, 0));
  w.world->stepSimulation(btScalar(1.0 / 240), 0);  // the proxy's velocity reaches its particles
  const Totals before = totals(*body);
  const double lever = thrownAt.norm() + 0.3;
  double kineticMax = before.kinetic, deepest = 0;
  std::size_t atParticles = 0;
  int manifolds = 0;
  for (int s = 0; s < 150; ++s) {
    w.world->stepSimulation(btScalar(1.0 / 240), 0);
    for (const Vec3& j : body->body().contactImpulses()) atParticles += !j.isZero();
    manifolds += bulletManifoldsBetweenOwnProxies(w, *body);
    kineticMax = std::max(kineticMax, totals(*body).kinetic);
    if (s % 5 == 0) deepest = std::max(deepest, deepestInOther(*body));
  }
  const Totals after = totals(*body);
  const double p = before.linear.norm();
  const double dP = (after.linear - before.linear).norm() / p, dL = (after.angular - before.angular).norm() / (p * lever);
  const Vec3 ct = fragmentCentre(*body, 1 - thrownFragment), cs = fragmentCentre(*body, thrownFragment);
  std::printf("[self %s%s %.0f m/s off %.2f] dP %.1e, dL %.1e, KE max/before %.6f, after/before %.4f, deepest %.4f m, "
              "pushed contacts %zu, gap %.3f m\n",
              set.name.c_str(), thrownFirst ? " (thrown first)" : "", speed, offset, dP, dL, kineticMax / before.kinetic,
              after.kinetic / before.kinetic, deepest, atParticles, cs.x() - ct.x());
  EXPECT_GT(atParticles, 0u) << "the pieces never met at the particles";
  EXPECT_EQ(manifolds, 0) << "the pieces' proxies met in Bullet's solve";
  EXPECT_FALSE(body->isFrozen());
  EXPECT_LE(dP, 1e-5);
  EXPECT_LE(dL, 1e-3);
  EXPECT_LE(kineticMax, before.kinetic * (1 + 1e-6)) << "kinetic energy grew";
  EXPECT_LT(deepest, 0.5 * set.spacing) << "a piece went into the other";
  EXPECT_GT(cs.x(), ct.x()) << "the thrown piece passed through";
  EXPECT_LT(ct.x(), -0.01) << "the target was not pushed";
}

TEST(SelfContacts, ThrownPiecesExchangeMomentumExactlyAndGainNoEnergy) {
  for (const Pieces& set : pieceSets())
    for (const bool thrownFirst : {false, true})
      for (const double speed : {1.0, 5.0})
        for (const double offset : {0.0, 0.1}) throwPiece(set, thrownFirst, speed, offset);
}

// Under gravity on a static plane: piece b set 5 mm above piece a; 3 s to settle at 60 Hz in two 1/120 s
// substeps (the bunny rocks on its feet for about that long), then 5 s: how far the top's centre of mass
// moves (m), and the deepest either goes into the other. Whichever piece is fragment 0, the lower one's
// particles meet the upper one's proxy (FractureBody::fragmentOrder).
void restPiece(const Pieces& set, bool topFirst) {
  SCOPED_TRACE(set.name + (topFirst ? ", top piece is fragment 0" : ", top piece is fragment 1"));
  TestWorld w;
  w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
  auto heightOf = [](const TetMesh& m) {
    double lo = 1e300, hi = -1e300;
    for (const Vec3& x : m.rest) lo = std::min(lo, x.y()), hi = std::max(hi, x.y());
    return hi - lo;
  };
  const double ha = heightOf(set.a), hb = heightOf(set.b);
  const Piece bottom{set.a, Vec3(0, 0.5 * ha + 0.005, 0)}, top{set.b, Vec3(0, ha + 0.5 * hb + 0.01, 0)};
  const auto asset = precut(topFirst ? std::vector<Piece>{top, bottom} : std::vector<Piece>{bottom, top}, set.rings);
  BulletCouplingSettings coupling = awakeAtParticles();
  auto body = makeBody(asset, btVector3(0, 0, 0), {}, coupling);
  body->addToWorld(w.world.get());
  ASSERT_EQ(body->particleGroupCount(), 2);
  const int topFragment = topFirst ? 0 : 1;
  Vec3 settled = Vec3::Zero();
  double drift = 0, deepest = 0;
  int manifolds = 0;
  for (int frame = 0; frame < 480; ++frame) {
    w.world->stepSimulation(1.0f / 60, 2, 1.0f / 120);
    manifolds += bulletManifoldsBetweenOwnProxies(w, *body);
    if (frame == 179) settled = fragmentCentre(*body, topFragment);
    if (frame > 179) drift = std::max(drift, (fragmentCentre(*body, topFragment) - settled).norm());
    if (frame % 10 == 0) deepest = std::max(deepest, deepestInOther(*body));
  }
  const double gap = fragmentCentre(*body, topFragment).y() - fragmentCentre(*body, 1 - topFragment).y();
  std::printf("[self rest %s%s] top moved %.2e m over 5 s, deepest %.4f m, centres %.3f m apart (rest %.3f), speed %.1e m/s\n",
              set.name.c_str(), topFirst ? " (top first)" : "", drift, deepest, gap, 0.5 * (ha + hb), maxParticleSpeed(*body));
  EXPECT_EQ(manifolds, 0) << "the pieces' proxies met in Bullet's solve";
  // The bunny on its feet still creeps (1.7 mm over the 5 s, 0.7 mm/s at the end; as the bunny on a separate
  // cleave box in Stacking.*): held to 5 mm, the rest to 1 mm (docs/coupling.md).
  EXPECT_LT(drift, set.restBound) << "the top piece did not rest";
  EXPECT_LT(deepest, 0.5 * set.spacing) << "a piece went into the other";
  EXPECT_GT(gap, 0.4 * (ha + hb)) << "the top piece sank into the bottom one";
}

TEST(SelfContacts, APieceRestsOnAnother) {
  for (const Pieces& set : pieceSets())
    for (const bool topFirst : {false, true}) restPiece(set, topFirst);
}

// A breaking throw (fracture on, soft toughness): the world's hash after 120 substeps for the body's own
// action at 1, 2 and 4 threads and in a FractureBodyGroup, while fractures replace the proxies.
struct BreakRun {
  std::uint64_t hash = 1469598103934665603ull;
  std::int64_t rebuilds = 0;
  int fragments = 0;
  double dP = 0, dL = 0, kineticRatio = 0;
};

BreakRun breakingThrow(int threads, bool grouped) {
  TestWorld w(false, btVector3(0, 0, 0));
  const Piece target{latticeBox(0.4, 4), Vec3::Zero()}, thrown{latticeBox(0.3, 3), Vec3(0.5, 0.08, 0)};
  BodySettings s = weightless();
  s.fracture.enabled = true;
  s.fracture.toughness = 0.005;
  s.fracture.deformationLimit = 0.05;
  auto body = makeBody(precut({target, thrown}, 1), btVector3(0, 0, 0), s, awakeAtParticles());
  ThreadPoolTaskSystem pool(threads);
  FractureBodyGroup group(pool);
  if (grouped) {
    group.add(*body);
    group.addToWorld(w.world.get());
  } else {
    body->setTaskSystem(pool);
  }
  body->addToWorld(w.world.get());
  body->proxy(proxyOfFragment(*body, 1))->setLinearVelocity(btVector3(-20, 0, 0));
  w.world->stepSimulation(btScalar(1.0 / 240), 0);
  const Totals before = totals(*body);
  BreakRun r;
  double kineticMax = before.kinetic;
  for (int k = 0; k < 120; ++k) {
    w.world->stepSimulation(btScalar(1.0 / 240), 0);
    kineticMax = std::max(kineticMax, totals(*body).kinetic);
  }
  const Totals after = totals(*body);
  r.dP = (after.linear - before.linear).norm() / before.linear.norm();
  r.dL = (after.angular - before.angular).norm() / (before.linear.norm() * 0.8);
  r.kineticRatio = kineticMax / before.kinetic;
  std::vector<const btRigidBody*> rigids;
  for (int i = 0; i < body->proxyCount(); ++i) rigids.push_back(body->proxy(i));
  r.hash = sceneHash(*body, rigids);
  r.rebuilds = body->proxyRebuildCount();
  r.fragments = body->particleGroupCount();
  if (grouped) group.removeFromWorld();
  return r;
}

TEST(SelfContacts, ABreakingThrowIsTheSameForOneTwoAndFourThreadsAndInAGroup) {
  const BreakRun reference = breakingThrow(1, false);
  std::printf("[self break] %d fragments, %lld proxy rebuilds, dP %.1e, dL %.1e, KE max/before %.6f\n", reference.fragments,
              static_cast<long long>(reference.rebuilds), reference.dP, reference.dL, reference.kineticRatio);
  EXPECT_GT(reference.rebuilds, 0) << "the throw did not break anything: the scene does not test rebuilds";
  EXPECT_LE(reference.dP, 1e-5);
  EXPECT_LE(reference.dL, 1e-3);
  EXPECT_LE(reference.kineticRatio, 1 + 1e-6) << "kinetic energy grew";
  for (const int threads : {1, 2, 4})
    for (const bool grouped : {false, true}) {
      if (threads == 1 && !grouped) continue;
      EXPECT_EQ(breakingThrow(threads, grouped).hash, reference.hash) << threads << " threads" << (grouped ? ", grouped" : "");
    }
}

}  // namespace
}  // namespace cleave::bullet::test
