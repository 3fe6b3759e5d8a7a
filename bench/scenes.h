// The bench scenes, built the same way for cleave and for the Bullet peers: the paper's dumbbell pull,
// the cantilever, the drop-and-bounce box, the falling sphere and the bunny.
#pragma once

#include <memory>
#include <vector>

#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "cleave/tet_mesh.h"
#include "dumbbell_pull_setup.h"

namespace cleave::bench {

// --- Dumbbell pull (paper Fig. 7; the set-up is demos/dumbbell_pull_setup.h, shared with cleave-dumbbell)
using demo::dumbbellPullSettings;
using demo::dumbbellRole;
using demo::kHoldAbove;
using demo::kPullBelow;
using demo::kPullSpeed;
using demo::pinDumbbellPull;

const TetMesh& paperDumbbell();  // built once per process

// A mesh cooked at 1000 kg/m³ with `rings`, once per process per (mesh, rings).
std::shared_ptr<const BodyAsset> cookedAsset(const TetMesh& mesh, int rings);

// --- Cantilever: a 0.4 × 0.08 × 0.08 m box clamped at x = −0.2, sagging under gravity -----------------
const TetMesh& cantileverBox();
void clampCantilever(Body& body);
double cantileverTipY(const Body& body);  // mean y of the particles at the free end (m)
// Steady tip sag (m) under `settings` (damped to settle): 1.5 s of steps of dt, the mean over the last 0.25 s.
double cantileverSteadySag(BodySettings settings, int rings, double dt, TaskSystem& tasks);

// --- Drop and bounce: a 0.6 × 0.1 × 0.1 m bar (12 cells long, so even 5-ring clusters cover only part
// of it and it can flex), tilted, landing on one end on a floor at y = 0 --------------------------------
const TetMesh& dropBar();
Eigen::Isometry3d dropStart();
// Core-only floor at y = 0: a damped penalty force on every particle below it, added before each step
// (stiffness kFloorStiffness N/m, damping kFloorDamping N·s/m per particle). A force, unlike a position
// clamp after the step, is integrated by the step itself, so the contact converges as dt → 0 and the
// trajectory error measures the solver, not the clamp (a clamp measured ~0.15 m RMS for every setting).
constexpr double kFloorStiffness = 300;
constexpr double kFloorDamping = 4;
void addFloorForces(Body& body);

// --- Sum of the current tet volumes over the rest volume (1 = no volume drift) ------------------------
double volumeRatio(const Body& body);

// --- Crack roughness: RMS distance of fracture-surface vertices from their fragment's best-fit plane
// (m); vertices counts the fracture-surface vertices used. 0 when there are fewer than 3.
double crackRoughness(const BodySurface& surface, int* vertices = nullptr);

// --- Other paper scenes -------------------------------------------------------------------------------
const TetMesh& fallingSphere();  // radius 0.15 m, ≈ 2k particles
const TetMesh& bunny();          // demos/assets/bunny.obj scaled to 0.3 m tall, ≈ 5k particles

// Rest bounding box diagonal of a mesh (m), for the "no collapse, no explosion" checks.
double restDiagonal(const TetMesh& mesh);

}  // namespace cleave::bench
