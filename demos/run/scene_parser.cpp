#include "scene_parser.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include "cleave/presets.h"
#include "cleave/surface_mesh.h"
#include "cleave/tetrahedralize.h"
#include "json_reader.h"
#include "run_limits.h"

namespace cleave::run {

namespace fs = std::filesystem;

namespace {

constexpr double kBound = 1e6;        // m, m/s: coordinates and speeds a scene may use
constexpr int kMaxBodies = 10000;     // after "repeat"
constexpr int kMaxRigids = 10000;

// nlohmann::json keeps the last of two equal keys without a word; a scene refuses them, as it refuses
// unknown keys. Follows the parser's events to name the key path of the first key given twice.
class DuplicateKeyFinder {
 public:
  bool operator()(int /*depth*/, Json::parse_event_t event, const Json& parsed) {
    using E = Json::parse_event_t;
    if (event == E::object_start || event == E::array_start) {
      levels_.push_back({event == E::array_start, 0, {}, {}, levels_.empty() ? "" : childName()});
    } else if (event == E::key && !levels_.empty()) {
      Level& l = levels_.back();
      l.key = parsed.get<std::string>();
      if (!l.keys.insert(l.key).second && first_.empty()) first_ = childPath(l.path, l.key);
    } else if (event == E::object_end || event == E::array_end) {
      if (!levels_.empty()) levels_.pop_back();
      if (!levels_.empty() && levels_.back().array) ++levels_.back().count;
    } else if (event == E::value && !levels_.empty() && levels_.back().array) {
      ++levels_.back().count;
    }
    return true;
  }
  const std::string& first() const { return first_; }

