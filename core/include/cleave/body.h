// Body: one simulated instance of a BodyAsset — particle state, current clusters, and the step.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "cleave/body_asset.h"
#include "cleave/contact.h"
#include "cleave/fracture.h"
#include "cleave/result.h"
#include "cleave/settings.h"
#include "cleave/tasks.h"

namespace cleave {

// Wall time spent per phase in the last step (ms) and work counters, for benchmarks and tests.
struct StepStats {
  double predictMs = 0;
  double shapeMatchingMs = 0;
  double fractureDetectionMs = 0;
  double splittingMs = 0;
  double divisionMs = 0;              // tetrahedra division of the split clusters' pieces (part of splittingMs)
  double fractureVerticesMs = 0;
  double surfaceRebuildMs = 0;
  double plasticityMs = 0;
  std::int64_t clustersMatched = 0;   // cluster solves done (clusters × iterations)
  std::int64_t clustersTested = 0;    // clusters examined for fracture
  int clustersSplit = 0;              // clusters split this step
  int cracks = 0;                     // crack planes this step
  int piecesDivided = 0;              // pieces the cracks divided this step
  int cracksDeferred = 0;             // clusters past the deformation limit left to later steps by the budget
  int piecesDeferred = 0;             // of those, left because the step's division budget was used up
  int piecesKeptWhole = 0;            // crossed pieces not divided: their tet held the bound on pieces per tet
  int pinchedFacesLeft = 0;           // surface faces left sharing a surface edge by this step's topology pass:
                                      // some fragment's surface is not closed; 0 (checked by tests)
  int pinchVerticesSplit = 0;         // surface vertices added where faces between groups pinched an edge
  int contactsIgnored = 0;            // contacts of the step refused (see ParticleContact)
};

// Bounds on state a caller or a snapshot may set; beyond them values are rejected, not simulated.
constexpr double kMaxCoordinate = 1e12;  // m
constexpr double kMaxSpeed = 1e9;        // m/s
constexpr double kMaxForce = 1e20;       // N
constexpr double kMinTimeStep = 1e-9;    // s; Body::step refuses smaller (or non-finite) steps
constexpr double kMaxTimeStep = 1.0;     // s; and larger ones

struct BodyState;  // internal (core/src/body/body_state.h)

class Body {
 public:
  // Places the rest shape at `transform` (rotation + translation) with zero velocity.
  static Result<Body> create(std::shared_ptr<const BodyAsset> asset, const BodySettings& settings,
                             const Eigen::Isometry3d& transform = Eigen::Isometry3d::Identity());
  Body(Body&&) noexcept;
  Body& operator=(Body&&) noexcept;
  Body(const Body&);  // deep copy of the state; the asset is shared
  Body& operator=(const Body&);
  ~Body();

  // Advances by dt seconds. Returns an error naming the problem, with the state unchanged, for a dt
  // outside [kMinTimeStep, kMaxTimeStep] or not finite, and for a frozen body. Never throws for numeric
  // reasons: if the state turns non-finite the step is undone, the body is frozen (see isFrozen())
  // and the error says so.
  Result<void> step(double dt, TaskSystem& tasks = serialTaskSystem());
  // The same with contacts, enforced after every shape-matching pass (see ParticleContact): the
  // particles touching them stop at once while the rest of the body catches up through its clusters.
  Result<void> step(double dt, std::span<const ParticleContact> contacts, TaskSystem& tasks = serialTaskSystem());
  // Contacts with moving obstacles over the step's BodySettings::substeps: called after each substep k
  // (0-based) with the impulse each contact gave its particle in it (N·s, in the contacts' order), it
  // returns the contacts of substep k + 1 (after the last: unused), e.g. with each obstacle moved on
  // by its velocity and the pushes so far. They must be as many as given (else the body is frozen
  // there, with an error) and are checked again as the step's own. It may read the body, not change it.
  using SubstepContacts = std::function<std::span<const ParticleContact>(int substep, std::span<const Vec3> impulses)>;
  Result<void> step(double dt, std::span<const ParticleContact> contacts, const SubstepContacts& afterSubstep,
                    TaskSystem& tasks = serialTaskSystem());
  // The impulse each contact of the last step gave its particle (N·s, world; zero for one that never
  // pushed or was ignored), in the order given: an obstacle takes the opposite.
  std::span<const Vec3> contactImpulses() const;

