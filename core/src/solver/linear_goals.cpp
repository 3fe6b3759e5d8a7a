#include "linear_goals.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "rotation_batch.h"

namespace cleave {

namespace {
// Largest ‖F/∛det F − R‖ (Frobenius, dimensionless) a goal follows: past it the volume-kept map of a cluster
// squashed flat grows without bound (det F → 0) and the goals feed the collapse.
constexpr double kMaxLinearStrain = 0.5;
}  // namespace

void blendLinearGoals(int begin, int end, const Clusters& clusters, const ClusterRest& rest, const Vec3& restRef,
                      const std::vector<Vec3>& p, const std::vector<Vec3>& centre, double beta,
                      std::vector<GoalFrame>& frame) {
  for (int c0 = begin; c0 < end; c0 += kRotationBatch) {
    const int n = std::min(kRotationBatch, end - c0);
    Mat3 f[kRotationBatch];
    bool used[kRotationBatch];
    clusterDeformationsBySums(c0, n, clusters, rest, p, f, used);
    for (int l = 0; l < n; ++l) {
      const int c = c0 + l;
      const double det = used[l] ? f[l].determinant() : 0.0;
      if (!(det > 1e-6)) continue;
      Mat3 linear = f[l] / std::cbrt(det);
      if (!rest.shape.empty()) linear = linear * rest.shape[c];
      GoalFrame& g = frame[c];
      Mat3 m;
      std::memcpy(m.data(), g.v, 9 * sizeof(double));
      Mat3 toward = linear - m;
      const double size = toward.norm();
      if (size > kMaxLinearStrain) toward *= kMaxLinearStrain / size;
      m += beta * toward;
      const Vec3 d = rest.centre[c] - restRef;
      std::memcpy(g.v, m.data(), 9 * sizeof(double));
      for (int j = 0; j < 3; ++j) g.v[9 + j] = centre[c][j] - ((m(j, 0) * d.x() + m(j, 1) * d.y()) + m(j, 2) * d.z());
    }
  }
}

}  // namespace cleave
