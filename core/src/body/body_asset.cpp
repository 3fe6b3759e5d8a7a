#include "cleave/body_asset.h"

#include <cmath>
#include <numeric>
#include <sstream>

#include "clusters/clusters_seeded.h"
#include "clusters/particle_order.h"

namespace cleave {

Result<std::shared_ptr<const BodyAsset>> cookBody(TetMesh mesh, const CookSettings& settings) {
  if (!(std::isfinite(settings.density) && settings.density > 0))
    return Error{"cookBody: density must be a positive finite number (kg/m³)"};
  if (settings.rings < 1 || settings.rings > 16) return Error{"cookBody: rings must be in 1..16"};
  if (mesh.tets.empty() || mesh.neighborOffsets.size() != mesh.rest.size() + 1)
    return Error{"cookBody: the mesh was not built by buildTetMesh (no topology)"};
  if (settings.particleOrder != ParticleOrder::AsGiven && settings.particleOrder != ParticleOrder::Slabs)
    return Error{"cookBody: particleOrder must be ParticleOrder::AsGiven or ParticleOrder::Slabs"};
  auto asset = std::make_shared<BodyAsset>();
  asset->sourceVertex.resize(mesh.rest.size());
  std::iota(asset->sourceVertex.begin(), asset->sourceVertex.end(), 0);
  // With slabs, clusters are seeded walking the input order, so they are the same particle sets.
  std::vector<int> seedWalk;
  if (settings.particleOrder == ParticleOrder::Slabs) {
    asset->sourceVertex = slabOrder(mesh);
    Result<TetMesh> renumbered = renumberVertices(std::move(mesh), asset->sourceVertex);
    if (!renumbered) return Error{"cookBody: " + renumbered.error()};
    mesh = std::move(*renumbered);
    seedWalk.resize(mesh.rest.size());
    for (size_t k = 0; k < seedWalk.size(); ++k) seedWalk[asset->sourceVertex[k]] = static_cast<int>(k);
  }
  asset->density = settings.density;
  asset->rings = settings.rings;
  asset->mass.assign(mesh.rest.size(), 0.0);
  for (const Tet& t : mesh.tets) {
    const double v = signedTetVolume(mesh.rest[t[0]], mesh.rest[t[1]], mesh.rest[t[2]], mesh.rest[t[3]]);
    for (int k : t) asset->mass[k] += settings.density * v / 4;  // lumped mass: ρV/4 per corner
  }
  for (double m : asset->mass) asset->totalMass += m;
  asset->clusters = buildClustersWalkingSeeds(mesh, settings.rings, seedWalk.empty() ? nullptr : &seedWalk);
  asset->mesh = std::move(mesh);
  return std::shared_ptr<const BodyAsset>(std::move(asset));
}

}  // namespace cleave
