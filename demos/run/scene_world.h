// SceneWorld: a Scene brought to life in a real btDiscreteDynamicsWorld — cleave bodies as
// cleave::bullet::FractureBody actions (or, for pinned bodies, core bodies the runner steps itself),
// Bullet rigid bodies for the rest — stepped one fixed Bullet step at a time.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <btBulletDynamicsCommon.h>

#include "cleave/body.h"
#include "cleave/bullet/fracture_body.h"
#include "cleave/result.h"
#include "cleave/tasks.h"
#include "rigid_meshes.h"
#include "scene.h"

namespace cleave::run {

// A crack plane as it formed (from the bodies' fracture events).
struct CrackPlane {
  int body = 0;
  std::int64_t step = 0;  // the step it formed in (1-based, as stepCount() after it)
  Vec3 position = Vec3::Zero(), normal = Vec3::UnitX();  // m, world; unit
};

// Sums over all bodies for one Bullet step.
struct WorldStepStats {
  StepStats core;        // phases summed over the bodies that stepped
  double stepMs = 0;     // wall time of the whole step (Bullet + every body)
  double bulletMs = 0;   // stepMs minus the core phases: Bullet's collision, solve and the coupling
  int clusters = 0;
  int fragments = 0;     // surface fragments of all bodies (particle groups for bodies without surfaces)
  int fractureEvents = 0;
  int debris = 0;        // fragments handed off to plain Bullet rigid bodies so far (coupling.debrisMaxParticles)
  int frozenBodies = 0;    // bodies quarantined (Body::isFrozen): they no longer move
  int sleepingBodies = 0;  // coupled bodies whose every fragment Bullet has put to sleep
};

class SceneWorld {
 public:
  // Builds meshes, assets (shared between bodies with the same mesh and cook settings) and bodies.
  // `log` receives one line per mesh built (it can take seconds). Errors name the scene key.
  static Result<std::unique_ptr<SceneWorld>> create(const Scene& scene, TaskSystem& tasks,
                                                    const std::function<void(const std::string&)>& log);
  ~SceneWorld();
  SceneWorld(const SceneWorld&) = delete;
  SceneWorld& operator=(const SceneWorld&) = delete;

  // One Bullet step of timeStep/substeps seconds (all cleave bodies step once inside it).
  const WorldStepStats& step();
  const WorldStepStats& lastStats() const { return stats_; }

  int bodyCount() const { return static_cast<int>(bodies_.size()); }
  const Body& body(int i) const;
  const std::string& bodyName(int i) const { return bodies_[i].name; }
  bool bodyFrozen(int i) const { return body(i).isFrozen(); }
  // Every fragment of the body asleep in Bullet (never true for pinned bodies, which the runner steps).
  bool bodySleeping(int i) const;
  // Particle group of each particle, relabelled by first appearance (independent of internal numbering).
  std::vector<int> canonicalGroups(int i) const;

  // Adds an event (a shot ball, a pin, an unpin, a settings change) made now, by a user: it applies
  // before the next step, ahead of the scene's own events of this step. Refuses, with a message,
  // events that could not apply (no such body or particle, settings out of range).
  Result<void> schedule(SceneEvent event);
  // The events schedule() added, in order (what a session adds to its scene).
  const std::vector<SceneEvent>& addedEvents() const { return added_; }
  // Scene events that failed when they applied (e.g. a pin on a particle that became debris).
  const std::vector<std::string>& eventProblems() const { return eventProblems_; }

  // Rigid bodies: the scene's, then one per event that adds one (present from the start, at rest at
  // their initial pose, until their event puts them in the world).
  int rigidCount() const { return static_cast<int>(rigids_.size()); }
  const RigidSpec& rigidSpec(int i) const { return rigids_[i].spec; }
  bool rigidInWorld(int i) const { return rigids_[i].inWorld; }
  Eigen::Isometry3d rigidTransform(int i) const;
  const RenderMesh& rigidMesh(int i) const { return rigids_[i].mesh; }

  // Every crack plane so far, in the order they formed.
  const std::vector<CrackPlane>& cracks() const { return cracks_; }
  // Bullet's debug drawing of the world (collision shapes, contacts, the bodies' own debugDraw), as
  // the drawer's debug mode selects.
  void debugDraw(btIDebugDraw& drawer);

  double time() const { return time_; }
  std::int64_t stepCount() const { return steps_; }
  double stepSize() const { return dt_; }

 private:
  struct WorldBody {
    std::string name;
    std::unique_ptr<bullet::FractureBody> coupled;
    std::optional<Body> free;  // pinned bodies: not in Bullet's collision (see scene.h: BodySpec::collide)
  };
  struct WorldRigid {
    RigidSpec spec;
    bool inWorld = false;
    std::unique_ptr<btCollisionShape> shape;
    std::unique_ptr<btTriangleMesh> triangles;  // owned here: the BVH shape points into it
    std::unique_ptr<btDefaultMotionState> motion;
    std::unique_ptr<btRigidBody> body;
    RenderMesh mesh;
  };

  SceneWorld() = default;
  Result<void> addRigid(const RigidSpec& spec, bool inWorld);
  Result<void> check(const SceneEvent& e) const;
  void apply(std::size_t event);  // events_[event], at its step

  std::unique_ptr<btDefaultCollisionConfiguration> config_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btDbvtBroadphase> broadphase_;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver_;
  std::unique_ptr<btDiscreteDynamicsWorld> world_;
  std::vector<WorldRigid> rigids_;
  std::vector<WorldBody> bodies_;
  std::vector<std::int64_t> lastCoreStep_;
  std::vector<SceneEvent> events_;  // the scene's and the scheduled ones, in the order they apply
  std::vector<int> eventRigid_;     // per event: its rigid body's index, or -1
  std::size_t nextEvent_ = 0;
  std::vector<SceneEvent> added_;
  std::vector<std::string> eventProblems_;
  std::vector<CrackPlane> cracks_;
  TaskSystem* tasks_ = nullptr;
  double dt_ = 1.0 / 60;
  double time_ = 0;
  std::int64_t steps_ = 0;
  WorldStepStats stats_;
};

}  // namespace cleave::run
