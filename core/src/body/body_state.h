// BodyState: the mutable per-instance state of a Body, as structure-of-arrays.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "cleave/body.h"
#include "cleave/clusters.h"
#include "body/step_scratch.h"
#include "clusters/cluster_rest.h"
#include "fracture/dropped_on_copy.h"
#include "fracture/fracture_step.h"
#include "solver/contacts.h"
#include "solver/group_motion.h"
#include "solver/shape_matching.h"
#include "solver/work_blocks.h"

namespace cleave {

struct BodyState {
  // Particles (#V each).
  std::vector<Vec3> x;            // positions (m)
  std::vector<Vec3> v;            // velocities (m/s)
  std::vector<Vec3> force;        // external force for the next step (N)
  std::vector<std::uint8_t> held;  // why each particle is out of the solve: kHeldByPin | Body::Hold bits (0: free)
  std::vector<Vec3> pinVelocity;   // m/s, of a pin (a held particle moves with it only when held by a pin alone)

  // Clusters as they are now: the asset's own table (shared, through the aliasing constructor) until
  // the first split replaces it with the body's; never modified in place, so copies of a body share it.
  std::shared_ptr<const Clusters> clusters;
  ParticleMemberships memberships;
  ClusterRest clusterRest;
  std::vector<Quat> warmRotation;  // #C last rotation, warm start of the quaternion method
  std::vector<Mat3> rotation;      // #C
  std::vector<Vec3> centre;        // #C current centre (m)
  // The step's loops in blocks of about equal work (see WorkBlocks), for the clusters and memberships above.
  WorkBlocks workBlocks;
  // The particle nearest the body's rest centroid: Body::step works relative to its position (and
  // the goal frames to its rest position), so the solver's sums stay at the body's half-size.
  int referenceParticle = 0;
  // The particle groups of `clusters` (particleGroups).
  std::vector<int> group;  // #V
  int groupCount = 0;
  // Ductile mode (empty until plasticity first runs): plastic deformation Fᵖ of each cluster's rest
  // shape and its accumulated plastic strain.
  std::vector<Mat3> plastic;
  std::vector<double> plasticStrain;

  FractureState fracture;

  // Body::step's per-step arrays (positions in flight, goal frames, contact tables): not copied.
  DroppedOnCopy<StepScratch> scratch;

  // The last step's impulse of each of its contacts (N·s; Body::contactImpulses).
  std::vector<Vec3> contactImpulse;

  std::int64_t stepCount = 0;
  bool frozen = false;
  StepStats stats;

  // Rebuilds the derived cluster arrays after `clusters` changed. With `carriedFrom` (cluster splitting
  // without plastic shapes: cluster c was cluster carriedFrom[c] of `previous`, or is new where −1) the
  // rest data of the carried clusters are copied from clusterRest instead of recomputed (same values),
  // and the reference particle (a function of the rest positions alone) is kept.
  void refreshClusterData(const std::vector<Vec3>& rest, const std::vector<double>& mass,
                          const std::vector<int>* carriedFrom = nullptr, const Clusters* previous = nullptr);
};

}  // namespace cleave
