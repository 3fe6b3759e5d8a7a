#include "fracture_inputs.h"

#include "body/body_state.h"
#include "cleave/rotation.h"

namespace cleave {

FractureInputs planFractureInputs(BodyState& s, const BodySettings& settings) {
  FractureInputs inputs;
  if (!settings.fracture.enabled || s.x.empty()) return inputs;
  FractureState& f = s.fracture;
  inputs.relative = true;
  f.detection.relative.resize(s.x.size());
  // surfaceStep ≥ 0 and built: the slot and per-particle vertex tables follow the topology of now.
  inputs.surface = settings.fracture.surfaces && f.geometryReady && f.surfaceStep >= 0 && f.surfaceScratch.built;
  if (inputs.surface) {
    SurfaceScratch& sc = f.surfaceScratch;
    sc.meanRotation.resize(sc.slotParticle.size());
    f.surface.positions.resize(f.geometry.vertexNode.size());
  }
  return inputs;
}

namespace {

inline void takeMeanRotation(BodyState& s, int slot) {
  SurfaceScratch& sc = s.fracture.surfaceScratch;
  const int p = sc.slotParticle[slot];
  Mat3 sum = Mat3::Zero();
  for (int k = s.memberships.offsets[p]; k < s.memberships.offsets[p + 1]; ++k) sum += s.rotation[s.memberships.cluster[k]];
  sc.meanRotation[slot] = rotationByNewtonPolar(sum);
}

inline void takeSurfacePosition(BodyState& s, int vertex) {
  const FractureGeometry& g = s.fracture.geometry;
  const SurfaceScratch& sc = s.fracture.surfaceScratch;
  const int slot = sc.rotationSlot[vertex];
  const Vec3& xp = s.x[g.vertexParent[vertex]];
  s.fracture.surface.positions[vertex] = slot < 0 ? xp : Vec3(xp + sc.meanRotation[slot] * g.vertexOffset[vertex]);
}

}  // namespace

void takeMeanRotations(BodyState& s, int begin, int end) {
  for (int j = begin; j < end; ++j) takeMeanRotation(s, j);
}

void takeSurfacePositions(BodyState& s, int begin, int end) {
  for (int v = begin; v < end; ++v) takeSurfacePosition(s, v);
}

void takeFractureInputs(BodyState& s, const FractureInputs& inputs, int begin, int end) {
  FractureState& f = s.fracture;
  if (inputs.relative)
    for (int i = begin; i < end; ++i) f.detection.relative[i] = s.x[i] - inputs.origin;
  if (!inputs.surface) return;
  const SurfaceScratch& sc = f.surfaceScratch;
  for (int i = begin; i < end; ++i)
    if (sc.slotOfParticle[i] >= 0) takeMeanRotation(s, sc.slotOfParticle[i]);
  // The vertices of particles [begin, end), after their parents' rotations.
  for (int k = sc.particleVertexStart[begin]; k < sc.particleVertexStart[end]; ++k) takeSurfacePosition(s, sc.particleVertex[k]);
}

}  // namespace cleave
