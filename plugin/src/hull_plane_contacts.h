// Contact manifolds between convex hulls and static planes, reported at the hull's vertices: Bullet's own
// perturbed multipoint query (btConvexPlaneCollisionAlgorithm) puts each tilted query's point at the
// margin-rounded support in the tilted direction, up to margin·sin(tilt) beside the vertex, and a hull
// resting on one vertex (a sphere's pole) keeps only the last tilt's point: a lopsided support. A hull
// resting on a face gets the foot of its centre of mass as a contact of its own (below).
#pragma once

#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>

namespace cleave::bullet {

// Registers the hull–plane algorithm (both argument orders) with `dispatcher` for pairs made from now on.
// Each substep, where the hull's lowest vertices (within 1 % of its margin of the lowest) hold the foot
// of its centre of mass (the body's origin) strictly inside a triangle of them and the body does not spin
// about the normal faster than its angular sleeping threshold, the manifold is that foot first, at the
// depth of the triangle's plane, then the triangle's corners: Bullet's sequential solver then carries
// the weight at the foot with no torque. Otherwise it reports the hull vertex lowest along the plane's
// normal and the lowest along eight directions tilted from it (45° apart around the normal, by Bullet's
// perturbation angle), each at the vertex's own projection onto the plane. False (nothing changed) where
// the dispatcher's algorithm pool is too small for it.
bool registerHullPlaneContacts(btCollisionDispatcher& dispatcher);

}  // namespace cleave::bullet
