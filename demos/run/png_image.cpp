#include "png_image.h"

#include <algorithm>

#include <stb/stb_image_write.h>  // implementation from Debian's libstb

namespace cleave::run {

Result<void> writePng(const std::string& path, const Image& image) {
  if (image.width <= 0 || image.height <= 0 || image.rgb.size() != std::size_t(3 * image.width * image.height))
    return Error{path + ": empty image"};
  if (!stbi_write_png(path.c_str(), image.width, image.height, 3, image.rgb.data(), 3 * image.width))
    return Error{path + ": cannot write PNG"};
  return {};
}

Image horizontalStrip(const std::vector<Image>& images, int gap) {
  Image strip;
  if (images.empty()) return strip;
  strip.height = images.front().height;
  for (const Image& im : images) strip.width += im.width;
  strip.width += gap * int(images.size() - 1);
  strip.rgb.assign(std::size_t(3 * strip.width * strip.height), 255);
  int x0 = 0;
  for (const Image& im : images) {
    for (int y = 0; y < std::min(im.height, strip.height); ++y)
      std::copy_n(im.rgb.begin() + 3 * y * im.width, 3 * im.width, strip.rgb.begin() + 3 * (y * strip.width + x0));
    x0 += im.width + gap;
  }
  return strip;
}

}  // namespace cleave::run
