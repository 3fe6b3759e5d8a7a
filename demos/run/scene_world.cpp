#include "scene_world.h"

#include <chrono>
#include <map>

#include "body_mesh.h"
#include "cleave/body_asset.h"
#include "cleave/clusters.h"
#include "cleave/bullet/precision.h"

namespace cleave::run {

namespace {

btVector3 bt(const Vec3& v) { return bullet::toBt(v); }

btTransform btPose(const Vec3& position, const Quat& rotation) {
  btTransform t;
  t.setIdentity();
  t.setOrigin(bt(position));
  t.setRotation(btQuaternion(btScalar(rotation.x()), btScalar(rotation.y()), btScalar(rotation.z()), btScalar(rotation.w())));
  return t;
}

double phaseSum(const StepStats& s) {
  return s.predictMs + s.shapeMatchingMs + s.fractureDetectionMs + s.splittingMs + s.fractureVerticesMs +
         s.surfaceRebuildMs;
}

void accumulate(StepStats& into, const StepStats& s) {
  into.predictMs += s.predictMs;
  into.shapeMatchingMs += s.shapeMatchingMs;
  into.fractureDetectionMs += s.fractureDetectionMs;
  into.splittingMs += s.splittingMs;
  into.fractureVerticesMs += s.fractureVerticesMs;
  into.surfaceRebuildMs += s.surfaceRebuildMs;
  into.clustersMatched += s.clustersMatched;
  into.clustersTested += s.clustersTested;
  into.clustersSplit += s.clustersSplit;
  into.divisionMs += s.divisionMs;
  into.cracks += s.cracks;
  into.piecesDivided += s.piecesDivided;
  into.cracksDeferred += s.cracksDeferred;
  into.piecesDeferred += s.piecesDeferred;
  into.piecesKeptWhole += s.piecesKeptWhole;
  into.pinchedFacesLeft += s.pinchedFacesLeft;
  into.pinchVerticesSplit += s.pinchVerticesSplit;
}

// Pins every rest-mesh particle inside each of the body's pin boxes through `pin(i, velocity)`; returns
// how many, or an error naming the box that holds no particle.
template <class PinFn>
Result<int> applyPins(const BodySpec& b, const std::vector<Vec3>& rest, PinFn pin) {
  int pinned = 0;
  for (std::size_t p = 0; p < b.pins.size(); ++p) {
    int inBox = 0;
    for (int i = 0; i < static_cast<int>(rest.size()); ++i)
      if ((rest[i] - b.pins[p].min).minCoeff() >= 0 && (b.pins[p].max - rest[i]).minCoeff() >= 0) {
        pin(i, b.pins[p].velocity);
        ++inBox;
      }
    if (inBox == 0) return Error{b.keyPath + ".pins[" + std::to_string(p) + "]: the box holds no particle of the rest mesh"};
    pinned += inBox;
  }
  return pinned;
}

}  // namespace

Result<std::unique_ptr<SceneWorld>> SceneWorld::create(const Scene& scene, TaskSystem& tasks,
                                                       const std::function<void(const std::string&)>& log) {
  std::unique_ptr<SceneWorld> w(new SceneWorld());
  w->tasks_ = &tasks;
  w->dt_ = scene.timeStep / scene.substeps;
  w->config_ = std::make_unique<btDefaultCollisionConfiguration>();
  w->dispatcher_ = std::make_unique<btCollisionDispatcher>(w->config_.get());
  w->broadphase_ = std::make_unique<btDbvtBroadphase>();
  w->solver_ = std::make_unique<btSequentialImpulseConstraintSolver>();
  w->world_ = std::make_unique<btDiscreteDynamicsWorld>(w->dispatcher_.get(), w->broadphase_.get(), w->solver_.get(),
                                                        w->config_.get());
  w->world_->setGravity(bt(scene.gravity));
  bullet::enableMultipointContacts(*w->world_);  // symmetric landings (fracture_body.h)

  for (const RigidSpec& r : scene.rigids)
    if (auto added = w->addRigid(r, true); !added) return Error{added.error()};

  // Bodies with the same mesh and cook settings share one asset (the pile: one cook for 20 bodies).
  std::map<std::string, std::shared_ptr<const BodyAsset>> assets;
  for (const BodySpec& b : scene.bodies) {
    const bool slabs = b.particleOrder == ParticleOrder::Slabs;
    const std::string key = b.mesh.describe() + " density " + std::to_string(b.density) + " rings " + std::to_string(b.rings) +
                            (slabs ? " slabs" : "");
    auto& asset = assets[key];
    if (!asset) {
      const auto t0 = std::chrono::steady_clock::now();
      auto mesh = buildBodyMesh(b.mesh);
      if (!mesh) return Error{b.keyPath + ".mesh: " + mesh.error()};
      auto cooked = cookBody(std::move(mesh).value(),
                             CookSettings{.density = b.density, .rings = b.rings, .particleOrder = b.particleOrder});
      if (!cooked) return Error{b.keyPath + ": " + cooked.error()};
      asset = cooked.value();
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      log(b.name + ": " + std::to_string(asset->mesh.vertexCount()) + " particles, " +
          std::to_string(asset->mesh.tetCount()) + " tets, " + std::to_string(asset->clusters.count()) + " clusters (" +
          std::to_string(b.rings) + "-ring" + (b.preset.empty() ? "" : ", preset " + b.preset) +
          (slabs ? ", particles in slabs" : "") + "), built in " + std::to_string(int(s * 1000)) + " ms");
    }
    WorldBody wb;
    wb.name = b.name;
    if (b.collide) {
      auto fb = bullet::FractureBody::create(asset, b.settings, b.coupling, btPose(b.position, b.rotation));
      if (!fb) return Error{b.keyPath + ": " + fb.error()};
      wb.coupled = std::move(fb).value();
      wb.coupled->setTaskSystem(tasks);
      wb.coupled->prepareFracture();  // at load, so the first crack's step does not build the pieces
      bullet::FractureBody& cb = *wb.coupled;
      const auto pinned = applyPins(b, asset->mesh.rest, [&](int i, const Vec3& v) { cb.pin(i, bt(v)); });
      if (!pinned) return Error{pinned.error()};
      if (pinned.value() > 0) log(b.name + ": " + std::to_string(pinned.value()) + " particles pinned");
      wb.coupled->addToWorld(w->world_.get());
      // The plugin turns a proxy's velocity change into particle velocities on its next update (as for
      // any user impulse), so an initial velocity is given to the proxies.
      if (b.velocity != Vec3::Zero())
        for (int k = 0; k < wb.coupled->proxyCount(); ++k) wb.coupled->proxy(k)->setLinearVelocity(bt(b.velocity));
    } else {
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear() = b.rotation.toRotationMatrix();
      pose.translation() = b.position;
      auto body = Body::create(asset, b.settings, pose);
      if (!body) return Error{b.keyPath + ": " + body.error()};
      wb.free.emplace(std::move(body).value());
      Body& fb = *wb.free;
      fb.prepareFracture();
      fb.setAllVelocities(b.velocity);
      const auto pinned = applyPins(b, asset->mesh.rest, [&](int i, const Vec3& v) { fb.pin(i, v); });
      if (!pinned) return Error{pinned.error()};
      if (pinned.value() > 0) log(b.name + ": " + std::to_string(pinned.value()) + " particles pinned");
    }
    w->bodies_.push_back(std::move(wb));
  }
  w->lastCoreStep_.assign(w->bodies_.size(), 0);
  for (const SceneEvent& e : scene.events) {
    if (auto valid = w->check(e); !valid) return Error{e.keyPath + ": " + valid.error()};
    w->eventRigid_.push_back(-1);
    if (e.kind == SceneEvent::Kind::AddRigid) {
      if (auto added = w->addRigid(e.rigid, false); !added) return Error{added.error()};
      w->eventRigid_.back() = w->rigidCount() - 1;
    }
    w->events_.push_back(e);
  }
  return w;
}

Result<void> SceneWorld::check(const SceneEvent& e) const {
  if (e.kind == SceneEvent::Kind::AddRigid) {
    if (!(e.rigid.mass > 0)) return Error{"an added rigid body needs a mass > 0"};
    return {};
  }
  if (e.body < 0 || e.body >= bodyCount()) return Error{"no body " + std::to_string(e.body)};
  const Body& b = body(e.body);
  if ((e.kind == SceneEvent::Kind::Pin || e.kind == SceneEvent::Kind::Unpin) &&
      (e.particle < 0 || e.particle >= b.particleCount()))
    return Error{"no particle " + std::to_string(e.particle) + " in body " + std::to_string(e.body) + " (" +
                 std::to_string(b.particleCount()) + " particles)"};
  if (e.kind == SceneEvent::Kind::Pin && !(e.velocity.allFinite() && e.velocity.norm() <= kMaxSpeed))
    return Error{"pin velocity must be finite and at most " + std::to_string(kMaxSpeed) + " m/s"};
  if (e.kind == SceneEvent::Kind::Settings) {
    BodySettings s = b.settings();
    if (e.iterations) s.iterations = *e.iterations;
    if (e.stiffness) s.stiffness = *e.stiffness;
    if (e.toughness) s.fracture.toughness = *e.toughness;
    if (auto valid = validateSettings(s); !valid) return Error{valid.error()};
  }
  return {};
}

Result<void> SceneWorld::schedule(SceneEvent event) {
  event.step = steps_;
  if (auto valid = check(event); !valid) return valid;
  int rigid = -1;
  if (event.kind == SceneEvent::Kind::AddRigid) {
    if (auto added = addRigid(event.rigid, false); !added) return added;
    rigid = rigidCount() - 1;
  }
  // Ahead of the scene's events of this step (nextEvent_ is the first not yet applied).
  events_.insert(events_.begin() + std::ptrdiff_t(nextEvent_), event);
  eventRigid_.insert(eventRigid_.begin() + std::ptrdiff_t(nextEvent_), rigid);
  added_.push_back(std::move(event));
  return {};
}

void SceneWorld::apply(std::size_t index) {
  const SceneEvent& e = events_[index];
  auto problem = [&](const std::string& what) {
    eventProblems_.push_back((e.keyPath.empty() ? "event at step " + std::to_string(e.step) : e.keyPath) + ": " + what);
  };
  if (e.kind == SceneEvent::Kind::AddRigid) {
    WorldRigid& r = rigids_[eventRigid_[index]];
    world_->addRigidBody(r.body.get());
    r.inWorld = true;
    return;
  }
  WorldBody& wb = bodies_[e.body];
  Result<void> done;
  switch (e.kind) {
    case SceneEvent::Kind::Pin:
      done = wb.coupled ? wb.coupled->pin(e.particle, bt(e.velocity)) : wb.free->pin(e.particle, e.velocity);
      break;
    case SceneEvent::Kind::Unpin: done = wb.coupled ? wb.coupled->unpin(e.particle) : wb.free->unpin(e.particle); break;
    case SceneEvent::Kind::Settings: {
      BodySettings s = body(e.body).settings();
      if (e.iterations) s.iterations = *e.iterations;
      if (e.stiffness) s.stiffness = *e.stiffness;
      if (e.toughness) s.fracture.toughness = *e.toughness;
      done = wb.coupled ? wb.coupled->setSettings(s) : wb.free->setSettings(s);
      break;
    }
    case SceneEvent::Kind::AddRigid: break;
  }
  if (!done) problem(done.error());
}

SceneWorld::~SceneWorld() {
  for (WorldBody& b : bodies_)
    if (b.coupled) b.coupled->removeFromWorld();
  for (WorldRigid& r : rigids_)
    if (r.body && r.inWorld) world_->removeRigidBody(r.body.get());
}

Result<void> SceneWorld::addRigid(const RigidSpec& spec, bool inWorld) {
  WorldRigid r;
  r.spec = spec;
  r.inWorld = inWorld;
  const RigidShape& s = spec.shape;
  switch (s.kind) {
    case RigidShape::Kind::Plane: r.shape = std::make_unique<btStaticPlaneShape>(bt(s.normal), btScalar(s.offset)); break;
    case RigidShape::Kind::Box: r.shape = std::make_unique<btBoxShape>(bt(s.halfExtents)); break;
    case RigidShape::Kind::Sphere: r.shape = std::make_unique<btSphereShape>(btScalar(s.radius)); break;
    case RigidShape::Kind::Capsule:
      r.shape = std::make_unique<btCapsuleShape>(btScalar(s.radius), btScalar(s.height));
      break;
    case RigidShape::Kind::ConvexHull: {
      auto hull = std::make_unique<btConvexHullShape>();
      for (const Vec3& p : s.points) hull->addPoint(bt(p), false);
      hull->recalcLocalAabb();
      r.shape = std::move(hull);
      break;
    }
    case RigidShape::Kind::TriangleMesh: {
      r.triangles = std::make_unique<btTriangleMesh>(true, false);
      for (const Tri& t : s.triangles) r.triangles->addTriangle(bt(s.vertices[t[0]]), bt(s.vertices[t[1]]), bt(s.vertices[t[2]]));
      r.shape = std::make_unique<btBvhTriangleMeshShape>(r.triangles.get(), true);
      break;
    }
  }
  btVector3 inertia(0, 0, 0);
  if (spec.mass > 0) r.shape->calculateLocalInertia(btScalar(spec.mass), inertia);
  r.motion = std::make_unique<btDefaultMotionState>(btPose(spec.position, spec.rotation));
  btRigidBody::btRigidBodyConstructionInfo info(btScalar(spec.mass), r.motion.get(), r.shape.get(), inertia);
  info.m_friction = btScalar(spec.friction);
  info.m_restitution = btScalar(spec.restitution);
  info.m_rollingFriction = btScalar(spec.rollingFriction);
  r.body = std::make_unique<btRigidBody>(info);
  if (spec.mass > 0) {
    r.body->setLinearVelocity(bt(spec.velocity));
    r.body->setAngularVelocity(bt(spec.angularVelocity));
    if (spec.ccd) {
      // Bullet's CCD: a swept sphere inside the shape, engaged when a step moves more than half of it.
      btVector3 lo, hi;
      r.shape->getAabb(btTransform::getIdentity(), lo, hi);
      const btScalar extent = (hi - lo).minAxis() >= 0 ? (hi - lo)[(hi - lo).minAxis()] : btScalar(0.1);
      r.body->setCcdMotionThreshold(btScalar(0.25) * extent);
      r.body->setCcdSweptSphereRadius(btScalar(0.4) * extent);
    }
  }
  r.mesh = renderMeshOf(s);
  if (inWorld) world_->addRigidBody(r.body.get());
  rigids_.push_back(std::move(r));
  return {};
}

const WorldStepStats& SceneWorld::step() {
  for (; nextEvent_ < events_.size() && events_[nextEvent_].step <= steps_; ++nextEvent_) apply(nextEvent_);
  const auto t0 = std::chrono::steady_clock::now();
  // maxSubSteps = 0: exactly one internal step of dt_ (no accumulator whose rounding could skip a step).
  world_->stepSimulation(btScalar(dt_), 0);
  for (WorldBody& b : bodies_)
    if (b.free) b.free->step(dt_, *tasks_);
  const auto t1 = std::chrono::steady_clock::now();

  stats_ = WorldStepStats{};
  stats_.stepMs = std::chrono::duration<double, std::milli>(t1 - t0).count();
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    WorldBody& b = bodies_[i];
    const Body& body = b.coupled ? b.coupled->body() : *b.free;
    if (body.stepCount() != lastCoreStep_[i]) {  // a sleeping coupled body skips its core step
      accumulate(stats_.core, body.lastStepStats());
      lastCoreStep_[i] = body.stepCount();
    }
    stats_.clusters += body.clusters().count();
    stats_.fragments += body.settings().fracture.enabled && body.settings().fracture.surfaces
                            ? body.surfaceFragmentCount()
                            : (b.coupled ? b.coupled->particleGroupCount() : 1);
    stats_.frozenBodies += body.isFrozen();
    stats_.sleepingBodies += bodySleeping(static_cast<int>(i));
    if (b.coupled) {
      for (const bullet::FractureEvent& e : b.coupled->fractureEvents())
        cracks_.push_back({int(i), steps_ + 1, bullet::toVec3(e.position), bullet::toVec3(e.normal)});
      stats_.fractureEvents += static_cast<int>(b.coupled->fractureEvents().size());
      stats_.debris += b.coupled->debrisCount();
      b.coupled->clearFractureEvents();
    } else {
      for (const FractureEvent& e : body.fractureEvents()) cracks_.push_back({int(i), steps_ + 1, e.position, e.normal});
      stats_.fractureEvents += static_cast<int>(body.fractureEvents().size());
    }
  }
  stats_.bulletMs = std::max(0.0, stats_.stepMs - phaseSum(stats_.core));
  time_ += dt_;
  ++steps_;
  return stats_;
}

