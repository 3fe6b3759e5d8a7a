// Symmetric drops (issue 25, acceptance 4): a box dropped flat or upright onto static ground, in a world
// with enableMultipointContacts, ends with its turn about the vertical ≤ 0.1° and its centre's
// horizontal drift ≤ 1 mm at rest; without it Bullet builds a hull's manifold one point per substep, the
// first at one corner, and the same drop ends turned and shifted (the test shows that too, so it can
// fail). Two cubes and a 0.3 × 0.6 × 0.3 m box (even and odd cell counts), 1 and 2 rings, on a static
// plane and on a static box (whose faces the hull–plane algorithm takes as planes). gmsh spheres and capsules (two sizes each), either pole down, 1 and 2
// rings, on a static plane: their proxy hulls land on one vertex. Lattice spheres and capsules
// (makeSphere, makeCapsule; two sizes each), a pole down or turned 90° (a capsule standing or lying), 1
// and 2 rings, on a static plane. gmsh capsules (three sizes) and spheres (two coarsenesses) dropped onto
// the hull face nearest their centre of mass, 1 and 2 rings, on a static plane and on a static box, and
// so the bunny: they land on that face and stay on it. SymmetricDrop runs the proxy coupling (particleContacts
// off), whose hull–plane manifolds it tests.
// SymmetricDropAtParticles: the same drops with BulletCouplingSettings::particleContacts (issue 23): no
// drift beyond 1 mm and no creep after 2 s for all; no turn beyond 0.1° for the boxes and lattice bodies.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <LinearMath/btConvexHullComputer.h>

#include "bunny_mesh.h"
#include "cleave/mesh_io.h"
#include "cleave/rotation.h"
#include "plugin_test_world.h"

namespace cleave::bullet::test {
namespace {

struct Landing {
  double drift = 0;  // m: the centre of mass's horizontal displacement
  double yaw = 0;    // rad: the best-fit rotation's turn about the vertical
  double tilt = 0;   // rad: the best-fit rotation's tilt of the vertical (a roll onto another face)
  double creep = 0;  // m: the centre of mass's horizontal displacement over the last second
};

// Which coupling the drops run: the proxies (issue 25's hull–plane manifolds) or contacts at the particles.
enum class Coupling { Proxies, Particles };

// A mesh turned by `turn`, at rest with its lowest point 0.2 m above the ground; 3 s of 1/60 s steps.
Landing drop(const TetMesh& mesh, const Quat& turn, int rings, bool plane, bool multipoint,
             Coupling coupling = Coupling::Proxies) {
  TestWorld w;
  if (multipoint) EXPECT_TRUE(enableMultipointContacts(*w.world));
  if (plane) {
    w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0));
  } else {
    w.addRigid(w.own(std::make_unique<btBoxShape>(btVector3(20, 0.5f, 20))), 0, btVector3(0, -0.5f, 0));
  }
  auto asset = cookBody(mesh, CookSettings{.density = 1000, .rings = rings}).value();
  double minY = 1e300;
  for (const Vec3& x : asset->mesh.rest) minY = std::min(minY, (turn * x).y());
  const btTransform t(btQuaternion(btScalar(turn.x()), btScalar(turn.y()), btScalar(turn.z()), btScalar(turn.w())),
                      btVector3(0, btScalar(0.2 - minY), 0));
  BulletCouplingSettings settings;
  settings.particleContacts = coupling == Coupling::Particles;
  auto body = std::move(FractureBody::create(asset, BodySettings{}, settings, t)).value();
  body->addToWorld(w.world.get());
  const Vec3 c0 = body->body().centreOfMass();
  Vec3 c2 = c0;
  for (int k = 0; k < 180; ++k) {
    if (k == 120) c2 = body->body().centreOfMass();  // at 2 s
    w.world->stepSimulation(btScalar(1.0 / 60), 0);
  }
  const Vec3 c = body->body().centreOfMass();
  const std::span<const double> m = body->body().masses();
  const std::span<const Vec3> x = body->body().positions();
  Mat3 apq = Mat3::Zero();  // Σ m (x − c)(x⁰ − c⁰)ᵀ against the placed rest shape
  for (int i = 0; i < body->particleCount(); ++i)
    apq += m[i] * (x[i] - c) * (turn * asset->mesh.rest[i] + Vec3(0, 0.2 - minY, 0) - c0).transpose();
  const Mat3 R = rotationBySvd(apq);
  return {std::hypot(c.x() - c0.x(), c.z() - c0.z()), std::atan2(R(0, 2) - R(2, 0), R(0, 0) + R(2, 2)),
          std::acos(std::clamp(R(1, 1), -1.0, 1.0)), std::hypot(c.x() - c2.x(), c.z() - c2.z())};
}

