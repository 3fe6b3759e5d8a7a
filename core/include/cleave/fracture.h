// Fracture outputs: crack events and the body's current surface (exterior and fracture faces).
#pragma once

#include <cstdint>
#include <vector>

#include "cleave/types.h"

namespace cleave {

// One cluster broken in a step (the propagated splits of its neighbours are not listed separately).
struct FractureEvent {
  int cluster = -1;         // index of the broken cluster before the split
  Vec3 position;            // crack plane point in world space (m): the cluster's centre
  Vec3 normal;              // crack plane normal in world space (unit)
  double stretch = 0;       // σ₁ − 1 of the broken cluster (dimensionless; or toughness/compressiveToughness × (1 − σ₃) if larger)
  int clustersSplit = 0;    // clusters split by this crack (the broken one and its neighbours)
  double impulse = 0;       // set by the Bullet plugin (N·s); 0 in the core
};

enum class SurfaceFaceKind : std::uint8_t { Exterior = 1, Fracture = 2 };

// The body's closed boundary surface. Vertices of a crack are duplicated per side, so each fragment's
// triangles form a closed surface of their own. Fragment ids are 0 .. fragmentCount − 1 and stable: a
// crack that splits a fragment leaves every other fragment its id; the part of the split fragment
// holding its lowest-numbered tet piece keeps the id, the other parts take the next ids. (If fragments
// ever merge, the merged one keeps the id of its lowest-numbered piece and the highest ids move into
// the vacated ones.) Snapshots keep the ids.
struct BodySurface {
  std::vector<Vec3> positions;               // #S vertex positions (m), world space
  std::vector<Vec3> normals;                 // #S unit vertex normals (area-weighted)
  std::vector<Tri> triangles;                // #F triangles, counter-clockwise seen from outside
  std::vector<SurfaceFaceKind> faceKind;     // #F exterior (original surface) or fracture (crack face)
  std::vector<int> triangleFragment;         // #F fragment id of each triangle
  std::vector<int> vertexFragment;           // #S fragment id of each vertex
  int fragmentCount = 0;
};

}  // namespace cleave
