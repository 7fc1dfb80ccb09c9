#pragma once
// An 8-bit RGB image and the PNG writers (libpng); the only place that knows libpng.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace rilievo {

using Rgb = std::array<std::uint8_t, 3>;

struct Image {
  int width = 0, height = 0;
  std::vector<Rgb> pixels;  // rows top to bottom

  Image(int w, int h, Rgb fill) : width(w), height(h), pixels(static_cast<size_t>(w) * h, fill) {}
  Rgb& at(int x, int y) { return pixels[static_cast<size_t>(y) * width + x]; }
  bool inside(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  void paste(const Image& other, int left, int top);
  // Digits, '-', '.' and '°' from a 5×7 bitmap, scaled by `scale`.
  void text(const std::string& label, int left, int top, int scale, Rgb colour);
};

// Writes atomically (a temporary file renamed into place). Throws std::runtime_error.
void write_png(const std::string& path, const Image& image);
// A 16-bit grayscale PNG from `pixels` (rows top to bottom), written the same way.
void write_png_gray16(const std::string& path, int width, int height, const std::vector<std::uint16_t>& pixels);

struct GrayImage16 {
  int width = 0, height = 0;
  std::vector<std::uint16_t> pixels;  // rows top to bottom
};
// A grayscale PNG (16 bits, or fewer scaled to the full 16-bit range), at most 32768 pixels a
// side. Throws InputError when the file is missing, not a PNG, not grayscale, or damaged.
GrayImage16 read_png_gray16(const std::string& path);

}  // namespace rilievo
