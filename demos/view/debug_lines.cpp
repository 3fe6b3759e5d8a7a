#include "debug_lines.h"

namespace cleave::view {

void DebugLines::drawLine(const btVector3& from, const btVector3& to, const btVector3& colour) {
  for (const btVector3* p : {&from, &to})
    out_.insert(out_.end(), {float(p->x()), float(p->y()), float(p->z()), float(colour.x()), float(colour.y()),
                             float(colour.z())});
}

void DebugLines::drawContactPoint(const btVector3& point, const btVector3& normal, btScalar, int,
                                  const btVector3&) {
  // Contacts in magenta: a 5 cm stroke along the contact normal.
  drawLine(point, point + normal * btScalar(0.05), btVector3(0.9f, 0.1f, 0.8f));
}

}  // namespace cleave::view