  const BodyAsset& asset() const { return *asset_; }
  const std::shared_ptr<const BodyAsset>& assetPtr() const { return asset_; }
  const BodySettings& settings() const { return settings_; }
  // Changes settings that need no re-cook (iterations, stiffness, gravity, thresholds, ...).
  Result<void> setSettings(const BodySettings& settings);

  int particleCount() const;
  std::span<const Vec3> positions() const;   // m
  std::span<const Vec3> velocities() const;  // m/s
  std::span<const double> masses() const;    // kg (the asset's; fracture never changes them)
  double totalMass() const { return asset_->totalMass; }

  // Setters refuse (and change nothing for) an out-of-range particle index or a non-finite or
  // out-of-bounds value (kMaxCoordinate, kMaxSpeed, kMaxForce), with a message naming it.
  Result<void> setPosition(int particle, const Vec3& x);    // m
  Result<void> setVelocity(int particle, const Vec3& v);    // m/s
  Result<void> addVelocity(int particle, const Vec3& dv);   // m/s
  Result<void> setAllVelocities(const Vec3& v);             // m/s
  // Force applied during the next step only (N), in addition to gravity.
  Result<void> addForce(int particle, const Vec3& f);
  // A pinned particle ignores forces and clusters and moves with its prescribed velocity (m/s).
  Result<void> pin(int particle, const Vec3& velocity = Vec3::Zero());
  Result<void> unpin(int particle);
  bool isPinned(int particle) const;  // by pin()
  // Other reasons a host holds a particle out of the solve, each set and cleared on its own: an asleep
  // particle stays where it is; a carried one stays put in the step and is placed by the host
  // (setPosition), e.g. following a rigid body. Asleep or carried overrides a pin's velocity.
  enum class Hold : std::uint8_t { Asleep = 2, Carried = 4 };
  Result<void> setHeld(int particle, Hold reason, bool held);
  bool isHeld(int particle) const;  // pinned, asleep or carried: ignores forces and clusters

  // Current clusters (changes when fracture splits them) and their latest rotation and centre. The
  // references and spans are valid until the next step (a split may rewrite the table in place).
  const Clusters& clusters() const;
  std::span<const Mat3> clusterRotations() const;
  std::span<const Vec3> clusterCentres() const;

  Vec3 linearMomentum() const;                     // kg·m/s
  Vec3 angularMomentum(const Vec3& origin) const;  // kg·m²/s
  double kineticEnergy() const;                    // J
  Vec3 centreOfMass() const;                       // m

  // Clusters broken in the last step, in deterministic order (most stretched first).
  std::span<const FractureEvent> fractureEvents() const;
  // The closed surface of every fragment, with fracture faces tagged; built on first use when
  // fracture surfaces are off, kept current by each step when they are on.
  const BodySurface& surface() const;
  // Closed components of the surface (1 until something breaks off). A particle group whose pieces
  // meet only at a node or an edge shows as several, so this may exceed the particle group count.
  int surfaceFragmentCount() const;
  // Groups of particles still joined by clusters (the pieces that move as one).
  std::vector<int> particleGroupIds(int* groupCount = nullptr) const;
  // The tet pieces a crack divides are built at the first crack (a body that never breaks does not
  // hold them), so that step pays for the build and the first splits for first touching the memory they
  // grow into. Call this at load time to pay it now instead: it builds the pieces, gives the body its own
  // copy of the cluster table, and touches room for growth (kPrepareHeadroom in body.cpp) in the piece,
  // face, surface and split arrays, memory the body then holds from load on, whether it breaks or not.
  // Results are bit-identical either way. Does nothing when fracture or fracture surfaces are off, or
  // when done.
  void prepareFracture();

  // True after a non-finite or out-of-bounds state was caught (the step that produced it is undone,
  // velocities and forces are zeroed); the body no longer moves.
  bool isFrozen() const;
  std::int64_t stepCount() const;
  const StepStats& lastStepStats() const;

  // The whole mutable state as bytes; restoring it continues bit-identically.
  std::vector<std::uint8_t> saveState() const;
  // Rejects data from another asset, truncated or corrupted data, with a message.
  Result<void> restoreState(std::span<const std::uint8_t> bytes);
  // FNV-1a hash of positions, velocities and cluster topology (for determinism tests and traces).
  std::uint64_t stateHash() const;

 private:
  friend struct BodyInternals;  // the state's accessor inside the core (not installed)
  Body(std::shared_ptr<const BodyAsset> asset, const BodySettings& settings);
  void freeze();
  std::shared_ptr<const BodyAsset> asset_;
  BodySettings settings_;
  std::unique_ptr<BodyState> state_;
};

}  // namespace cleave
