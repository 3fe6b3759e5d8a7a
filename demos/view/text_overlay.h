// Text for the viewer's overlay through stb_easy_font (Sean Barrett's public-domain quad font, from
// Debian's libstb): lines of text as GlDraw::overlay triangles, on a light panel.
#pragma once

#include <string>
#include <vector>

#include "cleave/types.h"

namespace cleave::view {

// Appends the lines starting at pixel (x, y) (top left), `scale` times the font's 12-pixel line
// height, over a panel that covers them; returns the panel's bottom edge.
double addTextPanel(std::vector<float>& out, double x, double y, const std::vector<std::string>& lines, double scale,
                    const Vec3& colour);

}  // namespace cleave::view