// A box of `size` (m, `cells` per axis) standing on its y face, or turned 90° about z onto its x face.
Landing dropBox(const Vec3& size, const Eigen::Vector3i& cells, int rings, bool upright, bool plane, bool multipoint,
                Coupling coupling = Coupling::Proxies) {
  const Quat turn = upright ? Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ())) : Quat::Identity();
  return drop(makeBox(size, cells).value(), turn, rings, plane, multipoint, coupling);
}

struct BoxCase {
  const char* name;
  Vec3 size;
  Eigen::Vector3i cells;
};
const BoxCase kBoxes[] = {
    {"0.4 m cube", Vec3(0.4, 0.4, 0.4), Eigen::Vector3i(4, 4, 4)},
    {"0.6 m cube, 6 cells", Vec3(0.6, 0.6, 0.6), Eigen::Vector3i(6, 6, 6)},
    {"0.3 x 0.6 x 0.3 m box, 4 x 8 x 4 cells", Vec3(0.3, 0.6, 0.3), Eigen::Vector3i(4, 8, 4)},
    {"0.3 x 0.6 x 0.3 m box, 3 x 6 x 3 cells", Vec3(0.3, 0.6, 0.3), Eigen::Vector3i(3, 6, 3)}};

// The bounds a landing is held to: drift and turn, and at the particles no creep after 2 s either (0.1 mm
// over the last second). `turn`: false where the particles' landing turns the body (printed, not held yet:
// the gmsh meshes and the bunny turn 0.1–0.5° on impact, docs/coupling.md).
void expectStill(const Landing& l, const std::string& where, Coupling coupling, bool turn = true) {
  std::printf("[symmetric drop] %s%s: drift %.2e m, yaw %.2e deg, tilt %.2e deg, creep %.2e m\n",
              coupling == Coupling::Particles ? "particles, " : "", where.c_str(), l.drift, l.yaw * 180 / M_PI,
              l.tilt * 180 / M_PI, l.creep);
  EXPECT_LE(l.drift, 1e-3) << where;
  if (turn) EXPECT_LE(std::abs(l.yaw), 0.1 * M_PI / 180) << where;
  if (coupling == Coupling::Particles) EXPECT_LE(l.creep, 1e-4) << where;
}

void boxesLandStill(Coupling coupling) {
  for (const BoxCase& b : kBoxes)
    for (int rings : {1, 2})
      for (bool upright : {false, true})
        for (bool plane : {true, false}) {
          const Landing l = dropBox(b.size, b.cells, rings, upright, plane, true, coupling);
          const std::string where = std::string(b.name) + ", " + std::to_string(rings) + "-ring, on its " +
                                    (upright ? "x" : "y") + " face onto a static " + (plane ? "plane" : "box");
          expectStill(l, where, coupling);
        }
}

TEST(SymmetricDrop, BoxesLandWithoutTurningOrDrifting) { boxesLandStill(Coupling::Proxies); }
TEST(SymmetricDropAtParticles, BoxesLandWithoutTurningOrDrifting) { boxesLandStill(Coupling::Particles); }

