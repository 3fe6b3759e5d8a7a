// FractureBody: a cleave body living in a Bullet world as a btActionInterface plus dynamic proxies.
//
// By default each fragment (particle group) is one dynamic proxy btRigidBody whose shape is a
// btCompoundShape of convex hulls, one per rest-space region (proxy_regions.h), with the fragment's mass
// and inertia.
// Why one rigid proxy per fragment and not one per region: independent region proxies let Bullet stop
// only the touching region while the core moves the rest of the fragment afterwards, so resting bodies
// sink into the ground and a body resting on top can fall through; one proxy per fragment gives Bullet
// the right mass ratios in one solve and rests exactly on the margin, while the regions still give
// non-convex fragments a tight collision shape.
//
// Coupling (once per Bullet internal substep, in updateAction, i.e. after Bullet integrated):
//  1. read each proxy's velocity minus what was written last substep (the impulses Bullet's solver
//     applied: contacts, joints, user impulses) and spread it over the fragment's particles as
//     dv + dω × (x − c); a position-only correction Bullet made (split impulse, CCD clamp) is applied to
//     the fragment's particles as the same rigid displacement;
//  2. step the core body (gravity = the world's, by default);
//  3. if fracture changed the particle groups, rebuild the proxies (old ones leave the world first);
//  4. write each proxy back from its particles: transform = (centre of mass, best-fit rotation · rest
//     principal axes), region hull points in that frame, mass and principal inertia, linear velocity
//     = mass-weighted mean + g·dt (the next substep's gravity, which the core applies before Bullet's
//     solver could see it: without it resting bodies sink by g·dt² per substep), ω = I⁻¹·L.
// Proxies have world gravity off, zero damping and no gyroscopic term, so between two updateActions
// only Bullet's constraint solver changes their velocity.
//
// Sleeping: a fragment whose proxy Bullet has deactivated is pinned (its particles keep still,
// velocity zero) and its proxy is no longer written; when Bullet wakes it (a contact) the fragment
// moves again. When every fragment sleeps the core step is skipped altogether.
//
// Quarantine: when the core freezes the body (a non-finite or out-of-bounds state, Body::isFrozen()),
// the plugin stops stepping and writing it, turns its proxies into static objects at their last finite
// transforms and raises the freeze event (isFrozen(), frozeThisFrame()); the world keeps stepping.
//
// Debris (BulletCouplingSettings::debrisMaxParticles > 0): after a substep's fracture (and at creation)
// each fragment with at most that many particles and no user pin is handed off to a plain btRigidBody:
// a btConvexHullShape of its particles in its principal frame at its centre of mass, its exact mass and
// the principal inertia of its particles, linear velocity = the particles' mass-weighted mean and
// ω = I⁻¹·L of the particles (so linear and angular momentum carry over up to float rounding), world
// gravity on, the settings' friction, restitution, margin, CCD, sleeping thresholds and filter
// group/mask. The fragment loses its proxy; its particles stay in the core body, pinned, and are placed
// every substep (before the core step, so the surface follows) at the rigid body's transform times their
// hand-off offsets; from the substep after the hand-off their velocities() are the rigid body's point
// velocities (in the hand-off substep they are still the core's, which the rigid body's momentum
// equals). So positions(), particlePosition(), aabb(), the body's surface, particleGroupIds() and
// groupTransform() keep reporting the fragment where the rigid body is. Debris never breaks or
// returns to the core body; it leaves the world with the FractureBody. A frozen (quarantined) body no
// longer moves its debris particles; the debris bodies stay ordinary rigid bodies.
//
// Proxies carry userPointer = this FractureBody and userIndex = proxy index (proxyFragment gives its
// fragment), so contact callbacks can find the body. Fragments of one body collide with each other and with
// everything else under the settings' filter group/mask; with BulletCouplingSettings::particleContacts two
// fragments meet at the particles of the one lower along gravity (without gravity, the lower-indexed) and
// the other's proxy (docs/coupling.md), not in Bullet's solve.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <BulletDynamics/Dynamics/btActionInterface.h>
#include <BulletDynamics/Dynamics/btDiscreteDynamicsWorld.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>

#include "cleave/body.h"
#include "cleave/bullet/coupling_settings.h"
#include "cleave/bullet/precision.h"
#include "cleave/bullet/proxy_regions.h"
#include "cleave/result.h"
#include "cleave/tasks.h"

