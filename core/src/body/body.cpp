#include "cleave/body.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <sstream>
#include <string>

#include "body_state.h"
#include "fracture/fracture_inputs.h"
#include "solver/linear_goals.h"
#include "solver/plasticity.h"
#include "solver/rotation_batch.h"
#include "solver/shape_matching.h"
#include "solver/work_blocks.h"

namespace cleave {

namespace {

bool within(const Vec3& v, double limit) { return isFiniteWithin(v, limit); }

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
// Chunks small enough to balance two to four threads (~20–40 chunks on a 2.5k-particle body), large
// enough that claiming one (an atomic increment and a call) costs < 1 % of its work.
constexpr int kParticleGrain = 128;
constexpr int kClusterGrain = 32;

// Calls body(begin, end) on the particle ranges of the blocks (one block a chunk), so that every loop of
// the step over the particles gives each thread the particles of its share of the goal pass.
template <class F>
void forParticleBlocks(TaskSystem& tasks, const WorkBlocks& blocks, const F& body) {
  tasks.parallelFor(blocks.particleBlocks(), 1,
                    [&](int b, int e) { body(blocks.particleStart[b], blocks.particleStart[e]); });
}

// Blocks that end within a page of Vec3s (the narrowest array the passes write per index: the clusters'
// centres, the particles' positions) below the end of a thread's segment run top down, a rotation
// batch at a time: run upward, the thread's hardware prefetcher follows its writes past the segment's
// end into the next thread's first lines of the page, which that thread writes next (docs/threads.md).
constexpr int kSegmentEndReach = 4096 / static_cast<int>(sizeof(Vec3));

// f(begin, end) over [b, e): in one call, or top down in ranges of kRotationBatch when `topDown`.
template <class F>
void inOrder(int b, int e, bool topDown, const F& f) {
  if (!topDown) {
    f(b, e);
    return;
  }
  for (int hi = e; hi > b; hi -= kRotationBatch) f(std::max(b, hi - kRotationBatch), hi);
}

// One substep of h seconds: predict, `iterations` shape-matching passes with the contacts inside, the
// velocity update, the groups' momenta restored, plasticity. False when the state turned non-finite or
// out of bounds (the caller freezes the body). With `inputs` (the last substep), the momenta's pass
// also takes the fracture pass's per-particle inputs.
bool advance(BodyState& s, const BodyAsset& asset, const BodySettings& settings, double h, bool lastSubstep,
             std::span<const ParticleContact> contacts, TaskSystem& tasks, FractureInputs* inputs) {
  const int n = static_cast<int>(s.x.size());
  const int nc = s.clusters->count();
  const auto& mass = asset.mass;
  StepScratch& t = s.scratch;
  t.p.resize(n);
  // The step's loops over all particles run on the task system, each thread over its own index range
  // as in the solver's passes, so a thread's particles stay in its caches from pass to pass (a serial
  // loop over all particles moved the other threads' halves to the caller's core and back every step).

  // Work relative to the particle nearest the rest centroid: rounding then scales with the body's
  // size, not with its distance from the world origin (keeps momentum conserved to ~1e-12 far from the
  // origin); the solver's sums are taken at these positions.
  const Vec3 origin = n > 0 ? s.x[s.referenceParticle] : Vec3::Zero();

  // Quarantine, before any arithmetic on a range: state beyond the bounds (only reachable by writing
  // the state directly, e.g. memory corruption) freezes the body at rest instead of overflowing the
  // step. The prediction writes p only, so the state is as it was when a range finds such a particle.
  auto t0 = Clock::now();
  std::atomic<bool> outOfBounds{false};
  const WorkBlocks& blocks = s.workBlocks;
  forParticleBlocks(tasks, blocks, [&](int b, int e) {
    for (int i = b; i < e; ++i)
      if (!isFiniteWithin(s.x[i], kMaxCoordinate) || !isFiniteWithin(s.v[i], kMaxSpeed) ||
          !isFiniteWithin(s.force[i], kMaxForce)) {
        outOfBounds.store(true, std::memory_order_relaxed);
        return;
      }
    predictPositions(b, e, h, settings.gravity, origin, mass, s.x, s.v, s.force, s.held, s.pinVelocity, t.p);
  });
  if (outOfBounds.load()) return false;
  // Each free group's rigid turn over the substep, in its prediction and its clusters' warm starts (see
  // group_motion.h).
  GroupMotion& motion = t.groupMotion;
  measureGroupMotion(s.group, s.groupCount, mass, s.held, origin, s.x, t.p, h, motion);
  forParticleBlocks(tasks, blocks, [&](int b, int e) { rotateOffsets(b, e, s.group, motion, h, origin, s.x, t.p); });
  s.stats.predictMs += msSince(t0);

  t0 = Clock::now();
  t.goalFrame.resize(nc);
  const auto& rest = asset.mesh.rest;
  const Vec3 restRef = n > 0 ? rest[s.referenceParticle] : Vec3::Zero();
  // Built once per substep, not per iteration (a std::function of a large closure allocates).
  // The warm starts turn in the first pass and the quarantine check of the prediction runs in the last,
  // each on the thread whose blocks they are: no pass of their own, and no thread writes another's data.
  const int threads = tasks.workerCount();
  const auto markTopDown = [threads](const std::vector<int>& starts, std::vector<std::uint8_t>& topDown) {
    topDown.resize(starts.empty() ? 0 : starts.size() - 1);
    for (size_t k = 0; k < topDown.size(); ++k)
      topDown[k] = nearASegmentEnd(starts, static_cast<int>(k), threads, kSegmentEndReach);
  };
  markTopDown(blocks.clusterStart, t.clusterTopDown);
  markTopDown(blocks.particleStart, t.particleTopDown);
  const std::function<void(int, int, int)> match = [&](int it, int bb, int be) {
    const bool last = it + 1 == settings.iterations;
    for (int k = bb; k < be; ++k) {
      inOrder(blocks.clusterStart[k], blocks.clusterStart[k + 1], t.clusterTopDown[k] != 0, [&](int b, int e) {
        if (it == 0) advanceWarmStarts(b, e, *s.clusters, s.group, motion, s.warmRotation);
        matchClusters(b, e, *s.clusters, s.clusterRest, restRef, t.p, settings.rotationSource, settings.rotationMethod,
                      settings.quaternionIterations, s.warmRotation, last ? &s.rotation : nullptr, s.centre, t.goalFrame);
        if (settings.linearGoals > 0)
          blendLinearGoals(b, e, *s.clusters, s.clusterRest, restRef, t.p, s.centre, settings.linearGoals, t.goalFrame);
        if (last)
          for (int c = b; c < e; ++c) s.centre[c] += origin;  // back to world space (the goal pass uses the frames)
      });
    }
  };
  t.contactShift.assign(contacts.size(), Vec3::Zero());
  const bool touching = !t.contactTable.index.empty();
  const double decay = settings.linearDamping > 0 ? std::exp(-settings.linearDamping * h) : 1.0;
  // The velocity update writes the end positions into p (world; the prediction is not needed past it) and
  // the velocities into vNext: x and v stay the last good state until the momenta's pass takes them, so
  // a quarantined step changes neither.
  t.vNext.resize(n);
  auto updateBlock = [&](int b, int e) {
    if (touching)
      for (int i = b; i < e; ++i)
        if (const Vec3& d = t.frictionMove[s.group[i]]; !d.isZero()) t.p[i] += d;
    updateVelocities(b, e, h, settings.linearDamping, settings.maxSpeed, origin, s.x, t.p, t.p, t.vNext);
    transportVelocities(b, e, s.group, motion, h, decay, origin, t.p, t.vNext);
    if (lastSubstep)
      for (int i = b; i < e; ++i) s.force[i].setZero();  // forces apply to one step (each of its substeps)
  };
  // Without contacts a block's last goal pass leaves its p final, so its velocity update runs right
  // after it, on the same thread (no pass of its own); the contacts' friction balance and the face
  // contacts need every block's last pass first.
  const bool updateInLastPass = !touching && t.contactTable.faces.empty();
  std::atomic<bool> nonFinite{false};
  const std::function<void(int, int, int)> move = [&](int it, int bb, int be) {
    const int b = blocks.particleStart[bb], e = blocks.particleStart[be];
    for (int k = bb; k < be; ++k)
      inOrder(blocks.particleStart[k], blocks.particleStart[k + 1], t.particleTopDown[k] != 0, [&](int pb, int pe) {
        moveTowardGoals(pb, pe, s.memberships, t.goalFrame, rest, restRef, settings.stiffness, s.held, t.p);
      });
    if (touching) projectContacts(b, e, t.contactTable, contacts, h, origin, s.x, mass, s.held, t.p, t.contactShift);
    if (it + 1 == settings.iterations) {
      bool finite = true;
      for (int i = b; i < e && finite; ++i) finite = isFinite(t.p[i]);
      if (!finite) nonFinite.store(true, std::memory_order_relaxed);
      // A block gone non-finite is not updated: the step is refused, and its comparisons with NaN would
      // raise the invalid-operation flag (a trap, where the host enables them, on any thread).
      if (updateInLastPass && finite) updateBlock(b, e);
    }
  };
  // A face contact moves three particles of any blocks: after the blocks' pass, in one range.
  const std::function<void(int, int, int)> faces = [&](int, int, int) {
    projectFaceContacts(t.contactTable, contacts, h, origin, s.x, mass, s.held, t.p, t.contactShift);
  };
  // Each iteration: the clusters' goal frames, then the particles toward their goals (one job on a pool),
  // block by block, then the face contacts.
  const TaskSystem::RoundLoop iteration[] = {
      {blocks.clusterBlocks(), 1, &match}, {blocks.particleBlocks(), 1, &move}, {1, 1, &faces}};
  tasks.parallelRounds(settings.iterations, iteration, t.contactTable.faces.empty() ? 2 : 3);
  s.stats.clustersMatched += static_cast<std::int64_t>(nc) * settings.iterations;

  // Quarantine: a non-finite prediction leaves the last good state in place and freezes the body.
  if (nonFinite.load()) return false;
  if (!updateInLastPass) {
    // The net friction on immovable obstacles against each group's rigid slip only (see balanceFriction).
    if (touching) balanceFriction(t.contactTable, contacts, h, s.group, mass, motion, t.p, t.contactShift, t.frictionMove,
                                  t.frictionScratch);
    forParticleBlocks(tasks, blocks, updateBlock);
  }
  // The contacts' impulses, and in particle order (the table's: the sums then do not depend on the input's).
  t.pushParticle.clear();
  t.pushImpulse.clear();
  t.pushRolling.clear();
  t.substepImpulse.assign(contacts.size(), Vec3::Zero());
  for (const int k : t.contactTable.index) {
    if (t.contactShift[k].isZero()) continue;
    const int i = contacts[k].particle;
    const Vec3 impulse = t.contactShift[k] * (mass[i] / h);
    s.contactImpulse[k] += impulse;  // the step's: the sum over its substeps
    t.substepImpulse[k] = impulse;
    t.pushParticle.push_back(i);
    t.pushImpulse.push_back(impulse);
    t.pushRolling.push_back(contacts[k].rolling * std::max(0.0, contacts[k].normal.dot(impulse)));
  }
  for (const int f : t.contactTable.faces)
    for (int k = f; k < f + 3; ++k) {
      if (t.contactShift[k].isZero()) continue;
      const int i = contacts[k].particle;
      const Vec3 impulse = t.contactShift[k] * (mass[i] / h);
      s.contactImpulse[k] += impulse;
      t.substepImpulse[k] = impulse;
      t.pushParticle.push_back(i);
      t.pushImpulse.push_back(impulse);
      t.pushRolling.push_back(0.0);  // a face contact has no rolling resistance
    }
  // What the passes took from each free group's momenta, back as a rigid motion (the contacts' impulses kept).
  measureMomentaLoss(s.group, s.groupCount, mass, decay, origin, t.p, t.vNext, t.pushParticle, t.pushImpulse,
                     t.pushRolling, motion);
  // The end positions are final now (restoreMomenta changes velocities only).
  if (inputs) inputs->origin = t.p[s.referenceParticle];
  forParticleBlocks(tasks, blocks, [&](int b, int e) {
    std::copy(t.p.begin() + b, t.p.begin() + e, s.x.begin() + b);
    restoreMomenta(b, e, s.group, motion, settings.maxSpeed, origin, s.x, t.vNext, s.v);
    if (inputs) takeFractureInputs(s, *inputs, b, e);
  });
  s.stats.shapeMatchingMs += msSince(t0);

  if (settings.plasticity.enabled) {
    const auto t1 = Clock::now();
    applyPlasticity(*s.clusters, asset.mesh.rest, s.x, settings.plasticity, h, s.clusterRest, s.plastic, s.plasticStrain);
    s.stats.plasticityMs += msSince(t1);
  }
  return true;
}

}  // namespace

void BodyState::refreshClusterData(const std::vector<Vec3>& rest, const std::vector<double>& mass,
                                   const std::vector<int>* carriedFrom, const Clusters* previous) {
  const int n = static_cast<int>(x.size());
  if (!carriedFrom) {  // a split keeps the rest positions, so the reference particle too
    Vec3 mean = Vec3::Zero();
    for (const Vec3& r : rest) mean += r;
    if (!rest.empty()) mean /= static_cast<double>(rest.size());
    referenceParticle = 0;
    for (int i = 1; i < static_cast<int>(rest.size()); ++i)
      if ((rest[i] - mean).squaredNorm() < (rest[referenceParticle] - mean).squaredNorm()) referenceParticle = i;
  }
  transposeMemberships(*clusters, n, memberships);
  group = particleGroups(*clusters, n, &groupCount);
  workBlocks = makeWorkBlocks(*clusters, memberships, kParticleGrain, kClusterGrain);
  if (!(carriedFrom && previous && plastic.empty() && carryClusterRest(*clusters, *carriedFrom, *previous, rest, mass, clusterRest)))
    clusterRest = computeClusterRest(*clusters, rest, mass, plastic.empty() ? nullptr : &plastic);
  const int nc = clusters->count();
  warmRotation.resize(nc, Quat::Identity());
  rotation.resize(nc, Mat3::Identity());
  centre.resize(nc, Vec3::Zero());
}

Body::Body(std::shared_ptr<const BodyAsset> asset, const BodySettings& settings)
    : asset_(std::move(asset)), settings_(settings), state_(std::make_unique<BodyState>()) {}
Body::Body(Body&&) noexcept = default;
Body& Body::operator=(Body&&) noexcept = default;
Body::~Body() = default;
Body::Body(const Body& o) : asset_(o.asset_), settings_(o.settings_), state_(std::make_unique<BodyState>(*o.state_)) {}
Body& Body::operator=(const Body& o) {
  if (this != &o) {
    asset_ = o.asset_;
    settings_ = o.settings_;
    state_ = std::make_unique<BodyState>(*o.state_);
  }
  return *this;
}

Result<Body> Body::create(std::shared_ptr<const BodyAsset> asset, const BodySettings& settings,
                          const Eigen::Isometry3d& transform) {
  if (!asset) return Error{"Body::create: asset is null"};
  if (const Result<void> valid = validateSettings(settings); !valid) return Error{"Body::create: " + valid.error()};
  if (!isFinite(transform.matrix())) return Error{"Body::create: transform is not finite"};
  const Mat3 r = transform.linear();
  if (!((r.transpose() * r - Mat3::Identity()).norm() < 1e-9 && r.determinant() > 0))
    return Error{"Body::create: transform must be a rotation and a translation (no scale, shear or mirror)"};
  Body body(std::move(asset), settings);
  BodyState& s = *body.state_;
  const auto& mesh = body.asset_->mesh;
  const int n = mesh.vertexCount();
  s.x.resize(n);
  for (int i = 0; i < n; ++i) s.x[i] = transform * mesh.rest[i];
  s.v.assign(n, Vec3::Zero());
  s.scratch.p = s.x;  // sized here for white-box use; a copy's first step sizes its own
  s.force.assign(n, Vec3::Zero());
  s.held.assign(n, 0);
  s.pinVelocity.assign(n, Vec3::Zero());
  s.clusters = std::shared_ptr<const Clusters>(body.asset_, &body.asset_->clusters);  // shared until a split
  s.refreshClusterData(mesh.rest, body.asset_->mass);
  s.fracture.cooling.assign(s.clusters->count(), 0);
  const Quat q0(r);
  for (int c = 0; c < s.clusters->count(); ++c) {
    s.warmRotation[c] = q0;
    s.rotation[c] = r;
    s.centre[c] = transform * s.clusterRest.centre[c];
  }
  return body;
}

Result<void> Body::setSettings(const BodySettings& settings) {
  if (const Result<void> valid = validateSettings(settings); !valid) return Error{"Body::setSettings: " + valid.error()};
  settings_ = settings;
  return {};
}

namespace {

// "time step −0.0166667 s is outside [1e-09, 1] s": the refusal of a step's dt.
Error badTimeStep(double dt) {
  std::ostringstream out;
  out << "Body::step: time step " << dt << " s is outside [" << kMinTimeStep << ", " << kMaxTimeStep
      << "] s; the step was not taken";
  return Error{out.str()};
}

}  // namespace

Result<void> Body::step(double dt, TaskSystem& tasks) { return step(dt, std::span<const ParticleContact>(), tasks); }

std::span<const Vec3> Body::contactImpulses() const { return state_->contactImpulse; }

Result<void> Body::step(double dt, std::span<const ParticleContact> contacts, TaskSystem& taskSystem) {
  return step(dt, contacts, SubstepContacts(), taskSystem);
}

Result<void> Body::step(double dt, std::span<const ParticleContact> contacts, const SubstepContacts& afterSubstep,
                        TaskSystem& taskSystem) {
  BodyState& s = *state_;
  // A body of one particle block runs its loops alone: its loops are a few microseconds, less than
  // the threads' barrier between them (200 boxes of 64 particles: 2 threads were 2.4x slower than 1).
  TaskSystem& tasks = s.workBlocks.particleBlocks() < 2 ? serialTaskSystem() : taskSystem;
  s.stats = StepStats{};
  s.contactImpulse.assign(contacts.size(), Vec3::Zero());
  // dt outside [kMinTimeStep, kMaxTimeStep] is refused: a subnormal dt would overflow (p − x)/dt.
  if (!(std::isfinite(dt) && dt >= kMinTimeStep && dt <= kMaxTimeStep)) return badTimeStep(dt);
  if (s.frozen)
    return Error{"Body::step: the body is frozen (its state turned non-finite or out of bounds at step " +
                 std::to_string(s.stepCount + 1) + "); the step was not taken"};
  if (!contacts.empty()) {
    buildContactTable(contacts, particleCount(), s.scratch.contactTable);
    s.stats.contactsIgnored = s.scratch.contactTable.ignored;
  } else {
    s.scratch.contactTable.index.clear();
    s.scratch.contactTable.faces.clear();
    s.scratch.contactTable.touched.clear();
  }
  // N substeps of h = dt/N, each a whole solve (Macklin et al. 2019, "Small steps in physics simulation"):
  // a substep's prediction strays h²·g from the last solved shape, so its passes start N² times closer.
  const int substeps = settings_.substeps;
  const double h = dt / substeps;
  // What the fracture pass reads per particle, taken by the last substep's last pass (fracture_inputs.h).
  FractureInputs inputs = planFractureInputs(s, settings_);
  for (int k = 0; k < substeps; ++k) {
    FractureInputs* taken = k + 1 == substeps && inputs.relative ? &inputs : nullptr;
    if (!advance(s, *asset_, settings_, h, k + 1 == substeps, contacts, tasks, taken)) {
      freeze();
      return Error{"Body::step: the state turned non-finite or out of bounds at step " +
                   std::to_string(s.stepCount + 1) + "; the step was undone and the body frozen"};
    }
    if (!afterSubstep) continue;
    const std::span<const ParticleContact> next = afterSubstep(k, s.scratch.substepImpulse);
    if (k + 1 == substeps) break;
    if (next.size() != contacts.size()) {
      freeze();
      return Error{"Body::step: the contacts of substep " + std::to_string(k + 2) + " are " + std::to_string(next.size()) +
                   ", not the step's " + std::to_string(contacts.size()) + "; the body was frozen mid-step"};
    }
    contacts = next;
    if (!contacts.empty()) {
      buildContactTable(contacts, particleCount(), s.scratch.contactTable);
      s.stats.contactsIgnored = std::max(s.stats.contactsIgnored, s.scratch.contactTable.ignored);
    }
  }
  ++s.stepCount;

  s.fracture.events.clear();
  if (settings_.fracture.enabled) {
    detectAndSplit(s, *asset_, settings_, tasks, inputs.relative);
    if (settings_.fracture.surfaces) {
      const auto t1 = Clock::now();
      updateSurface(s, *asset_, tasks, inputs.surface);
      s.stats.fractureVerticesMs = msSince(t1);
    }
  }
  return {};
}

void Body::freeze() {
  BodyState& s = *state_;
  s.frozen = true;
  for (int i = 0; i < particleCount(); ++i)
    if (!isFiniteWithin(s.x[i], kMaxCoordinate)) s.x[i] = asset_->mesh.rest[i];  // last resort: rest shape
  for (Vec3& v : s.v) v.setZero();
  for (Vec3& f : s.force) f.setZero();
}

std::span<const FractureEvent> Body::fractureEvents() const { return state_->fracture.events; }

const BodySurface& Body::surface() const {
  BodyState& s = *state_;
  if (!s.fracture.geometryReady || s.fracture.surfaceStep != s.stepCount) updateSurface(s, *asset_);
  return s.fracture.surface;
}

int Body::surfaceFragmentCount() const { return surface().fragmentCount; }

// Room prepareFracture leaves for growth (× today's counts): the 1-ring 30-iteration dumbbell pull ends
// with 1.04× its clusters and 1.25× its pieces.
constexpr double kPrepareHeadroom = 1.25;

void Body::prepareFracture() {
  if (!settings_.fracture.enabled || !settings_.fracture.surfaces || isFrozen()) return;
  ensureGeometry(*state_, *asset_);
  prepareSplitBuffers(*state_, kPrepareHeadroom);
  state_->fracture.geometry.reserveGrowth(kPrepareHeadroom);
}

std::vector<int> Body::particleGroupIds(int* groupCount) const {
  if (groupCount) *groupCount = state_->groupCount;
  return state_->group;  // kept with the clusters (refreshClusterData), not recomputed
}

int Body::particleCount() const { return static_cast<int>(state_->x.size()); }
std::span<const Vec3> Body::positions() const { return state_->x; }
std::span<const Vec3> Body::velocities() const { return state_->v; }
std::span<const double> Body::masses() const { return asset_->mass; }

static_assert((static_cast<std::uint8_t>(Body::Hold::Asleep) & kHeldByPin) == 0 &&
              (static_cast<std::uint8_t>(Body::Hold::Carried) & kHeldByPin) == 0);

namespace {

// The refusal of a setter: the index or the value that is out of range.
Error badIndex(const char* setter, int i, int n) {
  return Error{std::string("Body::") + setter + ": particle " + std::to_string(i) + " is not in [0, " + std::to_string(n) + ")"};
}
Error badValue(const char* setter, const char* what, double limit) {
  return Error{std::string("Body::") + setter + ": " + what + " must be finite with every component within ±" +
               std::to_string(limit)};
}

}  // namespace

Result<void> Body::setPosition(int i, const Vec3& x) {
  if (i < 0 || i >= particleCount()) return badIndex("setPosition", i, particleCount());
  if (!within(x, kMaxCoordinate)) return badValue("setPosition", "position (m)", kMaxCoordinate);
  state_->x[i] = x;
  return {};
}
Result<void> Body::setVelocity(int i, const Vec3& v) {
  if (i < 0 || i >= particleCount()) return badIndex("setVelocity", i, particleCount());
  if (!within(v, kMaxSpeed)) return badValue("setVelocity", "velocity (m/s)", kMaxSpeed);
  state_->v[i] = v;
  return {};
}
Result<void> Body::addVelocity(int i, const Vec3& dv) {
  if (i < 0 || i >= particleCount()) return badIndex("addVelocity", i, particleCount());
  if (!within(dv, kMaxSpeed)) return badValue("addVelocity", "velocity change (m/s)", kMaxSpeed);
  state_->v[i] += dv;
  return {};
}
Result<void> Body::setAllVelocities(const Vec3& v) {
  if (!within(v, kMaxSpeed)) return badValue("setAllVelocities", "velocity (m/s)", kMaxSpeed);
  for (Vec3& vi : state_->v) vi = v;
  return {};
}
Result<void> Body::addForce(int i, const Vec3& f) {
  if (i < 0 || i >= particleCount()) return badIndex("addForce", i, particleCount());
  if (!within(f, kMaxForce)) return badValue("addForce", "force (N)", kMaxForce);
  state_->force[i] += f;
  return {};
}
Result<void> Body::pin(int i, const Vec3& velocity) {
  if (i < 0 || i >= particleCount()) return badIndex("pin", i, particleCount());
  if (!within(velocity, kMaxSpeed)) return badValue("pin", "velocity (m/s)", kMaxSpeed);
  state_->held[i] |= kHeldByPin;
  state_->pinVelocity[i] = velocity;
  return {};
}
Result<void> Body::unpin(int i) {
  if (i < 0 || i >= particleCount()) return badIndex("unpin", i, particleCount());
  state_->held[i] &= static_cast<std::uint8_t>(~kHeldByPin);
  return {};
}
bool Body::isPinned(int i) const { return i >= 0 && i < particleCount() && (state_->held[i] & kHeldByPin); }
Result<void> Body::setHeld(int i, Hold reason, bool held) {
  if (i < 0 || i >= particleCount()) return badIndex("setHeld", i, particleCount());
  const auto bit = static_cast<std::uint8_t>(reason);
  if (bit != static_cast<std::uint8_t>(Hold::Asleep) && bit != static_cast<std::uint8_t>(Hold::Carried))
    return Error{"Body::setHeld: unknown reason " + std::to_string(bit)};
  state_->held[i] = held ? static_cast<std::uint8_t>(state_->held[i] | bit) : static_cast<std::uint8_t>(state_->held[i] & ~bit);
  return {};
}
bool Body::isHeld(int i) const { return i >= 0 && i < particleCount() && state_->held[i] != 0; }

const Clusters& Body::clusters() const { return *state_->clusters; }
std::span<const Mat3> Body::clusterRotations() const { return state_->rotation; }
std::span<const Vec3> Body::clusterCentres() const { return state_->centre; }

Vec3 Body::linearMomentum() const {
  Vec3 p = Vec3::Zero();
  for (int i = 0; i < particleCount(); ++i) p += asset_->mass[i] * state_->v[i];
  return p;
}
Vec3 Body::angularMomentum(const Vec3& o) const {
  Vec3 l = Vec3::Zero();
  for (int i = 0; i < particleCount(); ++i) l += asset_->mass[i] * (state_->x[i] - o).cross(state_->v[i]);
  return l;
}
double Body::kineticEnergy() const {
  double e = 0;
  for (int i = 0; i < particleCount(); ++i) e += 0.5 * asset_->mass[i] * state_->v[i].squaredNorm();
  return e;
}
Vec3 Body::centreOfMass() const {
  Vec3 c = Vec3::Zero();
  for (int i = 0; i < particleCount(); ++i) c += asset_->mass[i] * state_->x[i];
  return c / asset_->totalMass;
}

bool Body::isFrozen() const { return state_->frozen; }
std::int64_t Body::stepCount() const { return state_->stepCount; }
const StepStats& Body::lastStepStats() const { return state_->stats; }

}  // namespace cleave
