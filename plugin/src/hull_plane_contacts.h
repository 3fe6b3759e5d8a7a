// Contact manifolds between convex hulls and static planes, reported at the hull's vertices: Bullet's own
// perturbed multipoint query (btConvexPlaneCollisionAlgorithm) puts each tilted query's point at the
// margin-rounded support in the tilted direction, up to margin·sin(tilt) beside the vertex, and a hull
// resting on one vertex (a sphere's pole) keeps only the last tilt's point: a lopsided support. A hull
// resting on a face gets the foot of its centre of mass as a contact of its own (below). A hull over a
// box's face meets that face's plane the same way.
#pragma once

#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>

namespace cleave::bullet {

// Registers the hull–plane algorithm (both argument orders) with `dispatcher` for hull–plane and hull–box
// pairs made from now on. Against a box it takes the box face the hull's vertices reach least deeply below,
// when the hull's centre is outside that face and every vertex within the contact breaking threshold of
// its plane lies over the face; otherwise (a hull on an edge or a corner, or over the rim) Bullet's own
// convex–convex algorithm of the dispatcher's configuration does the pair.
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
