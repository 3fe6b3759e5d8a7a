#include "text_overlay.h"

#include <algorithm>
#include <cstring>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wunused-function"
#include <stb/stb_easy_font.h>
#pragma GCC diagnostic pop

namespace cleave::view {

namespace {

void quad(std::vector<float>& out, double x0, double y0, double x1, double y1, const Vec3& c) {
  const double v[6][2] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y0}, {x1, y1}, {x0, y1}};
  for (const auto& p : v) out.insert(out.end(), {float(p[0]), float(p[1]), float(c.x()), float(c.y()), float(c.z())});
}

}  // namespace

double addTextPanel(std::vector<float>& out, double x, double y, const std::vector<std::string>& lines, double scale,
                    const Vec3& colour) {
  constexpr double kLine = 12;  // stb_easy_font's line height, pixels
  double width = 0;
  for (const std::string& l : lines) width = std::max(width, double(stb_easy_font_width(const_cast<char*>(l.c_str()))));
  const double pad = 4 * scale, bottom = y + 2 * pad + kLine * scale * double(lines.size());
  quad(out, x, y, x + width * scale + 2 * pad, bottom, Vec3(0.97, 0.97, 0.95));
  static std::vector<char> buffer(1 << 20);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    // 16 bytes per vertex (x, y, z, RGBA8), 4 vertices per quad.
    const int quads = stb_easy_font_print(0, 0, const_cast<char*>(lines[i].c_str()), nullptr, buffer.data(),
                                          static_cast<int>(buffer.size()));
    const double ox = x + pad, oy = y + pad + kLine * scale * double(i);
    for (int q = 0; q < quads; ++q) {
      float v[16];
      std::memcpy(v, buffer.data() + std::size_t(q) * 64, sizeof v);
      const double x0 = ox + scale * v[0], y0 = oy + scale * v[1], x1 = ox + scale * v[8], y1 = oy + scale * v[9];
      quad(out, x0, y0, x1, y1, colour);
    }
  }
  return bottom;
}

}  // namespace cleave::view