 private:
  struct Level {
    bool array;
    std::size_t count;
    std::set<std::string> keys;
    std::string key;
    std::string path;
  };
  std::string childName() const {
    const Level& l = levels_.back();
    return l.array ? indexPath(l.path, l.count) : childPath(l.path, l.key);
  }
  std::vector<Level> levels_;
  std::string first_;
};

struct Context {
  fs::path folder;  // relative files are resolved against the scene file's folder
  JsonErrors errors;
};

std::string resolveFile(JsonObject& o, const char* key, Context& ctx, bool required) {
  if (!o.has(key)) {
    if (required) o.errors().add(o.path(key), "missing (a file name, relative to the scene file)");
    o.allow(key);
    return {};
  }
  const std::string name = o.string(key, "");
  if (name.empty()) {
    o.errors().add(o.path(key), "must be a non-empty file name");
    return {};
  }
  const fs::path p = fs::path(name).is_absolute() ? fs::path(name) : ctx.folder / name;
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    o.errors().add(o.path(key), "cannot read " + p.string() + ": it is a directory, not a file");
    return {};
  }
  if (!fs::is_regular_file(p, ec)) {
    o.errors().add(o.path(key), "cannot read " + p.string() + (fs::exists(p, ec) ? " (not a regular file)" : " (no such file)"));
    return {};
  }
  return p.lexically_normal().string();
}

Quat readRotation(JsonObject& parent, const char* key) {
  const Json* v = parent.child(key);
  if (!v) return Quat::Identity();
  JsonObject o(*v, parent.path(key), parent.errors());
  const Vec3 axis = o.vec3("axis", Vec3::UnitY(), 1e6);
  const double degrees = o.number("degrees", 0, -1e4, 1e4);
  o.finish();
  if (!(axis.norm() > 1e-12)) {
    o.errors().add(o.path("axis"), "must not be the zero vector");
    return Quat::Identity();
  }
  return Quat(Eigen::AngleAxisd(degrees * M_PI / 180, axis.normalized()));
}

MeshSource readMesh(JsonObject& parent, Context& ctx) {
  MeshSource m;
  const Json* v = parent.child("mesh");
  if (!v) {
    parent.errors().add(parent.path("mesh"), "missing (an object with \"file\" or \"generator\")");
    return m;
  }
  JsonObject o(*v, parent.path("mesh"), ctx.errors);
  if (o.has("file") == o.has("generator")) {
    o.errors().add(o.path(), "needs exactly one of \"file\" or \"generator\"");
    o.allow("file");
    o.allow("generator");
  } else if (o.has("file")) {
    m.kind = MeshSource::Kind::File;
    m.file = resolveFile(o, "file", ctx, true);
    m.scale = o.number("scale", 1, 1e-9, 1e9);
    m.targetVertices = o.integer("targetVertices", 5000, 8, kMaxTetrahedralizeVertices);
    m.cellSize = o.number("cellSize", 0, 0, 1e6);
  } else {
    const std::string g =
        o.choice("generator", "paperDumbbell", {"paperDumbbell", "dumbbell", "sphere", "box", "capsule"});
    if (g == "paperDumbbell") {
      m.kind = MeshSource::Kind::PaperDumbbell;
    } else if (g == "dumbbell") {
      m.kind = MeshSource::Kind::Dumbbell;
      m.ballRadius = o.number("ballRadius", 0.1, 1e-6, 1e4);
      m.barRadius = o.number("barRadius", 0.035, 1e-6, 1e4);
      m.barLength = o.number("barLength", 0.2, 0, 1e4);
      if (m.barRadius >= m.ballRadius) o.errors().add(o.path("barRadius"), "must be smaller than ballRadius");
    } else if (g == "sphere") {
      m.kind = MeshSource::Kind::Sphere;
      m.radius = o.number("radius", 0.5, 1e-6, 1e4);
    } else if (g == "box") {
      m.kind = MeshSource::Kind::Box;
      m.size = o.vec3("size", Vec3::Ones(), 1e4);
      if (!(m.size.minCoeff() > 0)) o.errors().add(o.path("size"), "every side must be > 0");
    } else {
      m.kind = MeshSource::Kind::Capsule;
      m.radius = o.number("radius", 0.25, 1e-6, 1e4);
      m.length = o.number("length", 0.5, 0, 1e4);
    }
    if (m.kind != MeshSource::Kind::PaperDumbbell) {
      m.cellSize = o.number("cellSize", 0.1, 1e-6, 1e4);
      // A generator's vertex count grows as (extent / cellSize)³; refuse what could not be simulated anyway.
      const double extent = m.kind == MeshSource::Kind::Box       ? m.size.maxCoeff()
                            : m.kind == MeshSource::Kind::Capsule ? m.length + 2 * m.radius
                            : m.kind == MeshSource::Kind::Sphere  ? 2 * m.radius
                                                                  : m.barLength + 4 * m.ballRadius;
      if (m.cellSize > 0 && std::pow(extent / m.cellSize, 3) > 4e6)
        o.errors().add(o.path("cellSize"), "too small for the shape's size (over a million vertices)");
    }
  }
  o.finish();
  return m;
}

std::vector<Pin> readPins(JsonObject& parent) {
  std::vector<Pin> pins;
  const Json* v = parent.child("pins");
  if (!v) return pins;
  if (!v->is_array()) {
    parent.errors().add(parent.path("pins"), "must be a list of {\"min\", \"max\", \"velocity\"}");
    return pins;
  }
  for (std::size_t i = 0; i < v->size(); ++i) {
    JsonObject o((*v)[i], indexPath(parent.path("pins"), i), parent.errors());
    Pin p;
    if (!o.has("min") || !o.has("max")) o.errors().add(o.path(), "needs \"min\" and \"max\" (rest-space box corners, m)");
    p.min = o.vec3("min", Vec3::Zero(), kBound);
    p.max = o.vec3("max", Vec3::Zero(), kBound);
    p.velocity = o.vec3("velocity", Vec3::Zero(), kBound);
    if ((p.max - p.min).minCoeff() < 0) o.errors().add(o.path("max"), "must be >= min in every component");
    o.finish();
    pins.push_back(p);
  }
  return pins;
}

namespace R = setting_range;

// A setting's key read within its range (cleave/settings.h: the ranges validateSettings checks).
double number(JsonObject& o, const char* key, double fallback, const SettingRange& r) {
  return o.number(key, fallback, r.lo, r.hi);
}
int integer(JsonObject& o, const char* key, int fallback, const SettingRange& r) {
  return o.integer(key, fallback, static_cast<int>(r.lo), static_cast<int>(r.hi));
}

void readFracture(JsonObject& parent, FractureSettings& f) {
  const Json* v = parent.child("fracture");
  if (!v) return;
  JsonObject o(*v, parent.path("fracture"), parent.errors());
  f.enabled = o.boolean("enabled", true);  // writing a fracture block means wanting fracture
  f.surfaces = o.boolean("surfaces", f.surfaces);
  f.toughness = number(o, "toughness", f.toughness, R::toughness);
  f.compressiveToughness = number(o, "compressiveToughness", f.compressiveToughness, R::compressiveToughness);
  f.deformationLimit = number(o, "deformationLimit", f.deformationLimit, R::deformationLimit);
  f.maxSplitsPerStep = integer(o, "maxSplitsPerStep", f.maxSplitsPerStep, R::maxSplitsPerStep);
  f.maxCracksPerStep = integer(o, "maxCracksPerStep", f.maxCracksPerStep, R::maxCracksPerStep);
  f.maxDivisionPiecesPerStep =
      integer(o, "maxDivisionPiecesPerStep", f.maxDivisionPiecesPerStep, R::maxDivisionPiecesPerStep);
  f.crackSpread = integer(o, "crackSpread", f.crackSpread, R::crackSpread);
  f.minClusterSize = integer(o, "minClusterSize", f.minClusterSize, R::minClusterSize);
  f.crackSmoothing = number(o, "crackSmoothing", f.crackSmoothing, R::crackSmoothing);
  f.snapRadius = number(o, "snapRadius", f.snapRadius, R::snapRadius);
  f.maxPiecesPerTet = integer(o, "maxPiecesPerTet", f.maxPiecesPerTet, R::maxPiecesPerTet);
  o.finish();
}

void readPlasticity(JsonObject& parent, PlasticitySettings& p) {
  const Json* v = parent.child("plasticity");
  if (!v) return;
  JsonObject o(*v, parent.path("plasticity"), parent.errors());
  p.enabled = o.boolean("enabled", true);
  p.yield = number(o, "yield", p.yield, R::yield);
  p.flowRate = number(o, "flowRate", p.flowRate, R::flowRate);
  p.hardening = number(o, "hardening", p.hardening, R::hardening);
  p.maxStrain = number(o, "maxStrain", p.maxStrain, R::maxStrain);
  o.finish();
}

// `base` holds the defaults of every field: BodySettings{} or a preset's; the scene's gravity replaces
// its gravity (a preset chooses solver settings, not the environment).
BodySettings readSettings(JsonObject& parent, const Vec3& gravity, const BodySettings& base) {
  BodySettings s = base;
  s.gravity = gravity;
  const Json* v = parent.child("settings");
  if (!v) return s;
  JsonObject o(*v, parent.path("settings"), parent.errors());
  s.iterations = integer(o, "iterations", s.iterations, R::iterations);
  s.substeps = integer(o, "substeps", s.substeps, R::substeps);
  s.stiffness = number(o, "stiffness", s.stiffness, R::stiffness);
  s.rotationSource = o.choice("rotationSource", s.rotationSource == RotationSource::Apq ? "apq" : "deformationGradient",
                              {"apq", "deformationGradient"}) == "apq"
                         ? RotationSource::Apq
                         : RotationSource::DeformationGradient;
  const char* const methodName = s.rotationMethod == RotationMethod::Svd              ? "svd"
                                 : s.rotationMethod == RotationMethod::WarmQuaternion ? "warmQuaternion"
                                                                                      : "warmNewton";
  const std::string method = o.choice("rotationMethod", methodName, {"svd", "warmQuaternion", "warmNewton"});
  s.rotationMethod = method == "svd"              ? RotationMethod::Svd
                     : method == "warmQuaternion" ? RotationMethod::WarmQuaternion
                                                  : RotationMethod::WarmNewton;
  s.quaternionIterations = integer(o, "quaternionIterations", s.quaternionIterations, R::quaternionIterations);
  s.linearGoals = number(o, "linearGoals", s.linearGoals, R::linearGoals);
  s.gravity = o.vec3("gravity", s.gravity, R::gravityComponent.hi);
  s.linearDamping = number(o, "linearDamping", s.linearDamping, R::linearDamping);
  s.maxSpeed = number(o, "maxSpeed", s.maxSpeed, R::maxSpeed);
  readFracture(o, s.fracture);
  readPlasticity(o, s.plasticity);
  o.finish();
  if (const Result<void> valid = validateSettings(s); !valid) o.errors().add(o.path(), valid.error());
  return s;
}

bullet::BulletCouplingSettings readCoupling(JsonObject& parent) {
  bullet::BulletCouplingSettings c;
  const Json* v = parent.child("coupling");
  if (!v) return c;
  JsonObject o(*v, parent.path("coupling"), parent.errors());
  namespace C = bullet::coupling_range;
  c.regionSize = number(o, "regionSize", c.regionSize, C::regionSize);
  c.minRegionParticles = integer(o, "minRegionParticles", c.minRegionParticles, C::minRegionParticles);
  // Retired with the particle coupling's default (issue 23): said by name, with what replaced them.
  for (const char* key : {"proxyPerRegion", "impactLocality", "impactRadius"})
    if (o.has(key)) {
      o.allow(key);
      o.errors().add(o.path(key), "removed: impacts act at the particles where they touch by default "
                                  "(\"particleContacts\": true), so they deform and break the body; delete the key");
    }
  c.particleContacts = o.boolean("particleContacts", c.particleContacts);
  c.contactRolling = number(o, "contactRolling", c.contactRolling, C::contactRolling);
  c.contactTravel = number(o, "contactTravel", c.contactTravel, C::contactTravel);
  c.heavyContactSubsteps = o.boolean("heavyContactSubsteps", c.heavyContactSubsteps);
  c.maxContactSubsteps = integer(o, "maxContactSubsteps", c.maxContactSubsteps, C::maxContactSubsteps);
  c.contactLock = number(o, "contactLock", c.contactLock, C::contactLock);
  c.debrisMaxParticles = integer(o, "debrisMaxParticles", c.debrisMaxParticles, C::debrisMaxParticles);
  c.margin = number(o, "margin", c.margin, C::margin);
  c.friction = number(o, "friction", c.friction, C::friction);
  c.restitution = number(o, "restitution", c.restitution, C::restitution);
  c.rollingFriction = number(o, "rollingFriction", c.rollingFriction, C::rollingFriction);
  c.collisionGroup = integer(o, "collisionGroup", c.collisionGroup, C::collisionFilter);
  c.collisionMask = integer(o, "collisionMask", c.collisionMask, C::collisionFilter);
  c.useWorldGravity = o.boolean("useWorldGravity", c.useWorldGravity);
  c.ccdMotionThreshold = number(o, "ccdMotionThreshold", c.ccdMotionThreshold, C::ccdMotionThreshold);
  c.ccdSweptSphereRadius = number(o, "ccdSweptSphereRadius", c.ccdSweptSphereRadius, C::ccdSweptSphereRadius);
  c.sleeping = o.boolean("sleeping", c.sleeping);
  c.linearSleepingThreshold = number(o, "linearSleepingThreshold", c.linearSleepingThreshold, C::sleepingThreshold);
  c.angularSleepingThreshold = number(o, "angularSleepingThreshold", c.angularSleepingThreshold, C::sleepingThreshold);
  o.finish();
  if (const Result<void> valid = bullet::validateCouplingSettings(c); !valid) o.errors().add(o.path(), valid.error());
  return c;
}

// One body entry, possibly repeated on a grid ("repeat"): the copies are appended to `out`.
void readBody(const Json& value, const std::string& path, const Scene& scene, Context& ctx,
              std::vector<BodySpec>& out) {
  JsonObject o(value, path, ctx.errors);
  BodySpec b;
  b.keyPath = path;
  b.name = o.string("name", "body" + std::to_string(out.size()));
  b.mesh = readMesh(o, ctx);
  // A preset gives the defaults of the cook settings (rings, density) and of "settings"; keys the
  // body writes explicitly override it.
  PresetSettings base;
  if (o.has("preset")) {
    b.preset = o.string("preset", "");
    if (const auto p = presetFromName(b.preset)) {
      base = presetSettings(*p);
    } else if (o.child("preset")->is_string()) {
      o.errors().add(o.path("preset"), "unknown preset \"" + b.preset +
                                           "\": must be one of \"fast\", \"balanced\", \"accurate\" (cleave/presets.h)");
      b.preset.clear();
    }
  }
  b.density = o.number("density", base.cook.density, 1e-3, 1e6);
  b.rings = o.integer("rings", base.cook.rings, 1, 16);
  b.particleOrder = o.choice("particleOrder", "asGiven", {"asGiven", "slabs"}) == "slabs" ? ParticleOrder::Slabs
                                                                                           : ParticleOrder::AsGiven;
  b.position = o.vec3("position", Vec3::Zero(), kBound);
  b.rotation = readRotation(o, "rotation");
  b.velocity = o.vec3("velocity", Vec3::Zero(), kBound);
  b.settings = readSettings(o, scene.gravity, base.body);
  b.coupling = readCoupling(o);
  b.pins = readPins(o);
  // Pinned bodies default to stepping beside the world (the paper's pull set-ups); "collide": true pins
  // them through the plugin (FractureBody::pin), and they collide like any other body.
  b.collide = o.boolean("collide", b.pins.empty());

  Eigen::Vector3i count = Eigen::Vector3i::Ones();
  Vec3 spacing = Vec3::Zero();
  Quat rotationStep = Quat::Identity();
  if (const Json* r = o.child("repeat")) {
    JsonObject ro(*r, o.path("repeat"), ctx.errors);
    if (const Json* c = ro.child("count")) {
      Vec3 cv = Vec3::Ones();
      readVec3(*c, ro.path("count"), kMaxBodies, ctx.errors, cv);
      for (int k = 0; k < 3; ++k) {
        if (cv[k] < 1 || std::floor(cv[k]) != cv[k]) {
          ctx.errors.add(ro.path("count"), "must be three integers >= 1, got " + c->dump());
          cv = Vec3::Ones();
          break;
        }
      }
      count = cv.cast<int>();
    }
    spacing = ro.vec3("spacing", Vec3::Zero(), kBound);
    rotationStep = readRotation(ro, "rotationStep");
    ro.finish();
  }
  o.finish();
  const long long copies = 1LL * count.x() * count.y() * count.z();
  if (copies + static_cast<long long>(out.size()) > kMaxBodies) {
    ctx.errors.add(path + ".repeat.count", "more than " + std::to_string(kMaxBodies) + " bodies in the scene");
    return;
  }
  if (copies == 1) {
    out.push_back(std::move(b));
    return;
  }
  int k = 0;
  Quat q = Quat::Identity();
  for (int z = 0; z < count.z(); ++z)
    for (int y = 0; y < count.y(); ++y)
      for (int x = 0; x < count.x(); ++x, ++k) {
        BodySpec c = b;
        c.name = b.name + "#" + std::to_string(k);
        c.position = b.position + Vec3(x * spacing.x(), y * spacing.y(), z * spacing.z());
        c.rotation = (q * b.rotation).normalized();
        q = (rotationStep * q).normalized();
        out.push_back(std::move(c));
      }
}

RigidShape readShape(JsonObject& parent, Context& ctx, double& massLimit) {
  RigidShape s;
  massLimit = 1e9;
  const Json* v = parent.child("shape");
  if (!v) {
    parent.errors().add(parent.path("shape"), "missing (an object with \"type\")");
    return s;
  }
  JsonObject o(*v, parent.path("shape"), ctx.errors);
  if (!o.has("type")) o.errors().add(o.path("type"), "missing");
  const std::string t =
      o.choice("type", "sphere", {"plane", "box", "sphere", "capsule", "convexHull", "triangleMesh"});
  if (t == "plane") {
    s.kind = RigidShape::Kind::Plane;
    s.normal = o.vec3("normal", Vec3::UnitY(), 1e6);
    s.offset = o.number("offset", 0, -kBound, kBound);
    if (!(s.normal.norm() > 1e-12)) o.errors().add(o.path("normal"), "must not be the zero vector");
    else s.normal.normalize();
    massLimit = 0;
  } else if (t == "box") {
    s.kind = RigidShape::Kind::Box;
    if (o.has("size") && o.has("halfExtents")) o.errors().add(o.path(), "give \"size\" or \"halfExtents\", not both");
    s.halfExtents = o.has("size") ? 0.5 * o.vec3("size", Vec3::Ones(), 1e6) : o.vec3("halfExtents", s.halfExtents, 1e6);
    if (!(s.halfExtents.minCoeff() > 0)) o.errors().add(o.path(o.has("size") ? "size" : "halfExtents"), "every side must be > 0");
  } else if (t == "sphere") {
    s.kind = RigidShape::Kind::Sphere;
    s.radius = o.number("radius", 0.5, 1e-6, 1e6);
  } else if (t == "capsule") {
    s.kind = RigidShape::Kind::Capsule;
    s.radius = o.number("radius", 0.25, 1e-6, 1e6);
    s.height = o.number("height", 1, 0, 1e6);
  } else {
    const bool hull = t == "convexHull";
    s.kind = hull ? RigidShape::Kind::ConvexHull : RigidShape::Kind::TriangleMesh;
    if (!hull) massLimit = 0;
    const double scale = o.number("scale", 1, 1e-9, 1e9);
    if (hull && o.has("points")) {
      const Json* pts = o.child("points");
      if (!pts->is_array() || pts->size() < 4 || pts->size() > 100000) {
        o.errors().add(o.path("points"), "must be a list of 4..100000 points [x, y, z]");
      } else {
        for (std::size_t i = 0; i < pts->size(); ++i) {
          Vec3 p = Vec3::Zero();
          if (readVec3((*pts)[i], indexPath(o.path("points"), i), 1e6, ctx.errors, p)) s.points.push_back(scale * p);
        }
      }
    } else {
      const std::string file = resolveFile(o, "file", ctx, true);
      if (!file.empty()) {
        auto surface = readObj(file);
        if (!surface) {
          o.errors().add(o.path("file"), surface.error());
        } else if (surface->triangles.empty()) {
          o.errors().add(o.path("file"), file + " has no triangles");
        } else {
          for (const Vec3& p : surface->vertices) (hull ? s.points : s.vertices).push_back(scale * p);
          s.triangles = surface->triangles;
        }
      }
    }
  }
  o.finish();
  return s;
}

RigidSpec readRigid(const Json& value, const std::string& path, std::size_t index, Context& ctx) {
  JsonObject o(value, path, ctx.errors);
  RigidSpec r;
  r.keyPath = path;
  r.name = o.string("name", "rigid" + std::to_string(index));
  double massLimit = 1e9;
  r.shape = readShape(o, ctx, massLimit);
  if (const Json* m = o.child("mass"); m && massLimit == 0 && !(m->is_number() && m->get<double>() == 0)) {
    ctx.errors.add(o.path("mass"), "must be 0: planes and triangle meshes are static in Bullet");
  } else {
    r.mass = o.number("mass", 0, 0, massLimit > 0 ? massLimit : 0);
  }
  r.position = o.vec3("position", Vec3::Zero(), kBound);
  r.rotation = readRotation(o, "rotation");
  r.velocity = o.vec3("velocity", Vec3::Zero(), kBound);
  r.angularVelocity = o.vec3("angularVelocity", Vec3::Zero(), 1e6);
  r.friction = o.number("friction", r.friction, 0, 100);
  r.restitution = o.number("restitution", r.restitution, 0, 1);
  r.rollingFriction = o.number("rollingFriction", r.rollingFriction, 0, 100);
  r.ccd = o.boolean("ccd", r.ccd);
  o.finish();
  return r;
}

// "events": [{"step": k, <one action>}, ...], steps never decreasing; body indices are checked here,
// particle indices when the world is built (scene_world.cpp).
std::vector<SceneEvent> readEvents(JsonObject& root, const Scene& scene, Context& ctx) {
  std::vector<SceneEvent> events;
  const Json* v = root.child("events");
  if (!v) return events;
  if (!v->is_array()) {
    ctx.errors.add("events", "must be a list of {\"step\": k, and one of \"rigidBody\", \"pin\", \"unpin\", \"settings\"}");
    return events;
  }
  const std::int64_t lastStep = std::int64_t(scene.frames) * scene.substeps;
  for (std::size_t i = 0; i < v->size(); ++i) {
    SceneEvent e;
    e.keyPath = indexPath("events", i);
    JsonObject o((*v)[i], e.keyPath, ctx.errors);
    if (!o.has("step")) o.errors().add(o.path("step"), "missing (Bullet steps done when the event applies)");
    e.step = o.integer("step", 0, 0, 1'000'000'000);
    if (e.step > lastStep)
      o.errors().add(o.path("step"), "after the scene's last step (" + std::to_string(lastStep) + ")");
    if (!events.empty() && e.step < events.back().step)
      o.errors().add(o.path("step"), "before the previous event's step (events are listed in the order they apply)");
    const char* actions[] = {"rigidBody", "pin", "unpin", "settings"};
    int given = 0;
    for (const char* a : actions) given += o.has(a) ? 1 : 0;
    if (given != 1) {
      o.errors().add(o.path(), "needs exactly one of \"rigidBody\", \"pin\", \"unpin\", \"settings\"");
      for (const char* a : actions) o.allow(a);
      o.finish();
      continue;
    }
    auto bodyIndex = [&](JsonObject& a) {
      const int b = a.integer("body", 0, 0, kMaxBodies);
      if (b >= static_cast<int>(scene.bodies.size()))
        a.errors().add(a.path("body"), "no such body (the scene has " + std::to_string(scene.bodies.size()) + ")");
      return b;
    };
    if (const Json* r = o.child("rigidBody")) {
      e.kind = SceneEvent::Kind::AddRigid;
      e.rigid = readRigid(*r, o.path("rigidBody"), scene.rigids.size() + i, ctx);
      if (!(e.rigid.mass > 0)) ctx.errors.add(o.path("rigidBody") + ".mass", "must be > 0 (a body joining a running world moves)");
    } else if (const Json* p = o.child("pin")) {
      e.kind = SceneEvent::Kind::Pin;
      JsonObject a(*p, o.path("pin"), ctx.errors);
      e.body = bodyIndex(a);
      e.particle = a.integer("particle", 0, 0, 1'000'000'000);
      e.velocity = a.vec3("velocity", Vec3::Zero(), kBound);
      a.finish();
    } else if (const Json* u = o.child("unpin")) {
      e.kind = SceneEvent::Kind::Unpin;
      JsonObject a(*u, o.path("unpin"), ctx.errors);
      e.body = bodyIndex(a);
      e.particle = a.integer("particle", 0, 0, 1'000'000'000);
      a.finish();
    } else if (const Json* st = o.child("settings")) {
      e.kind = SceneEvent::Kind::Settings;
      JsonObject a(*st, o.path("settings"), ctx.errors);
      e.body = bodyIndex(a);
      if (a.has("iterations")) e.iterations = integer(a, "iterations", 1, R::iterations);
      if (a.has("stiffness")) e.stiffness = number(a, "stiffness", 1, R::stiffness);
      if (a.has("toughness")) e.toughness = number(a, "toughness", 0.1, R::toughness);
      if (!e.iterations && !e.stiffness && !e.toughness)
        a.errors().add(a.path(), "needs one or more of \"iterations\", \"stiffness\", \"toughness\"");
      a.finish();
    }
    o.finish();
    events.push_back(std::move(e));
  }
  return events;
}

// A format entry: true/false, or {"every": N, "frames": [...], "last": bool}.
std::optional<FrameSelection> readSelection(JsonObject& parent, const char* key, int defaultEvery, bool byDefault) {
  const Json* v = parent.child(key);
  FrameSelection sel;
  sel.every = defaultEvery;
  if (!v) return byDefault ? std::optional<FrameSelection>(sel) : std::nullopt;
  if (v->is_boolean()) return v->get<bool>() ? std::optional<FrameSelection>(sel) : std::nullopt;
  JsonObject o(*v, parent.path(key), parent.errors());
  sel.every = o.integer("every", defaultEvery, 0, 10'000'000);
  sel.frames = o.frameList("frames");
  if (o.has("frames") && !o.has("every")) sel.every = 0;  // an explicit list alone means just those frames
  sel.last = o.boolean("last", true);
  o.finish();
  return sel;
}

Camera readCamera(JsonObject& parent) {
  Camera c;
  const Json* v = parent.child("camera");
  if (!v) return c;
  JsonObject o(*v, parent.path("camera"), parent.errors());
  c.automatic = false;
  c.eye = o.vec3("eye", c.eye, kBound);
  c.target = o.vec3("target", c.target, kBound);
  c.up = o.vec3("up", c.up, 1e6);
  c.fovDegrees = o.number("fovDegrees", c.fovDegrees, 1, 170);
  if (!((c.eye - c.target).norm() > 1e-9)) o.errors().add(o.path("eye"), "must differ from target");
  if (!(c.up.cross(c.eye - c.target).norm() > 1e-9 * c.up.norm() * (c.eye - c.target).norm()))
    o.errors().add(o.path("up"), "must not be parallel to the viewing direction");
  o.finish();
  return c;
}

Outputs readOutputs(JsonObject& root) {
  Outputs out;
  const Json* v = root.child("outputs");
  if (!v) {
    out.obj = FrameSelection{10, {}, true};
    return out;
  }
  JsonObject o(*v, root.path("outputs"), root.errors());
  const int every = o.integer("every", 10, 0, 10'000'000);
  out.obj = readSelection(o, "obj", every, false);
  out.ply = readSelection(o, "ply", every, false);
  out.vtk = readSelection(o, "vtk", every, false);
  out.gltf = readSelection(o, "gltf", every, false);
  // PNG keeps its picture options next to the frame selection.
  if (const Json* p = o.child("png"); p && p->is_object()) {
    JsonObject po(*p, o.path("png"), o.errors());
    FrameSelection sel;
    sel.every = po.integer("every", every, 0, 10'000'000);
    sel.frames = po.frameList("frames");
    if (po.has("frames") && !po.has("every")) sel.every = 0;
    sel.last = po.boolean("last", true);
    out.width = po.integer("width", out.width, 16, 4096);
    out.height = po.integer("height", out.height, 16, 4096);
    out.strip = po.boolean("strip", false);
    out.camera = readCamera(po);
    po.finish();
    out.png = sel;
  } else {
    out.png = readSelection(o, "png", every, false);
  }
  out.stats = o.boolean("stats", true);
  o.finish();
  return out;
}

// "bodies[0].settings.iterations" → JSON pointer "/bodies/0/settings/iterations".
bool toPointer(const std::string& path, std::string& pointer) {
  pointer.clear();
  std::string token;
  auto flush = [&] {
    if (token.empty()) return false;
    pointer += "/" + token;
    token.clear();
    return true;
  };
  for (std::size_t i = 0; i < path.size(); ++i) {
    const char c = path[i];
    if (c == '.') {
      if (!flush()) return false;
    } else if (c == '[') {
      if (!token.empty() && !flush()) return false;
      const std::size_t close = path.find(']', i);
      if (close == std::string::npos || close == i + 1) return false;
      token = path.substr(i + 1, close - i - 1);
      if (token.find_first_not_of("0123456789") != std::string::npos) return false;
      if (!flush()) return false;
      i = close;
      if (i + 1 < path.size() && path[i + 1] == '.') ++i;
    } else if (c == '~' || c == '/') {
      return false;
    } else {
      token += c;
    }
  }
  if (!token.empty()) flush();
  return !pointer.empty();
}

// The --set edits, each "key.path=JSON value", applied to the parsed scene.
Result<void> applyOverrides(Json& root, const std::vector<std::string>& overrides) {
  for (const std::string& edit : overrides) {
    const std::size_t eq = edit.find('=');
    std::string pointer;
    if (eq == std::string::npos || !toPointer(edit.substr(0, eq), pointer))
      return Error{"--set " + edit + ": expected key.path=value, e.g. bodies[0].settings.iterations=29"};
    Json value;
    try {
      value = Json::parse(edit.substr(eq + 1));
    } catch (const Json::exception&) {
      value = edit.substr(eq + 1);  // a bare word is a string
    }
    try {
      const Json::json_pointer ptr(pointer);
      if (!root.contains(ptr.parent_pointer()) || !root[ptr.parent_pointer()].is_structured())
        return Error{"--set " + edit + ": " + edit.substr(0, eq) + " is not inside the scene"};
      root[ptr] = value;
    } catch (const Json::exception& e) {
      return Error{"--set " + edit + ": " + e.what()};
    }
  }
  return {};
}

std::string lineOf(const std::string& text, std::size_t byte) {
  if (text.empty()) return {};
  byte = std::min(byte, text.size() - 1);
  std::size_t b = text.rfind('\n', byte == 0 ? 0 : byte - 1);
  b = b == std::string::npos ? 0 : b + 1;
  std::size_t e = text.find('\n', byte);
  std::string line = text.substr(b, (e == std::string::npos ? text.size() : e) - b);
  if (line.size() > 120) line = line.substr(0, 120) + "...";
  return line;
}

Json vec3Json(const Vec3& v) { return Json::array({v.x(), v.y(), v.z()}); }

Result<Json> eventJson(const SceneEvent& e) {
  Json j = {{"step", e.step}};
  switch (e.kind) {
    case SceneEvent::Kind::AddRigid: {
      const RigidSpec& r = e.rigid;
      if (r.shape.kind != RigidShape::Kind::Sphere || r.rotation.coeffs() != Quat::Identity().coeffs())
        return Error{"a session can record only unrotated spheres joining the world (" + r.name + ")"};
      j["rigidBody"] = {{"name", r.name},
                        {"shape", {{"type", "sphere"}, {"radius", r.shape.radius}}},
                        {"mass", r.mass},
                        {"position", vec3Json(r.position)},
                        {"velocity", vec3Json(r.velocity)},
                        {"angularVelocity", vec3Json(r.angularVelocity)},
                        {"friction", r.friction},
                        {"restitution", r.restitution},
                        {"rollingFriction", r.rollingFriction},
                        {"ccd", r.ccd}};
      break;
    }
    case SceneEvent::Kind::Pin:
      j["pin"] = {{"body", e.body}, {"particle", e.particle}, {"velocity", vec3Json(e.velocity)}};
      break;
    case SceneEvent::Kind::Unpin: j["unpin"] = {{"body", e.body}, {"particle", e.particle}}; break;
    case SceneEvent::Kind::Settings: {
      Json s = {{"body", e.body}};
      if (e.iterations) s["iterations"] = *e.iterations;
      if (e.stiffness) s["stiffness"] = *e.stiffness;
      if (e.toughness) s["toughness"] = *e.toughness;
      j["settings"] = s;
      break;
    }
  }
  return j;
}

// A relative "file" under `object` made absolute against `folder` (a session file lives elsewhere).
void absoluteFile(Json& object, const char* key, const fs::path& folder) {
  if (!object.is_object() || !object.contains(key)) return;
  Json& holder = object[key];
  if (!holder.is_object() || !holder.contains("file") || !holder["file"].is_string()) return;
  const fs::path p(holder["file"].get<std::string>());
  if (!p.is_absolute()) holder["file"] = (folder / p).lexically_normal().string();
}

Result<std::string> readText(const std::string& path) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) return Error{path + ": cannot read the scene: " + ec.message()};
  if (size > kMaxSceneBytes) return Error{path + ": scene file larger than 16 MiB"};
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot open the scene"};
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

}  // namespace

Result<std::string> sessionSceneText(const Scene& scene, const std::vector<SceneEvent>& added, int frames) {
  auto text = readText(scene.path);
  if (!text) return Error{text.error()};
  Json root;
  try {
    root = Json::parse(text.value());
  } catch (const Json::exception& e) {
    return Error{scene.path + ": malformed JSON: " + e.what()};
  }
  if (Result<void> edited = applyOverrides(root, scene.overrides); !edited) return Error{edited.error()};
  const fs::path folder = fs::absolute(fs::path(scene.path)).parent_path();
  for (const char* list : {"bodies", "rigidBodies"})
    if (root.contains(list) && root[list].is_array())
      for (Json& item : root[list]) absoluteFile(item, list[0] == 'b' ? "mesh" : "shape", folder);
  Json merged = Json::array();
  const Json original = root.contains("events") ? root["events"] : Json::array();
  std::size_t i = 0, j = 0;
  // An event added at step k was applied before the scene's own events of step k (SceneWorld::schedule).
  while (i < original.size() || j < added.size()) {
    const bool takeAdded = j < added.size() && (i >= original.size() || added[j].step <= original[i].value("step", 0LL));
    if (takeAdded) {
      auto e = eventJson(added[j++]);
      if (!e) return Error{e.error()};
      merged.push_back(std::move(e).value());
    } else {
      merged.push_back(original[i++]);
    }
  }
  root.erase("duration");
  root["frames"] = frames;
  root["events"] = std::move(merged);
  root["comment"] = "a cleave-view session of " + fs::absolute(fs::path(scene.path)).lexically_normal().string() +
                    " (cleave-run replays it: --check with the session's trace)";
  return root.dump(2) + "\n";
}

std::string MeshSource::describe() const {
  std::ostringstream s;
  s.precision(17);
  switch (kind) {
    case Kind::File: s << "file " << file << " scale " << scale << " target " << targetVertices << " cell " << cellSize; break;
    case Kind::PaperDumbbell: s << "paperDumbbell"; break;
    case Kind::Dumbbell: s << "dumbbell " << ballRadius << ' ' << barRadius << ' ' << barLength << " cell " << cellSize; break;
    case Kind::Sphere: s << "sphere r " << radius << " cell " << cellSize; break;
    case Kind::Box: s << "box " << size.x() << ' ' << size.y() << ' ' << size.z() << " cell " << cellSize; break;
    case Kind::Capsule: s << "capsule r " << radius << " l " << length << " cell " << cellSize; break;
  }
  return s.str();
}

bool FrameSelection::at(int frame, int lastFrame) const {
  if (every > 0 && frame % every == 0) return true;
  if (last && frame == lastFrame) return true;
  return std::find(frames.begin(), frames.end(), frame) != frames.end();
}

Result<Scene> parseScene(const std::string& text, const std::string& scenePath, const std::vector<std::string>& overrides) {
  Json root;
  DuplicateKeyFinder duplicates;
  try {
    root = Json::parse(text, std::ref(duplicates));
  } catch (const Json::parse_error& e) {
    return Error{scenePath + ": malformed JSON: " + e.what() + "\n  near: " + lineOf(text, e.byte == 0 ? 0 : e.byte - 1)};
  } catch (const Json::exception& e) {
    return Error{scenePath + ": malformed JSON: " + e.what()};
  }
  if (!duplicates.first().empty())
    return Error{scenePath + ": " + duplicates.first() + ": key given twice (JSON would keep only the last one)"};
  if (Result<void> edited = applyOverrides(root, overrides); !edited) return Error{edited.error()};

  Context ctx;
  ctx.folder = fs::absolute(fs::path(scenePath)).parent_path();
  Scene scene;
  scene.path = scenePath;
  scene.overrides = overrides;
  JsonObject o(root, "", ctx.errors);
  o.allow("comment");
  o.allow("description");
  scene.name = o.string("name", fs::path(scenePath).stem().string());
  scene.timeStep = o.number("timeStep", scene.timeStep, 1e-5, 1);
  scene.substeps = o.integer("substeps", scene.substeps, 1, kMaxSubsteps);
  if (o.has("duration") && o.has("frames")) ctx.errors.add("frames", "give \"duration\" or \"frames\", not both");
  if (o.has("frames")) {
    scene.frames = o.integer("frames", scene.frames, 1, kMaxFrames);
  } else {
    const double duration = o.number("duration", 1, 1e-5, 3600);
    // The frames a duration implies are bounded as "frames" and --frames are (run_limits.h).
    const double frames = std::round(duration / scene.timeStep);
    if (frames > kMaxFrames) {
      ctx.errors.add("duration", "implies " + std::to_string(static_cast<long long>(frames)) + " frames at timeStep " +
                                     std::to_string(scene.timeStep) + " s, more than the limit of " +
                                     std::to_string(kMaxFrames));
      scene.frames = 1;
    } else {
      scene.frames = std::max(1, static_cast<int>(frames));
    }
  }
  scene.gravity = o.vec3("gravity", scene.gravity, 1e4);

  if (const Json* bodies = o.child("bodies")) {
    if (!bodies->is_array()) {
      ctx.errors.add("bodies", "must be a list of body objects");
    } else {
      for (std::size_t i = 0; i < bodies->size() && scene.bodies.size() <= kMaxBodies; ++i)
        readBody((*bodies)[i], indexPath("bodies", i), scene, ctx, scene.bodies);
    }
  }
  // A colliding body's substep must let the proxies' contacts hold it (bullet::maxCouplingStep).
  for (const BodySpec& b : scene.bodies) {
    if (!b.collide) continue;
    const Vec3 g = b.coupling.useWorldGravity ? scene.gravity : b.settings.gravity;
    if (const Result<void> step = bullet::validateCouplingStep(scene.timeStep / scene.substeps, g, b.coupling); !step) {
      ctx.errors.add("timeStep", "timeStep / substeps, for " + b.keyPath + " (" + b.name + "): " + step.error());
      break;
    }
  }
  if (const Json* rigids = o.child("rigidBodies")) {
    if (!rigids->is_array() || rigids->size() > kMaxRigids) {
      ctx.errors.add("rigidBodies", "must be a list of at most " + std::to_string(kMaxRigids) + " rigid body objects");
    } else {
      for (std::size_t i = 0; i < rigids->size(); ++i)
        scene.rigids.push_back(readRigid((*rigids)[i], indexPath("rigidBodies", i), i, ctx));
    }
  }
  if (scene.bodies.empty() && scene.rigids.empty() && ctx.errors.empty())
    ctx.errors.add("bodies", "the scene has no bodies and no rigid bodies");
  scene.events = readEvents(o, scene, ctx);
  scene.outputs = readOutputs(o);
  o.finish();

  if (!ctx.errors.empty()) {
    std::string msg = scenePath + ": " + std::to_string(ctx.errors.messages.size()) + " problem(s):";
    for (const std::string& m : ctx.errors.messages) msg += "\n  " + m;
    return Error{msg};
  }
  return scene;
}

Result<Scene> loadScene(const std::string& scenePath, const std::vector<std::string>& overrides) {
  auto text = readText(scenePath);
  if (!text) return Error{text.error()};
  return parseScene(text.value(), scenePath, overrides);
}

}  // namespace cleave::run