namespace cleave::bullet {

class FractureBodyGroup;
struct ContactScratch;  // the contact query's working arrays (plugin/src/particle_contacts.h)

// One broken cluster, from the core's events of the substep it happened in (Box2D style).
struct FractureEvent {
  int cluster;         // the cluster that broke (index before the split)
  btVector3 position;  // m, world: crack plane point (the cluster's centre)
  btVector3 normal;    // unit, world: crack plane normal
  btScalar stretch;    // σ₁ − 1 of the cluster when it broke (dimensionless)
  btScalar impulse;    // N·s: |impulse| Bullet's solver gave the proxy holding the cluster that substep
  int clustersSplit;   // clusters split by this crack (the broken one and its neighbours)
};

class FractureBody : public btActionInterface {
 public:
  // Creates the core body at `transform` (rotation + translation) and its proxies (not yet in a world).
  static Result<std::unique_ptr<FractureBody>> create(std::shared_ptr<const BodyAsset> asset,
                                                      const BodySettings& bodySettings,
                                                      const BulletCouplingSettings& coupling,
                                                      const btTransform& transform);
  ~FractureBody() override;  // removes itself from its world first
  FractureBody(const FractureBody&) = delete;
  FractureBody& operator=(const FractureBody&) = delete;

  // Adds the proxies (deterministic order: by fragment) and then this action. A body is in one world at a time.
  void addToWorld(btDiscreteDynamicsWorld* world);
  // Removes the proxies and then this action; the world may be deleted afterwards.
  void removeFromWorld();
  btDiscreteDynamicsWorld* world() const { return world_; }

  // btActionInterface: called by the world once per internal substep.
  void updateAction(btCollisionWorld* world, btScalar dt) override;
  // The body's surface edges (exterior grey, fracture faces red) and cluster centres as small crosses.
  void debugDraw(btIDebugDraw* drawer) override;

  // The core solver's task system for this body's steps (default: serial). Must outlive the body.
  // In a FractureBodyGroup the group's task system is used instead.
  void setTaskSystem(TaskSystem& tasks) { tasks_ = &tasks; }
  // The group stepping this body (its own updateAction then does nothing), or null.
  FractureBodyGroup* group() const { return group_; }
  // Builds now what the first crack would otherwise build in its step (Body::prepareFracture).
  void prepareFracture() { body_.prepareFracture(); }

  // --- Queries -------------------------------------------------------------------------------------
  const Body& body() const { return body_; }
  // Pins a particle to move at `velocity` (m/s, world frame) — a grip or a kinematic pull — while
  // the body keeps colliding; the pin survives sleeping and fracture. Refuses, with a message, bad
  // indices or values and debris particles (they follow their rigid body).
  Result<void> pin(int particle, const btVector3& velocity = btVector3(0, 0, 0));
  Result<void> unpin(int particle);
  // Changes the core body's settings that need no re-cook (Body::setSettings: iterations, stiffness,
  // fracture thresholds, ...); the gravity stays the world's.
  Result<void> setSettings(const BodySettings& settings);
  // Sets the body moving rigidly: every particle not held or debris gets v + ω × (x − c) (m/s and rad/s,
  // world; c the body's centre of mass), and the proxies are written to match. Refuses non-finite values.
  Result<void> setVelocity(const btVector3& linear, const btVector3& angular = btVector3(0, 0, 0));
  int particleCount() const { return body_.particleCount(); }
  std::span<const Vec3> positions() const { return body_.positions(); }  // m, world, double
  btVector3 particlePosition(int particle) const;                           // m, world
  btScalar totalMass() const { return btScalar(body_.totalMass()); }      // kg
  void aabb(btVector3& aabbMin, btVector3& aabbMax) const;                // m, of the particles
  // Fragments here are particle groups: the particles still joined by clusters, which move as one
  // (Body::surfaceFragmentCount counts closed surface components instead).
  int particleGroupCount() const { return regions_.groupCount; }
  const std::vector<int>& particleGroupIds() const { return groups_; }  // group of each particle
  // Centre of mass of the group's particles + the rotation closest to its clusters' mean rotation.
  btTransform groupTransform(int group) const;
  bool isGroupSleeping(int group) const;

