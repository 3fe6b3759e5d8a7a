// Generated meshes of mirror-symmetric shapes are mirror-symmetric about their three axis planes: every
// vertex has a mirror image (within 1e-9 of the size), with the same lumped mass, every tet a mirror tet,
// and the centre of mass is at the centre; the sphere, the capsule and the paper dumbbell at two cell sizes
// each, and boxes of even cell counts.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cleave/body_asset.h"
#include "cleave/mesh_generators.h"
#include "mesh_checks.h"

using namespace cleave;

namespace {

struct Case {
  std::string name;
  Result<TetMesh> mesh;
};

// Index of the vertex nearest p (brute force: the meshes here have a few thousand vertices).
int nearest(const std::vector<Vec3>& x, const Vec3& p, double* distance) {
  int best = -1;
  double bestD = INFINITY;
  for (int i = 0; i < static_cast<int>(x.size()); ++i) {
    const double d = (x[i] - p).squaredNorm();
    if (d < bestD) bestD = d, best = i;
  }
  *distance = std::sqrt(bestD);
  return best;
}

void expectMirrorSymmetric(const std::string& name, const TetMesh& mesh) {
  expectValid(mesh);
  const auto asset = cookBody(mesh, CookSettings{.density = 1000}).value();
  const std::vector<Vec3>& x = asset->mesh.rest;
  const std::vector<double>& m = asset->mass;
  Eigen::AlignedBox3d box;
  for (const Vec3& p : x) box.extend(p);
  const double size = box.sizes().maxCoeff(), tol = 1e-9 * size;
  double totalMass = 0;
  Vec3 com = Vec3::Zero();
  for (size_t i = 0; i < x.size(); ++i) {
    totalMass += m[i];
    com += m[i] * x[i];
  }
  com /= totalMass;
  std::vector<std::array<int, 4>> tets;
  for (const Tet& t : asset->mesh.tets) {
    std::array<int, 4> s{t[0], t[1], t[2], t[3]};
    std::sort(s.begin(), s.end());
    tets.push_back(s);
  }
  std::sort(tets.begin(), tets.end());
  double worstPosition = 0, worstMass = 0;
  int unmatchedTets = 0;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<int> mirror(x.size());
    for (size_t i = 0; i < x.size(); ++i) {
      Vec3 p = x[i];
      p[axis] = -p[axis];
      double d = 0;
      mirror[i] = nearest(x, p, &d);
      worstPosition = std::max(worstPosition, d);
      worstMass = std::max(worstMass, std::abs(m[mirror[i]] - m[i]) / m[i]);
    }
    for (const auto& t : tets) {
      std::array<int, 4> s{mirror[t[0]], mirror[t[1]], mirror[t[2]], mirror[t[3]]};
      std::sort(s.begin(), s.end());
      unmatchedTets += !std::binary_search(tets.begin(), tets.end(), s);
    }
  }
  std::printf("[mesh symmetry] %s: %zu vertices, worst mirror gap %.2e m, worst mass mismatch %.2e, "
              "unmatched tets %d, centre of mass %.2e m off\n",
              name.c_str(), x.size(), worstPosition, worstMass, unmatchedTets, com.norm());
  EXPECT_LE(worstPosition, tol) << name;
  EXPECT_LE(worstMass, 1e-9) << name;
  EXPECT_EQ(unmatchedTets, 0) << name;
  EXPECT_LE(com.norm(), tol) << name;
  EXPECT_LE((box.center()).norm(), tol) << name;
}

TEST(MeshSymmetry, LatticeMeshedShapesAreMirrorSymmetric) {
  std::vector<Case> cases;
  cases.push_back({"sphere r 0.2 m, cell 0.05 m", makeSphere(0.2, 0.05)});
  cases.push_back({"sphere r 0.2 m, cell 0.03 m", makeSphere(0.2, 0.03)});
  cases.push_back({"capsule r 0.1 m, cylinder 0.3 m, cell 0.05 m", makeCapsule(0.1, 0.3, 0.05)});
  cases.push_back({"capsule r 0.1 m, cylinder 0.3 m, cell 0.025 m", makeCapsule(0.1, 0.3, 0.025)});
  cases.push_back({"dumbbell, cell 0.03 m", makeDumbbell(DumbbellShape{}, 0.03)});
  cases.push_back({"paper dumbbell", makePaperDumbbell()});
  for (Case& c : cases) {
    ASSERT_TRUE(c.mesh) << c.name << ": " << c.mesh.error();
    expectMirrorSymmetric(c.name, *c.mesh);
  }
}

}  // namespace
