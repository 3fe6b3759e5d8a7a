// RGB images as written to PNG (stb_image_write), and a horizontal strip of several of them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cleave/result.h"

namespace cleave::run {

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major from the top row, 3 bytes per pixel
};

Result<void> writePng(const std::string& path, const Image& image);
// The images side by side (heights must match), separated by `gap` white pixels.
Image horizontalStrip(const std::vector<Image>& images, int gap = 4);

}  // namespace cleave::run