  // Proxies, ordered by fragment then region (for inspection, tests and user contact filtering).
  // Valid until the next rebuild (fracture), see proxyRebuildCount().
  const ProxyRegions& regions() const { return regions_; }
  int proxyCount() const { return static_cast<int>(proxies_.size()); }
  const btRigidBody* proxy(int index) const { return proxies_[index].body.get(); }
  btRigidBody* proxy(int index) { return proxies_[index].body.get(); }
  const btCompoundShape* proxyShape(int index) const { return proxies_[index].shape.get(); }
  int proxyFragment(int index) const { return proxies_[index].group; }
  std::int64_t proxyRebuildCount() const { return rebuilds_; }  // times fracture rebuilt the proxies
  const BulletCouplingSettings& couplingSettings() const { return coupling_; }
  // With BulletCouplingSettings::particleContacts: the contacts of the last substep (the core's input; of
  // its last contact substep when it took several) and the impulse each gave its particle (N·s,
  // Body::contactImpulses), and the wall time of finding them over the substep (ms; broadphase, narrow
  // phase and the compression lock with its second query; the core's enforcement is in its step).
  const std::vector<ParticleContact>& particleContacts() const { return contacts_; }
  double contactQueryMs() const { return contactQueryMs_; }
  // The contact substeps the last Bullet substep took (BulletCouplingSettings::contactTravel; 1 when no fast
  // dynamic body was near). A substep over kMaxTimeStep is split too, with either coupling.
  int contactSubstepCount() const { return contactSubsteps_; }

  // Fracture events of the substeps since the last clearFractureEvents(), in deterministic order
  // (substep, then the core's order: most stretched first). Call clearFractureEvents() once per frame;
  // it also resets frozeThisFrame() and debrisEvents().
  const std::vector<FractureEvent>& fractureEvents() const { return events_; }
  void clearFractureEvents() {
    events_.clear();
    debrisEvents_.clear();
    frozeThisFrame_ = false;
  }

  // --- Debris --------------------------------------------------------------------------------------
  // Rigid bodies the debris fragments were handed off to, in hand-off order (deterministic: substep,
  // then fragment index). They carry userPointer = this FractureBody, userIndex = -1 (proxies have
  // their index there) and userIndex2 = their debris index. Owned by this body, valid while it lives.
  int debrisCount() const { return static_cast<int>(debris_.size()); }
  const btRigidBody* debris(int index) const { return debris_[index].body.get(); }
  btRigidBody* debris(int index) { return debris_[index].body.get(); }
  // The debris index a particle was handed off to, or -1 while it belongs to the deformable body.
  int particleDebris(int particle) const {
    return particle >= 0 && particle < static_cast<int>(particleDebris_.size()) ? particleDebris_[particle] : -1;
  }
  // The hand-off event: debris indices handed off since the last clearFractureEvents() (in hand-off
  // order), so a game that clears its events once per frame sees each hand-off in exactly one frame.
  const std::vector<int>& debrisEvents() const { return debrisEvents_; }

  // --- Quarantine ----------------------------------------------------------------------------------
  // The core body froze (Body::isFrozen(): its state turned non-finite or out of bounds, the step was
  // undone and its velocities zeroed). From that substep on the body is neither stepped nor written,
  // and its proxies are out of the simulation: each is a static object (mass 0, zero velocity) at its
  // last written transform, so other bodies still collide with it and nothing non-finite reaches the
  // world (a proxy whose transform is not finite leaves the world instead). There is no thaw: replace
  // the body (e.g. from a saved state) if the game needs it back.
  bool isFrozen() const { return frozen_; }
  // The freeze event: true from the substep in which the body froze until the next clearFractureEvents(),
  // so a game that clears its events once per frame sees it in exactly one frame.
  bool frozeThisFrame() const { return frozeThisFrame_; }

 private:
  struct Proxy {
    std::vector<std::unique_ptr<btConvexHullShape>> hulls;  // one per region of the fragment
    std::unique_ptr<btCompoundShape> shape;
    std::unique_ptr<btRigidBody> body;
    int group = 0;                  // fragment
    int regionBegin = 0, regionEnd = 0;  // the regions it covers (contiguous, one fragment)
    double mass = 0;                // kg
    Vec3 restCentre = Vec3::Zero();      // m
    Mat3 restFrame = Mat3::Identity();   // principal axes of the rest inertia
    Vec3 centre = Vec3::Zero();     // m, centre of mass at the last write (double)
    btTransform writtenTransform;   // what was written, to tell Bullet's changes from ours
    btVector3 writtenLinear{0, 0, 0};   // m/s, as written
    btVector3 writtenAngular{0, 0, 0};  // rad/s, as written
    // As read before the core step: another cleave body's particles may push the proxy before it is
    // written again (FractureBodyGroup), and that push must reach the particles.
    btTransform readTransform = btTransform::getIdentity();
    btVector3 readLinear{0, 0, 0}, readAngular{0, 0, 0};
    bool outOfWorld = false;        // quarantined with a non-finite transform: never added to a world
  };

