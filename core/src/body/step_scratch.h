// StepScratch: what Body::step computes and uses within one step, never read after it. A body keeps it
// between steps only so that its buffers are not reallocated; copies and snapshots of the body leave it
// out (BodyState holds it as DroppedOnCopy), and a copy's first step sizes it afresh.
#pragma once

#include <cstdint>
#include <vector>

#include "cleave/types.h"
#include "solver/contacts.h"
#include "solver/group_motion.h"
#include "solver/shape_matching.h"

namespace cleave {

struct StepScratch {
  // Particles (#V each): the predicted positions (m, relative to the step's origin), then the end
  // positions (m); the velocity update's velocities until the momenta's pass takes them (m/s).
  std::vector<Vec3> p;
  std::vector<Vec3> vNext;
  // Each cluster's goal map as of the last cluster pass (#C, see GoalFrame).
  std::vector<GoalFrame> goalFrame;
  // Each particle group's rigid motion over the substep (see group_motion.h).
  GroupMotion groupMotion;
  // The step's contacts grouped by particle, each contact's change of its particle's position over the
  // passes (m); balanceFriction's translation of each group (#G, m); the last substep's impulses (N·s).
  ContactTable contactTable;
  std::vector<Vec3> contactShift;
  std::vector<Vec3> frictionMove;
  FrictionScratch frictionScratch;  // balanceFriction's per-group sums and per-contact impulses
  std::vector<Vec3> substepImpulse;
  // The contacts that pushed, in particle order: particle, impulse (N·s), rolling resistance × normal
  // impulse (N·m·s).
  std::vector<int> pushParticle;
  std::vector<Vec3> pushImpulse;
  std::vector<double> pushRolling;
  // Per cluster block and per particle block: 1 when it runs top down on this task system
  // (nearASegmentEnd, body.cpp), marked once per substep.
  std::vector<std::uint8_t> clusterTopDown, particleTopDown;
};

}  // namespace cleave
