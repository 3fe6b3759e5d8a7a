// Particle contacts inside the passes (solver/contacts.h through Body::step): a body resting on a
// contact plane stays above it and stops, contacts change the momentum by exactly the impulses they
// report, Coulomb friction stops a slide where μg says, a landed body does not walk, friction adds no
// kinetic energy, and the result depends neither on the contacts' order nor on the threads.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "cleave/thread_pool.h"

namespace cleave {
namespace {

constexpr double kDt = 1.0 / 60;

std::shared_ptr<const BodyAsset> cook(Result<TetMesh> mesh, int rings) {
  return cookBody(std::move(mesh).value(), CookSettings{.density = 1000, .rings = rings}).value();
}

// The bodies the laws are checked on: a box, a sphere and a capsule, at one and two rings.
struct Shape {
  const char* name;
  std::shared_ptr<const BodyAsset> (*make)(int rings);
};
const Shape kShapes[] = {
    {"box", [](int r) { return cook(makeBox(Vec3(0.6, 0.4, 0.5), 0.1), r); }},
    {"sphere", [](int r) { return cook(makeSphere(0.3, 0.1), r); }},
    {"capsule", [](int r) { return cook(makeCapsule(0.15, 0.3, 0.08), r); }},
};

// Every particle within `reach` of the plane n·x = offset gets a contact with it.
std::vector<ParticleContact> planeContacts(const Body& body, const Vec3& n, double offset, double reach,
                                           double friction, const Vec3& surfaceVelocity = Vec3::Zero(),
                                           double rolling = 0) {
  std::vector<ParticleContact> out;
  const auto x = body.positions();
  for (int i = 0; i < body.particleCount(); ++i) {
    const double d = n.dot(x[i]) - offset;
    if (d < reach) out.push_back({i, x[i] - d * n, n, surfaceVelocity, friction, rolling});
  }
  return out;
}

// Reach of the contacts generated before a step: what a particle can travel in it, and a margin.
double reach(const Body& body) {
  double vmax = 0;
  for (const Vec3& v : body.velocities()) vmax = std::max(vmax, v.norm());
  return (vmax + body.settings().gravity.norm() * kDt) * kDt + 0.01;
}

Eigen::Isometry3d at(const Vec3& t, double turn = 0) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(turn, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  pose.translation() = t;
  return pose;
}

double lowest(const Body& body) {
  double y = 1e300;
  for (const Vec3& x : body.positions()) y = std::min(y, x.y());
  return y;
}
double fastest(const Body& body) {
  double v = 0;
  for (const Vec3& u : body.velocities()) v = std::max(v, u.norm());
  return v;
}

// Dropped from 5 cm with a tilt: after 4 s no particle is below the plane, none moves faster than 5 mm/s
// (at 3 and 5 rings; a 2-ring sphere, softer, still wobbles at 6 mm/s then: nothing damps its elastic modes).
// Rolling resistance 1 cm (a ball or capsule rolls on forever without it, as a rigid one would).
// A movable obstacle (ParticleContact::obstacleInverseMass w): each push is shared by the inverse masses, so
// the particle moves 1/(1 + m·w) of its depth and the obstacle's give w·|j|·h covers the rest exactly (one
// pass, no goal motion, no gravity, the box falling at 2 m/s onto a plane it reaches within the step).
TEST(Contacts, MovableObstacleSharesEachPushByTheInverseMasses) {
  for (const double wm : {0.0, 0.5, 1.0, 10.0}) {  // w·m: the obstacle's inverse mass in units of the particle's
    SCOPED_TRACE(wm);
    BodySettings settings;
    settings.gravity = Vec3::Zero();
    settings.iterations = 1;
    settings.stiffness = 0;
    Body body = Body::create(kShapes[0].make(1), settings, at(Vec3(0, 0.2, 0))).value();
    for (int i = 0; i < body.particleCount(); ++i) ASSERT_TRUE(body.setVelocity(i, Vec3(0, -2, 0)));
    std::vector<ParticleContact> contacts = planeContacts(body, Vec3::UnitY(), -0.02, 0.05, 0);
    std::vector<double> depth;
    const auto m = body.masses();
    for (ParticleContact& c : contacts) {
      c.obstacleInverseMass = wm / m[c.particle];
      depth.push_back(-(body.positions()[c.particle].y() - 2 * kDt - c.point.y()));  // at the predicted position
    }
    ASSERT_FALSE(contacts.empty());
    body.step(kDt, contacts);
    int pushed = 0;
    for (std::size_t k = 0; k < contacts.size(); ++k) {
      const double moved = body.contactImpulses()[k].y() * kDt / m[contacts[k].particle];
      if (depth[k] <= 0) {
        EXPECT_EQ(moved, 0.0);
        continue;
      }
      ++pushed;
      EXPECT_NEAR(moved, depth[k] / (1 + wm), 1e-12);
      EXPECT_NEAR(moved + contacts[k].obstacleInverseMass * body.contactImpulses()[k].y() * kDt, depth[k], 1e-12);
    }
    EXPECT_GT(pushed, 0);
  }
}

// A held particle (zero inverse mass; pinned here, the pin moving it along x at 0.5 m/s) against a movable
// obstacle inside it by d: the particle stays on its pin's path and the obstacle gives way by all of d,
// w·j_n·h = d; friction against the pin's slip s = 0.5 m/s·h is the obstacle's alone, min(|s|/w, μ·j_n·h)/h.
// Against an immovable obstacle nothing is pushed. One and ten passes (the push is done in the first).
TEST(Contacts, HeldParticlesPushAMovableObstacleByAllOfTheirDepth) {
  for (const int iterations : {1, 10})
    for (const double friction : {0.0, 0.3, 100.0})
      for (const double wm : {0.0, 0.5, 10.0}) {  // w·m, as above
        SCOPED_TRACE(testing::Message() << iterations << " passes, mu " << friction << ", w·m " << wm);
        BodySettings settings;
        settings.iterations = iterations;
        Body body = Body::create(kShapes[0].make(1), settings, at(Vec3(0, 0.2, 0))).value();
        const auto x0 = std::vector<Vec3>(body.positions().begin(), body.positions().end());
        const auto m = body.masses();
        std::vector<ParticleContact> contacts;
        std::vector<double> depth;
        for (int i = 0; i < body.particleCount(); ++i) {
          if (x0[i].y() > lowest(body) + 1e-9) continue;
          ASSERT_TRUE(body.pin(i, Vec3(0.5, 0, 0)));
          depth.push_back(0.001 * (1 + double(contacts.size() % 7)));
          ParticleContact c{i, x0[i] + Vec3(0, depth.back(), 0), Vec3::UnitY(), Vec3::Zero(), friction};
          c.obstacleInverseMass = wm / m[i];
          contacts.push_back(c);
        }
        ASSERT_GT(contacts.size(), 10u);
        body.step(kDt, contacts);
        for (std::size_t k = 0; k < contacts.size(); ++k) {
          const int i = contacts[k].particle;
          const Vec3 j = body.contactImpulses()[k];
          EXPECT_LT((body.positions()[i] - x0[i] - Vec3(0.5 * kDt, 0, 0)).norm(), 1e-12) << "held particle " << i << " moved";
          if (wm == 0) {
            EXPECT_TRUE(j.isZero()) << "an immovable obstacle cannot give way to a held particle";
            continue;
          }
          const double w = contacts[k].obstacleInverseMass;
          EXPECT_NEAR(w * j.y() * kDt, depth[k], 1e-12);  // the obstacle's give covers the depth
          const double expected = std::min(0.5 * kDt / w, friction * j.y() * kDt) / kDt;
          EXPECT_NEAR(-j.x(), expected, 1e-9 * std::max(1.0, expected));  // against the pin's slip along x
          EXPECT_EQ(j.z(), 0.0);
        }
      }
}

TEST(Contacts, DroppedBodiesRestOnThePlaneAndStop) {
  for (const Shape& shape : kShapes)
    for (int rings : {3, 5}) {
      SCOPED_TRACE(std::string(shape.name) + " rings " + std::to_string(rings));
      const auto asset = shape.make(rings);
      Body body = Body::create(asset, {}, at(Vec3::Zero(), 0.4)).value();
      double bottom = lowest(body);
      body = Body::create(asset, {}, at(Vec3(0, 0.05 - bottom, 0), 0.4)).value();
      double deepest = 0;
      for (int k = 0; k < 240; ++k) {
        const auto contacts = planeContacts(body, Vec3::UnitY(), 0, reach(body), 0.5, Vec3::Zero(), 0.01);
        body.step(kDt, contacts);
        deepest = std::min(deepest, lowest(body));
      }
      EXPECT_GE(deepest, -1e-9);  // the passes end with the contacts enforced
      EXPECT_LT(fastest(body), 5e-3);
      EXPECT_LT(lowest(body), 1e-3);  // on the plane, not floating
    }
}

// Without rolling resistance a ball keeps rolling; with resistance r_r it slows down at about
// (5/7)·r_r·g/R, as a rigid ball of radius R would.
TEST(Contacts, RollingResistanceStopsARollingBall) {
  const auto asset = cook(makeSphere(0.3, 0.1), 3);
  for (double rolling : {0.0, 0.01}) {
    SCOPED_TRACE(rolling);
    Body body = Body::create(asset, {}, at(Vec3::Zero())).value();
    body = Body::create(asset, {}, at(Vec3(0, -lowest(body), 0))).value();
    for (int k = 0; k < 30; ++k) body.step(kDt, planeContacts(body, Vec3::UnitY(), 0, reach(body), 0.8, Vec3::Zero(), rolling));
    const Vec3 c = body.centreOfMass();
    std::vector<Vec3> v(body.particleCount());
    for (int i = 0; i < body.particleCount(); ++i)  // rolling at 1 m/s: ω = v / r about z
      body.setVelocity(i, Vec3(1, 0, 0) + Vec3(0, 0, -1 / 0.3).cross(body.positions()[i] - c));
    for (int k = 0; k < 120; ++k) body.step(kDt, planeContacts(body, Vec3::UnitY(), 0, reach(body), 0.8, Vec3::Zero(), rolling));
    const double speed = body.linearMomentum().norm() / body.totalMass();
    if (rolling == 0) {
      EXPECT_GT(speed, 0.9);
    } else {
      const double loss = 5.0 / 7.0 * rolling * 9.81 / 0.3 * 2.0;
      EXPECT_NEAR(1 - speed, loss, 0.3 * loss);
    }
  }
}

TEST(Contacts, MomentumChangesByTheReportedImpulses) {
  BodySettings settings;
  settings.gravity = Vec3::Zero();
  for (const Shape& shape : kShapes) {
    SCOPED_TRACE(shape.name);
    Body body = Body::create(shape.make(1), settings, at(Vec3(0.1, 0.32, 0), 0.3)).value();
    body.setAllVelocities(Vec3(1, -3, 0.5));
    const Vec3 n = Vec3(0.2, 1, -0.1).normalized();  // a tilted plane, hit off-centre
    double pushed = 0;
    for (int k = 0; k < 20; ++k) {
      const auto contacts = planeContacts(body, n, 0, reach(body), 0.3);
      const Vec3 before = body.linearMomentum();
      body.step(kDt, contacts);
      Vec3 impulse = Vec3::Zero();
      for (const Vec3& j : body.contactImpulses()) impulse += j;
      pushed = std::max(pushed, impulse.norm());
      EXPECT_LE((body.linearMomentum() - before - impulse).norm(), 1e-9 * std::max(1.0, before.norm()));
    }
    EXPECT_GT(pushed, 1.0);  // the plane did push
  }
}

// A box sliding at 2 m/s on a plane with friction μ stops after v²/(2μg) (0.41 m at μ = 0.5); without
// friction it keeps its speed.
TEST(Contacts, CoulombFrictionStopsASlideWhereMuGSays) {
  for (int rings : {1, 2}) {
    for (double mu : {0.0, 0.25, 0.5}) {
      SCOPED_TRACE("rings " + std::to_string(rings) + " mu " + std::to_string(mu));
      Body body = Body::create(cook(makeBox(Vec3(0.4, 0.2, 0.4), 0.1), rings), {}, at(Vec3(0, 0.1, 0))).value();
      for (int k = 0; k < 30; ++k) body.step(kDt, planeContacts(body, Vec3::UnitY(), 0, reach(body), mu));  // settle
      const double x0 = body.centreOfMass().x();
      body.setAllVelocities(Vec3(2, 0, 0));
      for (int k = 0; k < 90; ++k) body.step(kDt, planeContacts(body, Vec3::UnitY(), 0, reach(body), mu));
      const double travelled = body.centreOfMass().x() - x0;
      if (mu == 0) {
        EXPECT_NEAR(travelled, 2.0 * 90 * kDt, 0.01 * 3.0);
        EXPECT_NEAR(body.linearMomentum().x() / body.totalMass(), 2.0, 0.01);
      } else {
        const double expected = 4.0 / (2 * mu * 9.81);
        EXPECT_NEAR(travelled, expected, 0.15 * expected);
        EXPECT_LT(fastest(body), 5e-3);
      }
    }
  }
}

// A conveyor: a resting box on a plane whose surface moves at 1 m/s is carried along at that speed.
TEST(Contacts, FrictionFollowsAMovingSurface) {
  Body body = Body::create(cook(makeBox(Vec3(0.4, 0.2, 0.4), 0.1), 1), {}, at(Vec3(0, 0.1, 0))).value();
  const Vec3 belt(0, 0, 1);
  for (int k = 0; k < 120; ++k) body.step(kDt, planeContacts(body, Vec3::UnitY(), 0, reach(body), 0.8, belt));
  EXPECT_NEAR((body.linearMomentum() / body.totalMass() - belt).norm(), 0, 0.02);
}

// A landed body stays where it landed: the friction against its own squash and sag (uneven on makeBox's
// Kuhn tets and on 2-ring clusters, whose seeds follow the particle order) moves no centre of mass.
// Dropped 0.2 m or set down 1 mm above a plane: after 3 s the centre of mass has moved ≤ 1 mm along it
// and ≤ 0.1 mm over the last second; set down on a 10° slope (tan 10° < μ), the boxes hold (≤ 0.1 mm over
// the last second).
TEST(Contacts, LandedBodiesDoNotWalk) {
  const struct {
    const char* name;
    Result<TetMesh> (*mesh)();
  } bodies[] = {{"0.4 m makeBox cube", [] { return makeBox(Vec3(0.4, 0.4, 0.4), Eigen::Vector3i(4, 4, 4)); }},
                {"0.3 x 0.6 x 0.3 m box", [] { return makeBox(Vec3(0.3, 0.6, 0.3), Eigen::Vector3i(3, 6, 3)); }},
                {"lattice sphere r 0.25 m", [] { return makeSphere(0.25, 0.06); }}};
  for (const auto& b : bodies)
    for (int rings : {1, 2})
      for (double lift : {0.2, 0.001})
        for (double slope : {0.0, 10.0}) {
          if (slope > 0 && (lift > 0.1 || b.name[0] == 'l')) continue;  // set down; a sphere would roll
          SCOPED_TRACE(std::string(b.name) + ", " + std::to_string(rings) + " rings, lift " + std::to_string(lift) +
                       " m, slope " + std::to_string(slope) + " deg");
          const auto asset = cook(b.mesh(), rings);
          const Vec3 n = Eigen::AngleAxisd(slope * M_PI / 180, Vec3::UnitZ()) * Vec3::UnitY();
          Body body = Body::create(asset, {}, at(Vec3::Zero())).value();
          double low = 1e300;
          for (const Vec3& x : body.positions()) low = std::min(low, n.dot(x));
          body = Body::create(asset, {}, Eigen::Isometry3d(Eigen::AngleAxisd(slope * M_PI / 180, Vec3::UnitZ()) *
                                                             Eigen::Translation3d((lift - low) * Vec3::UnitY())))
                     .value();
          const Vec3 c0 = body.centreOfMass();
          Vec3 c2 = c0;
          for (int k = 0; k < 180; ++k) {
            if (k == 120) c2 = body.centreOfMass();
            body.step(kDt, planeContacts(body, n, 0, reach(body), 0.5, Vec3::Zero(), 0.01));
          }
          const Vec3 c = body.centreOfMass();
          const auto along = [&](const Vec3& d) { return (d - n.dot(d) * n).norm(); };
          // On the slope the body leans downhill as it sags (its feet held), then holds.
          if (slope == 0) {
            EXPECT_LE(along(c - c0), 1e-3);
          }
          EXPECT_LE(along(c - c2), 1e-4);
        }
}

// The friction's net never adds kinetic energy: a sphere spun in place, a sphere sliding with backspin and
// a box sliding, on a plane with friction; the kinetic energy never exceeds the launch's.
TEST(Contacts, FrictionNeverAddsKineticEnergy) {
  for (int rings : {1, 2}) {
    SCOPED_TRACE(rings);
    const auto sphere = cook(makeSphere(0.3, 0.1), rings);
    const auto box = cook(makeBox(Vec3(0.4, 0.2, 0.4), 0.1), rings);
    for (int launch = 0; launch < 3; ++launch) {
      Body body = Body::create(launch < 2 ? sphere : box, {}, at(Vec3::Zero())).value();
      body = Body::create(launch < 2 ? sphere : box, {}, at(Vec3(0, -lowest(body), 0))).value();
      for (int k = 0; k < 30; ++k) body.step(kDt, planeContacts(body, Vec3::UnitY(), 0, reach(body), 0.5));  // settle
      const Vec3 c = body.centreOfMass();
      for (int i = 0; i < body.particleCount(); ++i) {
        const Vec3 d = body.positions()[i] - c;
        const Vec3 spin = launch == 0 ? Vec3(0, 0, -10) : launch == 1 ? Vec3(0, 0, 10) : Vec3::Zero();
        body.setVelocity(i, (launch == 0 ? Vec3::Zero() : Vec3(2, 0, 0)) + spin.cross(d));
      }
      auto energy = [&] {
        double e = 0;
        for (int i = 0; i < body.particleCount(); ++i) e += 0.5 * body.masses()[i] * body.velocities()[i].squaredNorm();
        return e;
      };
      const double e0 = energy();
      double most = e0;
      for (int k = 0; k < 120; ++k) {
        body.step(kDt, planeContacts(body, Vec3::UnitY(), 0, reach(body), 0.5));
        most = std::max(most, energy());
      }
      EXPECT_LE(most, e0) << "launch " << launch;
      EXPECT_LT(energy(), 0.8 * e0) << "launch " << launch;  // friction did take some
    }
  }
}

TEST(Contacts, OrderOfTheContactsAndThreadCountChangeNoBit) {
  const auto asset = cook(makeSphere(0.3, 0.1), 2);
  auto run = [&](TaskSystem& tasks, bool shuffle) {
    Body body = Body::create(asset, {}, at(Vec3(0, 0.4, 0), 0.2)).value();
    body.setAllVelocities(Vec3(0.5, -4, 0));
    std::mt19937 rng(7);
    for (int k = 0; k < 40; ++k) {
      auto contacts = planeContacts(body, Vec3(0.1, 1, 0).normalized(), 0, reach(body), 0.6);
      if (shuffle) std::shuffle(contacts.begin(), contacts.end(), rng);
      body.step(kDt, contacts, tasks);
    }
    return body.stateHash();
  };
  ThreadPoolTaskSystem two(2), four(4);
  const std::uint64_t reference = run(serialTaskSystem(), false);
  EXPECT_EQ(run(serialTaskSystem(), true), reference);
  EXPECT_EQ(run(two, false), reference);
  EXPECT_EQ(run(four, true), reference);
}

TEST(Contacts, BadContactsAreIgnoredAndCounted) {
  const auto asset = cook(makeBox(Vec3(0.4, 0.2, 0.4), 0.1), 1);
  Body plain = Body::create(asset, {}, at(Vec3(0, 1, 0))).value();
  Body given = plain;
  const std::vector<ParticleContact> bad = {
      {-1, Vec3::Zero(), Vec3::UnitY(), Vec3::Zero(), 0.5},
      {plain.particleCount(), Vec3::Zero(), Vec3::UnitY(), Vec3::Zero(), 0.5},
      {0, Vec3(0, 2, 0), Vec3(0, 2, 0), Vec3::Zero(), 0.5},           // not unit
      {0, Vec3(0, NAN, 0), Vec3::UnitY(), Vec3::Zero(), 0.5},          // not finite
      {0, Vec3(0, 2, 0), Vec3::UnitY(), Vec3::Zero(), -1},             // negative friction
  };
  plain.step(kDt);
  given.step(kDt, bad);
  EXPECT_EQ(given.lastStepStats().contactsIgnored, 5);
  EXPECT_EQ(given.stateHash(), plain.stateHash());
  for (const Vec3& j : given.contactImpulses()) EXPECT_TRUE(j.isZero());
}

// A contact whose plane the particle never reaches changes nothing, bit for bit.
TEST(Contacts, ContactsNotReachedChangeNoBit) {
  const auto asset = cook(makeSphere(0.3, 0.1), 1);
  Body plain = Body::create(asset, {}, at(Vec3(0, 1, 0), 0.5)).value();
  plain.setAllVelocities(Vec3(0.3, 0.1, -0.2));
  Body given = plain;
  for (int k = 0; k < 10; ++k) {
    plain.step(kDt);
    given.step(kDt, planeContacts(given, Vec3::UnitY(), 0, 10.0, 0.5));  // the plane y = 0, far below
  }
  EXPECT_EQ(given.stateHash(), plain.stateHash());
}

}  // namespace
}  // namespace cleave
