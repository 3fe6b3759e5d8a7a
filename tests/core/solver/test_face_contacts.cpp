// Face contacts (ParticleContact::face: a surface triangle's point held out, the push shared by its three
// particles): the point ends on the plane with each particle moved by weight/mass, a movable obstacle gives
// way by the rest, momentum changes by exactly the reported impulses, the threads change no bit, and bad
// faces are refused and counted.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "cleave/thread_pool.h"

namespace cleave {
namespace {

constexpr double kDt = 1.0 / 60;

std::shared_ptr<const BodyAsset> box(int rings) {
  return cookBody(makeBox(Vec3(0.6, 0.4, 0.5), 0.1).value(), CookSettings{.density = 1000, .rings = rings}).value();
}

Eigen::Isometry3d at(const Vec3& t) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = t;
  return pose;
}

// Its boundary triangles whose three particles are within `band` of the lowest particle (the bottom).
std::vector<Tri> bottomFaces(const Body& body, double band) {
  double low = 1e300;
  for (const Vec3& x : body.positions()) low = std::min(low, x.y());
  std::vector<Tri> out;
  for (const Tri& f : body.asset().mesh.boundaryFaces)
    if (std::all_of(f.begin(), f.end(), [&](int i) { return body.positions()[i].y() < low + band; })) out.push_back(f);
  return out;
}

// One face contact per triangle with the plane y = height (normal up) at the weights given.
std::vector<ParticleContact> faceContacts(const std::vector<Tri>& faces, double height, const Vec3& weights,
                                          double inverseMass = 0) {
  std::vector<ParticleContact> out;
  for (std::size_t f = 0; f < faces.size(); ++f)
    for (int j = 0; j < 3; ++j) {
      ParticleContact c;
      c.particle = faces[f][std::size_t(j)];
      c.point = Vec3(0, height, 0);
      c.normal = Vec3::UnitY();
      c.friction = 0;
      c.obstacleInverseMass = inverseMass;
      c.face = int(f);
      c.weight = weights[j];
      out.push_back(c);
    }
  return out;
}

// One pass, no goals, no gravity: a box falling at 2 m/s onto a plane one face meets within the step. The
// face's point Σ b·p ends on the plane, each particle moved by b/m of the one push λ; with a movable
// obstacle of inverse mass w the point stops short by w·λ (the obstacle's give), exactly.
TEST(FaceContacts, PointIsHeldOutAndThePushSharedByWeightOverMass) {
  const Vec3 weights(0.5, 0.3, 0.2);
  for (const double w : {0.0, 0.01, 0.1}) {
    SCOPED_TRACE(w);
    BodySettings settings;
    settings.gravity = Vec3::Zero();
    settings.iterations = 1;
    settings.stiffness = 0;
    Body body = Body::create(box(1), settings, at(Vec3(0, 0.2, 0))).value();
    body.setAllVelocities(Vec3(0, -2, 0));
    const std::vector<Tri> faces = {bottomFaces(body, 1e-9).front()};
    const double height = body.positions()[faces[0][0]].y() - 0.01;  // 2.3 cm into the plane at the step's end
    const auto contacts = faceContacts(faces, height, weights, w);
    const auto m = body.masses();
    double depth = 0;
    for (int j = 0; j < 3; ++j) depth += weights[j] * (height - (body.positions()[faces[0][j]].y() - 2 * kDt));
    body.step(kDt, contacts);
    EXPECT_EQ(body.lastStepStats().contactsIgnored, 0);
    double lambda = -1, point = 0;  // the one push (kg·m), and how far the face's point moved
    for (int j = 0; j < 3; ++j) {
      const double moved = body.contactImpulses()[std::size_t(j)].y() * kDt / m[faces[0][j]];
      const double push = moved * m[faces[0][j]] / weights[j];
      if (lambda < 0) lambda = push;
      EXPECT_NEAR(push, lambda, 1e-12 * lambda);  // every particle moved by b/m of the same λ
      point += weights[j] * moved;
    }
    EXPECT_GT(lambda, 0);
    EXPECT_NEAR(point + w * lambda, depth, 1e-12);  // the point's move plus the obstacle's give cover the depth
  }
}

// A face with held vertices (pinned, zero inverse mass) against a movable obstacle: the free vertices move
// by b/m of λ and the held ones do not, and each vertex reports b·λ/h, so the point's move plus the
// obstacle's give w·λ cover the depth; with all three held the obstacle gives way by all of it. Against an
// immovable obstacle a face of three held vertices is not pushed.
TEST(FaceContacts, HeldVerticesLeaveThePushToTheOthersAndTheObstacle) {
  const Vec3 weights(0.5, 0.3, 0.2);
  for (const int heldCount : {1, 2, 3})
    for (const double w : {0.0, 0.01, 0.1}) {
      SCOPED_TRACE(testing::Message() << heldCount << " held, w " << w);
      BodySettings settings;
      settings.gravity = Vec3::Zero();
      settings.iterations = 1;
      settings.stiffness = 0;
      Body body = Body::create(box(1), settings, at(Vec3(0, 0.2, 0))).value();
      const std::vector<Tri> faces = {bottomFaces(body, 1e-9).front()};
      for (int j = 0; j < heldCount; ++j) ASSERT_TRUE(body.pin(faces[0][std::size_t(j)]));
      const double height = body.positions()[faces[0][0]].y() + 0.01;  // 1 cm into the plane
      const auto contacts = faceContacts(faces, height, weights, w);
      const auto m = body.masses();
      std::vector<Vec3> before;
      for (int i : faces[0]) before.push_back(body.positions()[i]);
      body.step(kDt, contacts);
      EXPECT_EQ(body.lastStepStats().contactsIgnored, 0);
      double inverse = w;
      for (int j = heldCount; j < 3; ++j) inverse += weights[j] * weights[j] / m[faces[0][j]];
      if (!(inverse > 0)) {
        for (const Vec3& j : body.contactImpulses()) EXPECT_TRUE(j.isZero());
        continue;
      }
      const double lambda = 0.01 / inverse;
      double point = 0;
      for (int j = 0; j < 3; ++j) {
        const int i = faces[0][std::size_t(j)];
        EXPECT_NEAR(body.contactImpulses()[std::size_t(j)].y() * kDt, weights[j] * lambda, 1e-12 * lambda);
        const double moved = body.positions()[i].y() - before[std::size_t(j)].y();
        if (j < heldCount) EXPECT_EQ(moved, 0.0) << "held vertex " << i << " moved";
        else EXPECT_NEAR(moved, weights[j] / m[i] * lambda, 1e-12);
        point += weights[j] * moved;
      }
      EXPECT_NEAR(point + w * lambda, 0.01, 1e-12);
    }
}

// A body thrown down on a plane held only at its bottom triangles' centroids: each step's change of linear
// momentum equals the sum of the impulses the contacts report and gravity's, and no centroid ends below the plane by
// more than the passes leave (1 mm). 1 and 2 rings.
TEST(FaceContacts, MomentumChangesByTheReportedImpulses) {
  for (const int rings : {1, 2}) {
    SCOPED_TRACE(rings);
    BodySettings settings;
    Body body = Body::create(box(rings), settings, at(Vec3(0, 0.25, 0))).value();
    body.setAllVelocities(Vec3(0.3, -3, 0));
    const std::vector<Tri> faces = bottomFaces(body, 1e-9);
    ASSERT_GT(faces.size(), 10u);
    double pushed = 0, deepest = 0;
    for (int k = 0; k < 40; ++k) {
      const Vec3 before = body.linearMomentum();
      body.step(kDt, faceContacts(faces, 0, Vec3::Constant(1.0 / 3)));
      Vec3 impulse = Vec3::Zero();
      for (const Vec3& j : body.contactImpulses()) impulse += j;
      pushed = std::max(pushed, impulse.norm());
      const Vec3 weight = body.totalMass() * settings.gravity * kDt;
      EXPECT_LE((body.linearMomentum() - before - impulse - weight).norm(), 1e-9 * std::max(1.0, before.norm()));
      for (const Tri& f : faces) {
        double y = 0;
        for (int i : f) y += body.positions()[i].y() / 3;
        deepest = std::max(deepest, -y);
      }
    }
    EXPECT_GT(pushed, 1.0);
    EXPECT_LT(deepest, 1e-3);
  }
}

TEST(FaceContacts, ThreadCountChangesNoBit) {
  const auto asset = box(2);
  auto run = [&](TaskSystem& tasks) {
    Body body = Body::create(asset, {}, at(Vec3(0, 0.25, 0))).value();
    body.setAllVelocities(Vec3(0.5, -4, 0.2));
    const std::vector<Tri> faces = bottomFaces(body, 1e-9);
    for (int k = 0; k < 30; ++k) body.step(kDt, faceContacts(faces, 0, Vec3(0.2, 0.3, 0.5), 1e-3), tasks);
    return body.stateHash();
  };
  ThreadPoolTaskSystem two(2), four(4);
  const std::uint64_t reference = run(serialTaskSystem());
  EXPECT_EQ(run(two), reference);
  EXPECT_EQ(run(four), reference);
}

// Refused, all three counted, the state as without them: weights not summing to 1, a weight outside
// [0, 1], a repeated particle, a face of two contacts, one bad contact among the three.
TEST(FaceContacts, BadFacesAreRefusedAndCounted) {
  Body plain = Body::create(box(1), {}, at(Vec3(0, 0.1, 0))).value();
  const std::vector<Tri> faces = {bottomFaces(plain, 1e-9).front()};
  auto bad = [&](auto edit) {
    auto c = faceContacts(faces, 0.5, Vec3::Constant(1.0 / 3));  // a plane well above: it would push
    edit(c);
    Body given = plain;
    given.step(kDt, c);
    return given;
  };
  Body reference = plain;
  reference.step(kDt);
  const Body cases[] = {
      bad([](auto& c) { c[0].weight = 0.5; }),
      bad([](auto& c) { c[0].weight = 1.5, c[1].weight = -0.25, c[2].weight = -0.25; }),
      bad([](auto& c) { c[1].particle = c[0].particle; }),
      bad([](auto& c) { c.pop_back(); }),
      bad([](auto& c) { c[2].normal = Vec3(0, 2, 0); }),
  };
  const int expected[] = {3, 3, 3, 2, 3};
  for (int k = 0; k < 5; ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(cases[k].lastStepStats().contactsIgnored, expected[k]);
    EXPECT_EQ(cases[k].stateHash(), reference.stateHash());
  }
}

}  // namespace
}  // namespace cleave
