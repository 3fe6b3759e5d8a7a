// FractureBody queries: particle positions, bounds and fragment poses, converted to Bullet types.
#include <algorithm>

#include "cleave/bullet/fracture_body.h"
#include "cleave/rotation.h"

namespace cleave::bullet {

btVector3 FractureBody::particlePosition(int particle) const {
  if (particle < 0 || particle >= body_.particleCount()) return btVector3(0, 0, 0);
  return toBt(body_.positions()[particle]);
}

void FractureBody::aabb(btVector3& aabbMin, btVector3& aabbMax) const {
  const std::span<const Vec3> x = body_.positions();
  Vec3 lo = x[0], hi = x[0];
  for (const Vec3& p : x) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  aabbMin = toBt(lo);
  aabbMax = toBt(hi);
}

btTransform FractureBody::groupTransform(int fragment) const {
  for (int i = 0; i < body_.particleCount(); ++i)
    if (groups_[i] == fragment && particleDebris(i) >= 0) {  // debris: where its rigid body is
      const Debris& d = debris_[particleDebris(i)];
      const btTransform& t = d.body->getWorldTransform();
      return btTransform(toBtBasis(toMat3(t.getBasis()) * d.bodyRotation.transpose() * d.fragmentRotation), t.getOrigin());
    }
  const std::span<const Vec3> x = body_.positions();
  const std::span<const double> m = body_.masses();
  double mass = 0;
  Vec3 c = Vec3::Zero();
  for (int i = 0; i < body_.particleCount(); ++i)
    if (groups_[i] == fragment) mass += m[i], c += m[i] * x[i];
  if (!(mass > 0)) return btTransform::getIdentity();
  c /= mass;
  // A cluster belongs to the fragment of its members (clusters never span fragments).
  const Clusters& clusters = body_.clusters();
  const std::span<const Mat3> rotations = body_.clusterRotations();
  Mat3 sum = Mat3::Zero();
  for (int k = 0; k < clusters.count(); ++k)
    if (clusters.size(k) > 0 && groups_[clusters.members[clusters.memberOffsets[k]]] == fragment) sum += rotations[k];
  return btTransform(toBtBasis(rotationBySvd(sum)), toBt(c));
}

bool FractureBody::isGroupSleeping(int fragment) const {
  return fragment >= 0 && fragment < int(groupSleeping_.size()) && groupSleeping_[fragment];
}

}  // namespace cleave::bullet
