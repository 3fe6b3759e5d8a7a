#include "contacts.h"

#include <algorithm>
#include <cmath>

#include "cleave/body.h"
#include "cleave/rotation.h"

namespace cleave {

namespace {

bool validContact(const ParticleContact& c, int particleCount) {
  return c.particle >= 0 && c.particle < particleCount && isFiniteWithin(c.point, kMaxCoordinate) &&
         isFiniteWithin(c.velocity, kMaxSpeed) && isFiniteWithin(c.normal, 2.0) &&
         std::abs(c.normal.norm() - 1.0) <= kContactNormalTolerance && finiteBits(c.friction) && c.friction >= 0 &&
         finiteBits(c.rolling) && c.rolling >= 0 && finiteBits(c.obstacleInverseMass) && c.obstacleInverseMass >= 0;
}

// Contacts k, k+1, k+2 form a valid face: the same face, each valid, distinct particles, weights in [0, 1]
// summing to 1.
bool validFace(std::span<const ParticleContact> contacts, int k, int particleCount) {
  if (k + 2 >= static_cast<int>(contacts.size())) return false;
  const ParticleContact& a = contacts[k];
  double sum = 0;
  for (int j = 0; j < 3; ++j) {
    const ParticleContact& c = contacts[k + j];
    if (c.face != a.face || !validContact(c, particleCount) || !finiteBits(c.weight) || c.weight < 0 || c.weight > 1)
      return false;
    sum += c.weight;
  }
  return a.particle != contacts[k + 1].particle && a.particle != contacts[k + 2].particle &&
         contacts[k + 1].particle != contacts[k + 2].particle && std::abs(sum - 1.0) <= kContactNormalTolerance;
}

}  // namespace

void buildContactTable(std::span<const ParticleContact> contacts, int particleCount, ContactTable& table) {
  table.offsets.assign(particleCount + 1, 0);
  table.index.clear();
  table.ignored = 0;
  table.faces.clear();
  const int n = static_cast<int>(contacts.size());
  std::vector<std::uint8_t>& single = table.single;
  single.assign(std::size_t(n), 0);
  for (int k = 0; k < n;) {
    if (contacts[k].face >= 0) {  // a face's three, or as many as share its id, refused
      if (validFace(contacts, k, particleCount)) {
        table.faces.push_back(k);
        k += 3;
        continue;
      }
      int e = k + 1;
      while (e < n && contacts[e].face == contacts[k].face) ++e;
      table.ignored += e - k;
      k = e;
      continue;
    }
    if (validContact(contacts[k], particleCount)) {
      single[k] = 1;
      ++table.offsets[contacts[k].particle + 1];
    } else {
      ++table.ignored;
    }
    ++k;
  }
  for (int i = 0; i < particleCount; ++i) table.offsets[i + 1] += table.offsets[i];
  table.index.resize(table.offsets[particleCount]);
  std::vector<int>& next = table.next;
  next.assign(table.offsets.begin(), table.offsets.end() - 1);
  for (int k = 0; k < n; ++k)
    if (single[k]) table.index[next[contacts[k].particle]++] = k;
  table.touched.clear();
  for (int i = 0; i < particleCount; ++i)
    if (table.offsets[i + 1] > table.offsets[i]) table.touched.push_back(i);
}

namespace {

// A held particle (zero inverse mass) against a movable obstacle: the obstacle gives way by the whole
// correction. shift[k] holds the push the particle would have had for the same impulse (impulse × h / m),
// so the impulse is reported as for a free particle; p does not move.
void projectHeldContact(const ParticleContact& c, double h, double m, const Vec3& origin, const Vec3& x, const Vec3& p,
                        Vec3& shift) {
  const double give = c.obstacleInverseMass * m;  // the obstacle's give per unit of shift
  const double depth = -c.normal.dot(p + origin - c.point) - give * c.normal.dot(shift);
  if (depth > 0) shift += (depth / give) * c.normal;
  const double normalPush = c.normal.dot(shift);
  if (!(normalPush > 0)) return;
  // Friction: the obstacle alone takes up the slip, by at most μ × the push.
  const Vec3 motion = (p - (x - origin)) - h * c.velocity;
  const Vec3 slip = motion - c.normal.dot(motion) * c.normal;
  const double length = slip.norm();
  const double cut = std::min(length / give, c.friction * normalPush);
  shift = normalPush * c.normal - (length > 0 ? Vec3(slip * (cut / length)) : Vec3::Zero());
}

}  // namespace

void projectContacts(int begin, int end, const ContactTable& table, std::span<const ParticleContact> contacts,
                     double h, const Vec3& origin, const std::vector<Vec3>& x, const std::vector<double>& mass,
                     const std::vector<std::uint8_t>& held, std::vector<Vec3>& p, std::vector<Vec3>& shift) {
  const auto first = std::lower_bound(table.touched.begin(), table.touched.end(), begin);
  for (auto at = first; at != table.touched.end() && *at < end; ++at) {
    const int i = *at;
    const int k0 = table.offsets[i], k1 = table.offsets[i + 1];
    if (held[i]) {
      for (int kk = k0; kk < k1; ++kk) {
        const int k = table.index[kk];
        if (contacts[k].obstacleInverseMass > 0) projectHeldContact(contacts[k], h, mass[i], origin, x[i], p[i], shift[k]);
      }
      continue;
    }
    for (int kk = k0; kk < k1; ++kk) {
      const int k = table.index[kk];
      const ParticleContact& c = contacts[k];
      // A movable obstacle's surface has given way by w·m·D so far (D the particle's normal push): the
      // pushes' sum m·D is the impulse (×h) it received; the particle takes 1/(1 + m·w) of each push.
      const double give = c.obstacleInverseMass > 0 ? c.obstacleInverseMass * mass[i] : 0.0;
      double depth = -c.normal.dot(p[i] + origin - c.point);
      if (give > 0) depth -= give * c.normal.dot(shift[k]);
      const double share = give > 0 ? 1.0 / (1.0 + give) : 1.0;
      const Vec3 before = p[i];
      if (depth > 0) p[i] += (depth * share) * c.normal;
      // Friction over the whole step: the push so far bounds the tangential correction so far.
      const Vec3 pushed = shift[k] + (p[i] - before);
      const double normalPush = c.normal.dot(pushed);
      if (!(normalPush > 0)) {
        shift[k] = pushed;
        continue;
      }
      const Vec3 applied = pushed - normalPush * c.normal;  // the friction correction so far
      const Vec3 motion = (p[i] - (x[i] - origin)) - h * c.velocity;
      const Vec3 slip = motion - c.normal.dot(motion) * c.normal;
      const Vec3 free = slip - applied;  // the slip without friction
      const double length = free.norm();
      // The particle's part of the slip (the obstacle takes the rest), at most μ × the push.
      const double cut = std::min(share * length, c.friction * normalPush);
      const Vec3 kept = length > cut ? Vec3(free * (1.0 - cut / length)) : Vec3::Zero();
      p[i] += kept - slip;
      shift[k] += p[i] - before;
    }
  }
}

void projectFaceContacts(const ContactTable& table, std::span<const ParticleContact> contacts, double h,
                         const Vec3& origin, const std::vector<Vec3>& x, const std::vector<double>& mass,
                         const std::vector<std::uint8_t>& held, std::vector<Vec3>& p, std::vector<Vec3>& shift) {
  for (const int k : table.faces) {
    const ParticleContact& c = contacts[k];
    Vec3 point = Vec3::Zero();
    double given = 0, inverse = c.obstacleInverseMass;
    for (int j = 0; j < 3; ++j) {
      const ParticleContact& cj = contacts[k + j];
      point += cj.weight * p[cj.particle];
      given += mass[cj.particle] * c.normal.dot(shift[k + j]);
      if (!held[cj.particle]) inverse += cj.weight * cj.weight / mass[cj.particle];
    }
    if (!(inverse > 0)) continue;  // all three held against an immovable obstacle
    const double depth = -c.normal.dot(point + origin - c.point) - c.obstacleInverseMass * given;
    // A held vertex does not move: its part b/m·λ of the push is kept in shift alone (its impulse, which
    // the obstacle gets the opposite of), so the obstacle takes all of λ.
    if (depth > 0) {
      const double lambda = depth / inverse;
      for (int j = 0; j < 3; ++j) {
        const ParticleContact& cj = contacts[k + j];
        const Vec3 push = (cj.weight / mass[cj.particle] * lambda) * c.normal;
        if (!held[cj.particle]) p[cj.particle] += push;
        shift[k + j] += push;
        given += mass[cj.particle] * c.normal.dot(push);
      }
    }
    if (!(given > 0) || !(c.friction > 0)) continue;
    // Friction: the point's slip without the friction applied so far (the moved vertices'), cut by up to
    // μ × the push so far.
    Vec3 motion = -h * c.velocity, applied = Vec3::Zero();
    for (int j = 0; j < 3; ++j) {
      const ParticleContact& cj = contacts[k + j];
      motion += cj.weight * (p[cj.particle] - (x[cj.particle] - origin));
      if (!held[cj.particle]) applied += cj.weight * (shift[k + j] - c.normal.dot(shift[k + j]) * c.normal);
    }
    const Vec3 free = (motion - c.normal.dot(motion) * c.normal) - applied;
    const double length = free.norm();
    const double cut = length > 0 ? std::min(length / inverse, c.friction * given) / length : 0.0;
    for (int j = 0; j < 3; ++j) {
      const ParticleContact& cj = contacts[k + j];
      const Vec3 tangential = shift[k + j] - c.normal.dot(shift[k + j]) * c.normal;
      const Vec3 change = -(cj.weight / mass[cj.particle] * cut) * free - tangential;
      if (!held[cj.particle]) p[cj.particle] += change;
      shift[k + j] += change;
    }
  }
}

namespace {

// A group's contacts with immovable obstacles form one flat patch when each normal is within ~10° of their
// mean (a plane, a box face, the foot of a round body); otherwise (a corner) its friction is kept as solved.
constexpr double kFrictionPatchCosine = 0.985;

// A contact with an immovable obstacle that pushed this step: its impulse's normal part, else 0.
double patchPush(const ParticleContact& c, const Vec3& impulse) {
  return c.obstacleInverseMass > 0 ? 0.0 : std::max(0.0, c.normal.dot(impulse));
}

}  // namespace

void balanceFriction(const ContactTable& table, std::span<const ParticleContact> contacts, double h,
                     const std::vector<int>& group, const std::vector<double>& mass, const GroupMotion& motion,
                     const std::vector<Vec3>& p, std::vector<Vec3>& shift, std::vector<Vec3>& move,
                     FrictionScratch& scratch) {
  const int groups = static_cast<int>(motion.held.size());
  const GroupSums& pre = motion.predicted;
  move.assign(groups, Vec3::Zero());
  std::vector<FrictionPatch>& patch = scratch.patch;
  patch.assign(groups, FrictionPatch{});
  // Each contact's impulse as the passes left it (shift[k] changes only in the last loop, after its read).
  std::vector<Vec3>& impulses = scratch.impulse;
  impulses.resize(contacts.size());
  for (const int k : table.index) impulses[k] = shift[k] * (mass[contacts[k].particle] / h);
  auto impulse = [&](int k) -> const Vec3& { return impulses[k]; };
  // The offset from the group's centre of mass, moved on by its predicted velocity.
  auto arm = [&](int i) { return Vec3(p[i] - (pre.centre[group[i]] + h * pre.velocity[group[i]])); };
  for (const int k : table.index) {
    const ParticleContact& c = contacts[k];
    FrictionPatch& q = patch[group[c.particle]];
    const Vec3 j = impulse(k);
    const double jn = patchPush(c, j);
    if (!(jn > 0)) {
      q.other += j;
      continue;
    }
    q.push += jn;
    q.normal += jn * c.normal;
    q.at += jn * arm(c.particle);
    q.velocity += jn * c.velocity;
    q.other += c.normal.dot(j) * c.normal;
  }
  for (const int f : table.faces)
    for (int k = f; k < f + 3; ++k) patch[group[contacts[k].particle]].other += Vec3(shift[k] * (mass[contacts[k].particle] / h));
  for (FrictionPatch& q : patch) {
    q.flat = q.push > 0 && q.normal.norm() >= kFrictionPatchCosine * q.push;
    if (q.flat) q.unit = q.normal.normalized();
  }
  for (const int k : table.index) {  // the friction and the normals' spread
    const ParticleContact& c = contacts[k];
    FrictionPatch& q = patch[group[c.particle]];
    const Vec3 j = impulse(k);
    if (!(patchPush(c, j) > 0) || !q.flat) continue;
    if (c.normal.dot(q.unit) < kFrictionPatchCosine) q.flat = false;
    q.friction += j - c.normal.dot(j) * c.normal;
  }
  std::vector<Vec3>& delta = scratch.delta;
  delta.assign(groups, Vec3::Zero());
  for (int g = 0; g < groups; ++g) {
    const FrictionPatch& q = patch[g];
    const double m = pre.mass[g];
    if (motion.held[g] || !q.flat || !(m > 0)) continue;
    const Vec3 n = q.normal.normalized();
    const Mat3 tangent = Mat3::Identity() - n * n.transpose();
    const Vec3 r = q.at / q.push;
    const Mat3& iInv = motion.inverseInertia[g];  // of pre.second, as the spin took it
    // The rigid slips at the patch's centre: of the translation (with this step's pushes), of the spin.
    const Vec3 slide = tangent * (pre.velocity[g] + q.other / m - q.velocity / q.push);
    const Vec3 roll = tangent * (iInv * pre.angular[g]).cross(r);
    const Vec3 f = tangent * q.friction;
    const double speed = slide.norm();
    Vec3 kept = Vec3::Zero();
    if (speed > 0) {
      const Vec3 u = slide / speed;
      const double ahead = std::min(speed, std::max(0.0, -roll.dot(u)));
      kept = u * std::clamp(f.dot(u), -m * speed, m * ahead);
    }
    delta[g] = kept - f;
    move[g] = (h / m) * delta[g];
  }
  for (const int k : table.index) {
    const ParticleContact& c = contacts[k];
    const int i = c.particle, g = group[i];
    const double jn = patchPush(c, impulse(k));
    if (delta[g].isZero() || !(jn > 0)) continue;
    shift[k] += (jn / patch[g].push * h / mass[i]) * delta[g];  // Δ shared by normal impulse
  }
}

}  // namespace cleave
