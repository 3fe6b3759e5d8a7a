// Face contacts (ParticleContact::face) between a fragment's surface triangles and the dynamic Bullet bodies
// near it, for a body that fits between the particles (particle_contacts.h gives the particles' own).
#pragma once

#include <vector>

#include <BulletDynamics/Dynamics/btRigidBody.h>

#include "cleave/body.h"
#include "particle_contacts.h"

namespace cleave::bullet {

// Appends to `out` (and the body to `movers`) one face contact per surface triangle of the body's rest
// boundary whose three particles are in one fragment, none skipped and none with a contact in `out` with a
// static or kinematic object (it would squeeze them against it), when a convex body of `near` is within reach of the triangle's point nearest the body's
// centre and started the step on its outer side: the body's nearest surface point to that point and the
// normal there (inside it: its support point toward the triangle, the normal against the triangle's).
// Bodies in the given order, triangles in the mesh's; each body's inverse mass on its face contacts is
// times the count of all its contacts (mass splitting, as findParticleContacts).
// A face in `kept` (body, index in the rest mesh's boundaryFaces; sorted) pushed that body in the last step: it
// keeps the side the body came from even once the body's centre is behind its plane (then the triangle's point
// is held beyond the body's support point along the triangle's inward normal). `faceOf` gets, per face contact
// id (ParticleContact::face), its boundary face.
void appendFaceContacts(const Body& body, const std::vector<int>& group, const std::vector<std::uint8_t>& skip,
                        const std::vector<btRigidBody*>& near, const ContactQuery& query,
                        const std::vector<std::pair<const btRigidBody*, int>>& kept,
                        std::vector<ParticleContact>& out, std::vector<btRigidBody*>& movers, std::vector<int>& faceOf);

}  // namespace cleave::bullet