  struct Debris {
    std::unique_ptr<btConvexHullShape> shape;
    std::unique_ptr<btRigidBody> body;
    std::vector<int> particles;
    std::vector<Vec3> offsets;  // m: each particle in the rigid body's frame at the hand-off
    Mat3 fragmentRotation = Mat3::Identity();  // groupTransform's rotation at the hand-off
    Mat3 bodyRotation = Mat3::Identity();      // the rigid body's rotation at the hand-off
  };

  friend class FractureBodyGroup;
  FractureBody(Body body, const BulletCouplingSettings& coupling);
  // updateAction in two halves around the core step (stepCore): before, reading Bullet (false: no core
  // step this substep, the body sleeps or is frozen), and after, writing Bullet.
  bool beforeCoreStep(btScalar dt);
  void afterCoreStep(btScalar dt);
  void handOffDebris();      // groups_ → new debris bodies (before buildProxies); added when in a world
  void handOff(const std::vector<int>& particles);
  bool followDebris();       // places debris particles at their bodies; true if any debris body is active
  void setDebrisVelocities();  // after the core step: debris particles report their body's point velocities
  bool isDebrisGroup(int group) const;
  void buildProxies();    // from groups_ (regions_, shapes, bodies, ignore pairs); not in a world
  void retireProxies();   // leaves the world; kept in retired_ until the next beforeCoreStep
  void addProxiesToWorld();
  void addProxy(int group, int regionBegin, int regionEnd);
  void readProxy(int index, btScalar dt);
  void writeProxy(int index);
  void takeLatePush(int index);  // a push on proxy `index` since readProxy reaches its particles
  // The push on `proxy` since its last read moves `particles` with it (velocity and pose); N·s taken.
  double takePush(Proxy& proxy, std::span<const int> particles);
  void takeRetiredPushes();  // pushes on retired proxies go to the particles they covered; then deleted
  bool refreshSleeping();  // holds or releases fragments as Bullet sleeps or wakes them; false when all sleep
  void refreshGroupsAfterFracture();
  // The single place fracture events are produced: fills events_ from the core's last step.
  void collectFractureEvents();

