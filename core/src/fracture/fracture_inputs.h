// The fracture pass's per-particle inputs, taken in Body::step's last pass over the particles.
//
// Detection reads every particle's end position relative to the reference particle; the surface reads
// each crack-vertex parent's mean cluster rotation and places every vertex from its parent. Both are
// per-particle work on data that is final once the last substep's velocity update has run, so Body::step
// takes them in its last pass (the momenta restoration), block by block on the thread that owns the
// block, instead of in three passes of their own (three barriers between threads on a pool).
#pragma once

#include "cleave/settings.h"
#include "cleave/types.h"

namespace cleave {

struct BodyState;

struct FractureInputs {
  bool relative = false;       // detection's relative positions (FractureState::detection.relative)
  bool surface = false;        // the surface's mean rotations and vertex positions
  Vec3 origin = Vec3::Zero();  // the reference particle's end position: set before the pass
};

// What the step's last pass takes (nothing with fracture off; the surface only while its topology
// tables are current: a split in this step's detection then has updateSurface place it again), with
// the arrays it writes sized.
FractureInputs planFractureInputs(BodyState& s, const BodySettings& settings);

// Particles [begin, end), their end positions final: the inputs `inputs` plans.
void takeFractureInputs(BodyState& s, const FractureInputs& inputs, int begin, int end);

// The surface's per-index work, shared by takeFractureInputs and updateSurface (the same bits either
// way): slots [begin, end)'s mean rotations (the sum of the slot particle's cluster rotations,
// re-orthonormalised by Newton's polar iteration), and vertices [begin, end)'s positions (eq. 2:
// x_parent + R̄ u⁰, or x_parent).
void takeMeanRotations(BodyState& s, int begin, int end);
void takeSurfacePositions(BodyState& s, int begin, int end);

}  // namespace cleave