// A mesh made by the real gmsh from `geo` (OpenCASCADE geometry) at `cell` m, or an error when gmsh is
// missing or fails.
Result<TetMesh> gmshMesh(const std::string& geo, double cell) {
  if (std::system("command -v gmsh > /dev/null 2>&1") != 0) return Error{"gmsh is not installed"};
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("cleave_test_symmetric_drop_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream((dir / "shape.geo").string()) << "SetFactory(\"OpenCASCADE\");\n" << geo << "Mesh.CharacteristicLengthMax = "
                                                 << cell << ";\nMesh.CharacteristicLengthMin = " << cell << ";\n";
  const std::string cmd = "cd '" + dir.string() + "' && gmsh -3 -format msh41 -o shape.msh shape.geo > gmsh.log 2>&1";
  Result<TetMesh> mesh = std::system(cmd.c_str()) == 0 ? readTetMeshFile((dir / "shape.msh").string())
                                                       : Result<TetMesh>(Error{"gmsh failed, see " + dir.string()});
  if (mesh) fs::remove_all(dir);
  return mesh;
}

// OpenCASCADE puts a mesh vertex at each pole of a sphere about z, so these meshes rest on one vertex
// with either pole down (a capsule along z standing on either end). They are not mirror-symmetric: the
// lumped centre of mass is a little off the pole's vertical, which the default rolling friction holds.
struct RoundCase {
  const char* name;
  std::string geo;
  double cell;  // m
};
const RoundCase kRounds[] = {
    {"sphere r 0.25 m, 0.05 m cells", "Sphere(1) = {0, 0, 0, 0.25};\n", 0.05},
    {"sphere r 0.3 m, 0.05 m cells", "Sphere(1) = {0, 0, 0, 0.3};\n", 0.05},
    {"capsule r 0.05 m, 0.3 m cylinder, 0.025 m cells",
     "Cylinder(1) = {0, 0, -0.15, 0, 0, 0.3, 0.05};\nSphere(2) = {0, 0, -0.15, 0.05};\nSphere(3) = {0, 0, 0.15, 0.05};\n"
     "BooleanUnion{ Volume{1}; Delete; }{ Volume{2, 3}; Delete; }\n",
     0.025},
    {"capsule r 0.1 m, 0.3 m cylinder, 0.04 m cells",
     "Cylinder(1) = {0, 0, -0.15, 0, 0, 0.3, 0.1};\nSphere(2) = {0, 0, -0.15, 0.1};\nSphere(3) = {0, 0, 0.15, 0.1};\n"
     "BooleanUnion{ Volume{1}; Delete; }{ Volume{2, 3}; Delete; }\n",
     0.04}};

// At the particles a capsule standing on its pole topples, as a rigid one balanced there would (the
// proxies' hull–plane contacts hold it at its centre of mass's foot): there, the spheres only.
void gmshRoundsLandOnAPole(Coupling coupling) {
  for (const RoundCase& r : kRounds) {
    if (coupling == Coupling::Particles && std::string(r.name).starts_with("capsule")) continue;
    const Result<TetMesh> mesh = gmshMesh(r.geo, r.cell);
    if (!mesh && mesh.error() == "gmsh is not installed") GTEST_SKIP() << "gmsh is not installed (scripts/setup installs it)";
    ASSERT_TRUE(mesh) << r.name << ": " << mesh.error();
    for (int rings : {1, 2})
      for (double turn : {M_PI / 2, -M_PI / 2}) {  // either pole down
        const Landing l = drop(mesh.value(), Quat(Eigen::AngleAxisd(turn, Vec3::UnitX())), rings, true, true, coupling);
        const std::string where = std::string(r.name) + ", " + std::to_string(rings) + "-ring, " +
                                  (turn > 0 ? "one pole" : "the other pole") + " down";
        expectStill(l, where, coupling, coupling == Coupling::Proxies);
      }
  }
}

TEST(SymmetricDrop, GmshSpheresAndCapsulesLandOnAPoleWithoutRollingOrTurning) { gmshRoundsLandOnAPole(Coupling::Proxies); }
TEST(SymmetricDropAtParticles, GmshSpheresAndCapsulesLandOnAPoleWithoutRollingOrTurning) {
  gmshRoundsLandOnAPole(Coupling::Particles);
}

// The turn that lays a mesh on the face of its particles' convex hull nearest their (lumped) centre of
// mass: a convex polyhedron's nearest face always holds the foot of its centre of mass inside it, so it
// rests there (docs/limits.md).
Quat onNearestFace(const TetMesh& mesh) {
  const auto asset = cookBody(mesh, CookSettings{.density = 1000}).value();
  const std::vector<Vec3>& x = asset->mesh.rest;
  Vec3 c = Vec3::Zero();
  double m = 0;
  for (std::size_t i = 0; i < x.size(); ++i) c += asset->mass[i] * x[i], m += asset->mass[i];
  c /= m;
  std::vector<double> coords;
  for (const Vec3& p : x) coords.insert(coords.end(), {p.x(), p.y(), p.z()});
  btConvexHullComputer hull;
  hull.compute(coords.data(), int(3 * sizeof(double)), int(x.size()), 0, 0);
  double nearest = 1e300;
  Vec3 normal = -Vec3::UnitY();
  for (int f = 0; f < hull.faces.size(); ++f) {
    std::vector<Vec3> corners;
    const btConvexHullComputer::Edge* e = &hull.edges[hull.faces[f]];
    const btConvexHullComputer::Edge* first = e;
    do {
      corners.push_back(x[std::size_t(hull.original_vertex_index[e->getSourceVertex()])]);
      e = e->getNextEdgeOfFace();
    } while (e != first);
    Vec3 n = Vec3::Zero();  // Newell's normal, outward for the hull's counter-clockwise faces
    for (std::size_t k = 0; k < corners.size(); ++k) n += corners[k].cross(corners[(k + 1) % corners.size()]);
    n.normalize();
    const double distance = n.dot(corners[0] - c);
    if (distance >= nearest) continue;
    nearest = distance;
    normal = n;
  }
  return Quat::FromTwoVectors(normal, -Vec3::UnitY());
}

// gmsh capsules (the two above and one more) and spheres of two coarsenesses, on their nearest face: a
// lying capsule's or a sphere's proxy hull lands on a narrow face, where Bullet's solver alone shares
// the weight unevenly between the corners (a torque every substep) and its four-point cache can drop the
// corner the rest needs; the hull–plane algorithm holds them at their centre of mass's foot.
const RoundCase kFaceRests[] = {
    kRounds[2], kRounds[3],
    {"capsule r 0.07 m, 0.2 m cylinder, 0.03 m cells",
     "Cylinder(1) = {0, 0, -0.1, 0, 0, 0.2, 0.07};\nSphere(2) = {0, 0, -0.1, 0.07};\nSphere(3) = {0, 0, 0.1, 0.07};\n"
     "BooleanUnion{ Volume{1}; Delete; }{ Volume{2, 3}; Delete; }\n",
     0.03},
    {"sphere r 0.3 m, 0.075 m cells", "Sphere(1) = {0, 0, 0, 0.3};\n", 0.075},
    kRounds[1]};

// Dropped onto its nearest face on a static plane and a static box, 1 and 2 rings: it stays on that face.
void landsOnItsNearestFace(const char* name, const TetMesh& mesh, Coupling coupling) {
  const Quat turn = onNearestFace(mesh);
  for (int rings : {1, 2})
    for (bool plane : {true, false}) {
      const Landing l = drop(mesh, turn, rings, plane, true, coupling);
      const std::string where = std::string(name) + ", " + std::to_string(rings) + "-ring, on its nearest face onto a " +
                                (plane ? "static plane" : "static box");
      expectStill(l, where, coupling, coupling == Coupling::Proxies);
      // Still on that face (at the particles the body sags, and its best fit leans with the sag).
      if (coupling == Coupling::Proxies) EXPECT_LE(l.tilt, 0.1 * M_PI / 180) << where;
    }
}

void gmshRoundsLandOnTheirNearestFace(Coupling coupling) {
  for (const RoundCase& r : kFaceRests) {
    const Result<TetMesh> mesh = gmshMesh(r.geo, r.cell);
    if (!mesh && mesh.error() == "gmsh is not installed") GTEST_SKIP() << "gmsh is not installed (scripts/setup installs it)";
    ASSERT_TRUE(mesh) << r.name << ": " << mesh.error();
    landsOnItsNearestFace(r.name, mesh.value(), coupling);
  }
}

TEST(SymmetricDrop, GmshCapsulesAndSpheresLandOnTheirNearestFaceAndStay) { gmshRoundsLandOnTheirNearestFace(Coupling::Proxies); }
TEST(SymmetricDropAtParticles, GmshCapsulesAndSpheresLandOnTheirNearestFaceAndStay) {
  gmshRoundsLandOnTheirNearestFace(Coupling::Particles);
}

// The bunny (the bunny_ears scene's, 0.48 m tall, ~900 vertices): no symmetry at all.
TEST(SymmetricDrop, TheBunnyLandsOnItsNearestFaceAndStays) {
  const Result<TetMesh> mesh = tetrahedralisedBunny(0.48, 900);
  ASSERT_TRUE(mesh) << mesh.error();
  landsOnItsNearestFace("bunny 0.48 m, ~900 vertices", mesh.value(), Coupling::Proxies);
}
TEST(SymmetricDropAtParticles, TheBunnyLandsOnItsNearestFaceAndStays) {
  const Result<TetMesh> mesh = tetrahedralisedBunny(0.48, 900);
  ASSERT_TRUE(mesh) << mesh.error();
  landsOnItsNearestFace("bunny 0.48 m, ~900 vertices", mesh.value(), Coupling::Particles);
}

// Lattice spheres and capsules (makeSphere, makeCapsule): the mesher's sweeps are order-independent, so
// these meshes are mirror-symmetric about the axis planes through their centre and a sphere's pole vertex
// (or a lying capsule's bottom line of vertices) sits straight below its centre of mass.
struct LatticeRound {
  const char* name;
  double radius, cylinder, cell;  // m; cylinder 0: a sphere
};
const LatticeRound kLatticeRounds[] = {{"lattice sphere r 0.3 m, 0.1 m cells", 0.3, 0, 0.1},
                                       {"lattice sphere r 0.25 m, 0.06 m cells", 0.25, 0, 0.06},
                                       {"lattice capsule r 0.05 m, 0.3 m cylinder, 0.03 m cells", 0.05, 0.3, 0.03},
                                       {"lattice capsule r 0.1 m, 0.3 m cylinder, 0.05 m cells", 0.1, 0.3, 0.05}};

void latticeRoundsLandStill(Coupling coupling) {
  for (const LatticeRound& r : kLatticeRounds) {
    const Result<TetMesh> mesh = r.cylinder > 0 ? makeCapsule(r.radius, r.cylinder, r.cell) : makeSphere(r.radius, r.cell);
    ASSERT_TRUE(mesh) << r.name << ": " << mesh.error();
    for (int rings : {1, 2})
      for (bool turned : {false, true}) {  // a pole down (a capsule standing), or turned 90° about z (lying)
        const Quat turn = turned ? Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ())) : Quat::Identity();
        const Landing l = drop(mesh.value(), turn, rings, true, true, coupling);
        const std::string where = std::string(r.name) + ", " + std::to_string(rings) + "-ring, " +
                                  (turned ? (r.cylinder > 0 ? "lying" : "turned 90 deg") : r.cylinder > 0 ? "standing" : "pole down");
        expectStill(l, where, coupling);
      }
  }
}

TEST(SymmetricDrop, LatticeSpheresAndCapsulesLandWithoutRollingOrTurning) { latticeRoundsLandStill(Coupling::Proxies); }
TEST(SymmetricDropAtParticles, LatticeSpheresAndCapsulesLandWithoutRollingOrTurning) {
  latticeRoundsLandStill(Coupling::Particles);
}

// Why the world needs it: with Bullet's default one-point-per-substep manifolds the same drop turns.
TEST(SymmetricDrop, OnePointManifoldsBreakTheSymmetry) {
  const Landing l = dropBox(kBoxes[0].size, kBoxes[0].cells, 1, false, true, false);
  std::printf("[symmetric drop] default manifolds, cube flat onto a plane: drift %.2e m, yaw %.2e deg\n", l.drift,
              l.yaw * 180 / M_PI);
  EXPECT_GT(l.drift + std::abs(l.yaw), 1e-3);
}

}  // namespace
}  // namespace cleave::bullet::test