  void findContacts(btScalar dt);  // contacts_ for the coming step (particleContacts)
  void pushMovers(btScalar dt);    // the contacts' opposite impulses to the dynamic bodies they touch
  void rememberPushedFaces();      // pushedFaces_ from the last core step
  std::vector<int> fragmentOrder() const;  // ContactQuery::fragmentOrder: by height along gravity
  void leaveOutSplitInside();      // drops contacts of particles a fracture left inside another fragment's proxy
  // Before a core step: the compression locks of the contacts found (compression_lock.h) to the bodies and
  // fragments, then the contacts found again (the bodies moved); false when none acted.
  bool lockCompression(btScalar dt);
  void measureGroupVelocities(double h);  // groupVelocity_ before a core substep of h seconds
  // The core step over dt with contacts_ (substep_pushes.cpp): startPushes, then Body::step with
  // pushInSubstep between its substeps (the hook, empty when no contact is with a dynamic body).
  void startPushes(double dt);
  std::span<const ParticleContact> pushInSubstep(int substep, std::span<const Vec3> impulses);
  Body::SubstepContacts substepHook();
  void stepCore(double dt);
  void ignoreAtProxies(const btCollisionObject* object);  // the proxies leave it to the particles
  void forgetObjectsGone();  // particleObjects_ no longer in the world leave it and the proxies' ignore lists
  int contactSubstepsNeeded(btScalar dt) const;  // contact_substeps.cpp
  bool stepInSubstepsIfNeeded(btScalar dt);      // after beforeCoreStep; true when it stepped the substep
  void stepInContactSubsteps(btScalar dt, int count);
  void advanceProxies(double h);  // each contact substep: the proxies to their poses at its end
  void quarantine();  // the core froze: proxies become static (or leave the world), the freeze event is set
  Body body_;
  BulletCouplingSettings coupling_;
  // Creation order (process-wide): of two cleave bodies with particle contacts, the one created first
  // meets the other's proxies at its particles.
  const std::uint64_t serial_;
  TaskSystem* tasks_ = &serialTaskSystem();
  FractureBodyGroup* group_ = nullptr;
  btDiscreteDynamicsWorld* world_ = nullptr;
  std::vector<int> groups_;  // particle group per particle
  ProxyRegions regions_;
  std::vector<Proxy> proxies_;
  // Proxies a fracture replaced in the last substep, out of the world, with the particles each covered:
  // another body that found one before the fracture may still push it in that substep.
  struct RetiredProxy {
    Proxy proxy;
    std::vector<int> particles;
  };
  std::vector<RetiredProxy> retired_;
  std::vector<std::uint8_t> groupSleeping_;  // #groups: pinned because Bullet deactivated its proxies
  std::vector<double> proxyImpulse_;  // #proxies N·s: |impulse| read from each proxy this substep
  std::vector<int> regionProxy_;      // #R proxy of each region
  Vec3 gravityAhead_ = Vec3::Zero();  // m/s: g·dt of the last substep, pre-applied to written velocities
  std::int64_t rebuilds_ = 0;
  std::vector<FractureEvent> events_;
  std::vector<Debris> debris_;
  std::vector<int> particleDebris_;  // #particles: debris index or -1
  std::vector<int> debrisEvents_;
  bool frozen_ = false;
  bool frozeThisFrame_ = false;
  std::vector<ParticleContact> contacts_;
  std::vector<btRigidBody*> contactMovers_;  // per contact: the dynamic body it is with, or nullptr
  std::unique_ptr<ContactScratch> contactScratch_;  // kept between queries; made at the first
  ContactScratch& contactScratch();
  std::vector<Vec3> groupVelocity_;          // m/s per fragment: its mean velocity the substep starts from
  // Each dynamic body the contacts touch, over the core substeps of one step (substep_pushes.cpp): where
  // the coming substep sees it, and the pushes so far, applied to it once after the step (pushMovers).
  struct MoverMotion {
    btRigidBody* body = nullptr;
    Vec3 velocity, spin;                       // m/s, rad/s: in the coming substep
    Vec3 endCentre;                            // where Bullet left it: the contacts were found there
    Mat3 endRotation;
    Vec3 shift = Vec3::Zero();                 // m: its move from there to the coming substep's end
    Mat3 turn = Mat3::Identity();
    Mat3 inverseInertia;                       // world, as Bullet's at the step's start
    Vec3 linear = Vec3::Zero(), angular = Vec3::Zero();  // N·s, N·m·s: all substeps' pushes
    Vec3 lastLinear = Vec3::Zero(), lastAngular = Vec3::Zero();  // the last substep's (its pose not yet moved)
  };
  std::vector<MoverMotion> moverMotion_;
  std::vector<int> contactMotion_;            // per contact: its index in moverMotion_, or -1
  std::vector<ParticleContact> contactsFound_;  // contacts_ as found, at the bodies' end poses
  int coreSubsteps_ = 1;                        // of the step being taken
  double coreStep_ = 0;                         // s: its length
  std::vector<const btCollisionObject*> particleObjects_;  // handled at the particles, ignored by the proxies
  double contactQueryMs_ = 0;
  std::vector<btRigidBody*> nearMovers_;  // dynamic bodies the last contact query found near a fragment
  // (body, boundary face) of the face contacts that pushed in the last core step: they keep their side.
  std::vector<std::pair<const btRigidBody*, int>> pushedFaces_;
  std::vector<int> contactFace_;  // per face contact id (ParticleContact::face): its boundary face
  // (particle, fragment) sorted: particles inside another fragment's proxy when a fracture built it; they do
  // not meet it until they are out. Found at the first contact query after the fracture (freshProxies_).
  std::vector<std::pair<int, int>> splitInside_;
  bool freshProxies_ = false;
  int contactSubsteps_ = 1;
  // Dynamic bodies whose contacts pushed the particles in this Bullet substep, and in the last one with its
  // contact substep count: a body pressing the particles does not get finer substeps (contact_substeps.cpp).
  std::vector<const btRigidBody*> pushingMovers_;
  std::vector<std::pair<const btRigidBody*, int>> loadingMovers_;
};

// Turns on Bullet's multipoint contact manifolds for the convex–convex and convex–plane pairs of the
// whole world (btDefaultCollisionConfiguration::setConvexConvexMultipointIterations 3 and 3, and
// setPlaneConvexMultipointIterations 8 and 4), and for convex hulls on static planes (the proxies) its own
// manifold: the lowest vertex and the lowest along eight tilts 45° apart (a set mirror-symmetric about both
// horizontal axes), each reported straight below the vertex, where Bullet's tilted queries put the point
// up to margin·sin(tilt) aside and a hull on one vertex (a sphere's pole) kept only the last, lopsided one.
// Call once after creating the world. Without it Bullet adds one contact point per substep to a hull's
// manifold, so a proxy landing flat touches at one corner first and a symmetric drop ends turned and
// shifted (docs/limits.md). The world's other convex bodies get the fuller manifolds too. False where the
// world's configuration is not a btDefaultCollisionConfiguration (nothing changed) or its algorithm pool
// is too small for the hull–plane algorithm (Bullet's multipoint settings only).
bool enableMultipointContacts(btDiscreteDynamicsWorld& world);

}  // namespace cleave::bullet
