// BodyAsset: the immutable, shareable part of a body: rest mesh, lumped masses, initial clusters.
#pragma once

#include <memory>
#include <vector>

#include "cleave/clusters.h"
#include "cleave/result.h"
#include "cleave/tet_mesh.h"

namespace cleave {

// How cookBody numbers the particles.
enum class ParticleOrder {
  // Particle i is vertex i of the mesh given (BodyAsset::sourceVertex is the identity).
  AsGiven,
  // Renumbered in slabs across the body's longest axis (rows across the middle axis, then along the
  // shortest), so that each thread's share of the index range is a compact slab of the body: fewer of
  // its memberships join a particle and a cluster that different threads handle, so a step scales
  // better over threads (most where the input numbers the vertices across the long axis). Clusters are the same sets of particles as with AsGiven (seeds
  // are picked walking the input order). Costs: cook time (the topology is rebuilt), and particle i is
  // input vertex sourceVertex[i], so a host naming particles by its own vertex numbers maps them
  // through sourceVertex. Use it for bodies stepped on more than one thread.
  Slabs,
};

struct CookSettings {
  double density = 1000;  // kg/m³; each tet gives density·V/4 to each corner (lumped mass)
  int rings = 1;          // cluster size in edge hops (1 = a vertex and its neighbours); 1..16
  ParticleOrder particleOrder = ParticleOrder::AsGiven;
};

struct BodyAsset {
  TetMesh mesh;                  // the mesh given, its vertices in particle order
  std::vector<int> sourceVertex;  // #V: vertex of the mesh given that particle i is (see ParticleOrder)
  std::vector<double> mass;  // #V particle masses (kg)
  double totalMass = 0;      // kg, Σ mass
  double density = 0;        // kg/m³
  int rings = 1;             // cluster size in edge hops (CookSettings::rings)
  Clusters clusters;         // the clusters before any fracture
};

// Validates the settings, numbers the particles, lumps masses and builds clusters. Errors name the
// bad setting.
Result<std::shared_ptr<const BodyAsset>> cookBody(TetMesh mesh, const CookSettings& settings = {});

}  // namespace cleave