void SceneWorld::debugDraw(btIDebugDraw& drawer) {
  world_->setDebugDrawer(&drawer);
  world_->debugDrawWorld();
  world_->setDebugDrawer(nullptr);
}

const Body& SceneWorld::body(int i) const {
  const WorldBody& b = bodies_[i];
  return b.coupled ? b.coupled->body() : *b.free;
}

bool SceneWorld::bodySleeping(int i) const {
  const WorldBody& b = bodies_[i];
  if (!b.coupled) return false;
  for (int g = 0; g < b.coupled->particleGroupCount(); ++g)
    if (!b.coupled->isGroupSleeping(g)) return false;
  return true;
}

std::vector<int> SceneWorld::canonicalGroups(int i) const {
  const Body& b = body(i);
  std::vector<int> groups = particleGroups(b.clusters(), b.particleCount());
  std::map<int, int> relabel;
  for (int& g : groups) {
    auto [it, fresh] = relabel.try_emplace(g, static_cast<int>(relabel.size()));
    g = it->second;
  }
  return groups;
}

Eigen::Isometry3d SceneWorld::rigidTransform(int i) const {
  // The body's own transform, not the motion state's (which Bullet may interpolate).
  return bullet::toIsometry(rigids_[i].body->getWorldTransform());
}

}  // namespace cleave::run
