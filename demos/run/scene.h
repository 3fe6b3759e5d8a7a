// Scene: what a cleave-run JSON file describes, after parsing and validation (SI units throughout).
// The JSON keys and their ranges are documented in demos/scenes/README.md; scene_parser.cpp is the
// only place that knows the JSON spelling.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cleave/body_asset.h"
#include "cleave/bullet/coupling_settings.h"
#include "cleave/settings.h"
#include "cleave/types.h"

namespace cleave::run {

// Where a body's tet mesh comes from: a file (tet mesh or closed OBJ surface) or a generator.
struct MeshSource {
  enum class Kind { File, PaperDumbbell, Dumbbell, Sphere, Box, Capsule };
  Kind kind = Kind::PaperDumbbell;
  std::string file;            // absolute, resolved against the scene file's folder
  double scale = 1;            // applied to the file's coordinates (OBJ and tet files)
  int targetVertices = 5000;   // OBJ only: vertex count the lattice mesher aims at
  double cellSize = 0;         // generators and OBJ (> 0 overrides targetVertices), m
  double radius = 0.5;         // sphere, capsule, m
  double length = 1;           // capsule: cylinder length between the cap centres, m
  Vec3 size = Vec3::Ones();    // box, m
  double ballRadius = 0.1, barRadius = 0.035, barLength = 0.2;  // dumbbell, m
  std::string describe() const;  // the cache key and the progress banner's name
};

// Particles whose rest position lies in [min, max] are pinned and move at `velocity`.
struct Pin {
  Vec3 min, max;      // m, rest space (mesh coordinates, before the body's transform)
  Vec3 velocity;      // m/s, world
};

struct BodySpec {
  std::string name;
  std::string keyPath;  // "bodies[2]", for errors found after parsing (mesh loading, cooking)
  MeshSource mesh;
  std::string preset;     // "fast", "balanced", "accurate" or empty; already applied to the fields below
  double density = 1000;  // kg/m³
  int rings = 1;
  ParticleOrder particleOrder = ParticleOrder::AsGiven;  // "particleOrder": "asGiven" | "slabs"
  Vec3 position = Vec3::Zero();
  Quat rotation = Quat::Identity();
  Vec3 velocity = Vec3::Zero();
  bool collide = true;  // false: stepped by the runner alone, not seen by Bullet's collision
  BodySettings settings;
  bullet::BulletCouplingSettings coupling;
  std::vector<Pin> pins;
};

struct RigidShape {
  enum class Kind { Plane, Box, Sphere, Capsule, ConvexHull, TriangleMesh };
  Kind kind = Kind::Sphere;
  Vec3 normal = Vec3::UnitY();  // plane
  double offset = 0;            // plane: n·x = offset, m
  Vec3 halfExtents = Vec3::Constant(0.5);  // box, m
  double radius = 0.5;                     // sphere, capsule, m
  double height = 1;                       // capsule: cylinder length along Y between the caps, m
  std::vector<Vec3> points;                // convex hull, m (from "points" or an OBJ's vertices)
  std::vector<Vec3> vertices;              // triangle mesh, m
  std::vector<Tri> triangles;              // triangle mesh
};

struct RigidSpec {
  std::string name;
  std::string keyPath;  // "rigidBodies[0]"
  RigidShape shape;
  double mass = 0;  // kg; 0 = static
  Vec3 position = Vec3::Zero();
  Quat rotation = Quat::Identity();
  Vec3 velocity = Vec3::Zero();
  Vec3 angularVelocity = Vec3::Zero();  // rad/s
  double friction = 0.5, restitution = 0, rollingFriction = 0;
  bool ccd = true;  // Bullet's CCD for fast bodies (threshold and swept sphere from the shape's size)
};

// A timed action on the running scene: what cleave-view records from its user (a shot ball, a dragged
// particle, a changed setting) so that cleave-run replays the session step for step.
struct SceneEvent {
  enum class Kind { AddRigid, Pin, Unpin, Settings };
  Kind kind = Kind::AddRigid;
  std::string keyPath;    // "events[3]"
  std::int64_t step = 0;  // applies when this many Bullet steps are done, before the next one
  RigidSpec rigid;        // addRigid: a rigid body joining the world (a shot ball), as in Scene::rigids
  int body = 0;           // pin, unpin, settings:: index into Scene::bodies
  int particle = 0;       // pin, unpin
  Vec3 velocity = Vec3::Zero();  // pin: the particle's prescribed velocity, m/s, world
  std::optional<int> iterations;                // settings: BodySettings::iterations
  std::optional<double> stiffness, toughness;   // settings: BodySettings::stiffness, FractureSettings::toughness
};

struct Camera {
  bool automatic = true;  // fitted to the bodies' initial bounds when the scene gives none
  Vec3 eye = Vec3(0, 1, 3), target = Vec3::Zero(), up = Vec3::UnitY();
  double fovDegrees = 40;
};

// Frames an output is written at: every N frames (0 = never) and/or an explicit list, plus the last.
struct FrameSelection {
  int every = 0;
  std::vector<int> frames;
  bool last = true;
  bool enabled() const { return every > 0 || !frames.empty() || last; }
  bool at(int frame, int lastFrame) const;
};

struct Outputs {
  std::optional<FrameSelection> obj, ply, vtk, gltf, png;
  int width = 320, height = 240;  // PNG pixels
  bool strip = false;             // PNG: also strip.png, the chosen frames side by side
  Camera camera;
  bool stats = true;  // stats.csv
};

struct Scene {
  std::string name;
  std::string path;          // the scene file
  std::vector<std::string> overrides;  // the "key.path=JSON" edits it was read with (--set)
  double timeStep = 1.0 / 60;  // s per frame
  int substeps = 1;            // Bullet steps per frame (each timeStep/substeps long)
  int frames = 60;
  Vec3 gravity = Vec3(0, -9.81, 0);
  std::vector<BodySpec> bodies;
  std::vector<RigidSpec> rigids;
  std::vector<SceneEvent> events;  // in the order they apply (steps never decrease)
  Outputs outputs;
};

}  // namespace cleave::run
