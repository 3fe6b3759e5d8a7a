// Standing walls at the particles (issue 23): a soft slab set down on its narrow edge, 1 cm above a static
// plane, with BulletCouplingSettings::particleContacts, stays up and does not walk: after 3 s its
// best-fit tilt is under 0.5°, its centre of mass has moved under 0.1 mm sideways and under 0.01 mm over
// the last second, and the brittle ball_wall wall has not cracked. Lattice slabs of three proportions (even
// and odd cell counts across), 1 and 2 rings, and a gmsh slab made at test time (two cell sizes). With
// makeBox's old split (one cube diagonal for every cube) every lattice slab toppled; without the friction
// balance (balanceFriction) the slabs walk 0.2–2.5 mm.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "cleave/mesh_io.h"
#include "cleave/rotation.h"
#include "plugin_test_world.h"

namespace cleave::bullet::test {
namespace {

struct Standing {
  double tilt = 0;   // rad: the best-fit rotation's tilt of the vertical
  double drift = 0;  // m: the centre of mass's horizontal displacement
  double creep = 0;  // m: the same over the last second
  int events = 0;    // fracture events
};

// `mesh` (centred at the origin, its long side along x, height along y) set down 1 cm above a static plane,
// the ball_wall scene's wall settings (density 500, friction 0.8 both sides, 10 passes, brittle, two 1/120 s
// substeps a frame), 3 s.
Standing standUp(const TetMesh& mesh, int rings) {
  TestWorld w;
  w.addRigid(w.own(std::make_unique<btStaticPlaneShape>(btVector3(0, 1, 0), 0)), 0, btVector3(0, 0, 0), 0, 0.8f);
  auto asset = cookBody(mesh, CookSettings{.density = 500, .rings = rings}).value();
  double minY = 1e300;
  for (const Vec3& x : asset->mesh.rest) minY = std::min(minY, x.y());
  BulletCouplingSettings coupling;
  coupling.particleContacts = true;
  coupling.friction = 0.8;
  auto body = makeBody(asset, btVector3(0, btScalar(0.01 - minY), 0), brittleWallSettings(), coupling);
  body->addToWorld(w.world.get());
  const Vec3 c0 = body->body().centreOfMass();
  Vec3 c2 = c0;
  Standing s;
  for (int frame = 0; frame < 180; ++frame) {
    if (frame == 120) c2 = body->body().centreOfMass();
    w.world->stepSimulation(btScalar(1.0 / 60), 2, btScalar(1.0 / 120));
    s.events += static_cast<int>(body->fractureEvents().size());
    body->clearFractureEvents();
  }
  const Vec3 c = body->body().centreOfMass();
  const std::span<const double> m = body->body().masses();
  const std::span<const Vec3> x = body->body().positions();
  const Vec3 restCentre = c0 - Vec3(0, 0.01 - minY, 0);
  Mat3 apq = Mat3::Zero();
  for (int i = 0; i < body->particleCount(); ++i) apq += m[i] * (x[i] - c) * (asset->mesh.rest[i] - restCentre).transpose();
  s.tilt = std::acos(std::clamp(rotationBySvd(apq)(1, 1), -1.0, 1.0));
  s.drift = std::hypot(c.x() - c0.x(), c.z() - c0.z());
  s.creep = std::hypot(c.x() - c2.x(), c.z() - c2.z());
  return s;
}

void expectStanding(const Standing& s, const std::string& where) {
  std::printf("[standing wall] %s: tilt %.3f deg, drift %.2e m, creep %.2e m, %d fracture events\n", where.c_str(),
              s.tilt * 180 / M_PI, s.drift, s.creep, s.events);
  EXPECT_LT(s.tilt, 0.5 * M_PI / 180) << where;
  EXPECT_LT(s.drift, 1e-4) << where;
  EXPECT_LT(s.creep, 1e-5) << where;
}

TEST(StandingWalls, LatticeSlabsStandOnTheirEdgeAndDoNotWalk) {
  struct Slab {
    const char* name;
    Vec3 size;
    double cell;
  };
  const Slab slabs[] = {{"ball_wall wall 2 x 1.5 x 0.2 m, 0.1 m cells", Vec3(2.0, 1.5, 0.2), 0.1},
                        {"1 x 1.2 x 0.3 m, 0.1 m cells (3 across)", Vec3(1.0, 1.2, 0.3), 0.1},
                        {"0.6 x 1 x 0.15 m, 0.05 m cells", Vec3(0.6, 1.0, 0.15), 0.05}};
  for (const Slab& b : slabs)
    for (int rings : {1, 2}) {
      const Standing s = standUp(makeBox(b.size, b.cell).value(), rings);
      const std::string where = std::string(b.name) + ", " + std::to_string(rings) + "-ring";
      expectStanding(s, where);
      if (b.size.x() == 2.0) EXPECT_EQ(s.events, 0) << where << ": the wall cracked at rest";
    }
}

TEST(StandingWalls, AGmshSlabStandsOnItsEdgeAndDoesNotWalk) {
  if (std::system("command -v gmsh > /dev/null 2>&1") != 0) GTEST_SKIP() << "gmsh is not installed (scripts/setup installs it)";
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("cleave_test_standing_walls_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  for (double cell : {0.1, 0.07}) {
    std::ofstream((dir / "slab.geo").string()) << "SetFactory(\"OpenCASCADE\");\nBox(1) = {-1, -0.75, -0.1, 2, 1.5, 0.2};\n"
                                               << "Mesh.CharacteristicLengthMax = " << cell
                                               << ";\nMesh.CharacteristicLengthMin = " << cell << ";\n";
    const std::string cmd = "cd '" + dir.string() + "' && gmsh -3 -format msh41 -o slab.msh slab.geo > gmsh.log 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << "gmsh failed, see " << dir;
    const Result<TetMesh> mesh = readTetMeshFile((dir / "slab.msh").string());
    ASSERT_TRUE(mesh) << mesh.error();
    for (int rings : {1, 2})
      expectStanding(standUp(mesh.value(), rings),
                     "gmsh slab 2 x 1.5 x 0.2 m, " + std::to_string(cell) + " m cells, " + std::to_string(rings) + "-ring");
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cleave::bullet::test
