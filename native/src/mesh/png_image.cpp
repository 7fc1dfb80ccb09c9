#include "mesh/png_image.hpp"

#include <rilievo/mesh.hpp>

#include <png.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>

namespace rilievo {

void Image::paste(const Image& other, int left, int top) {
  for (int y = 0; y < other.height; ++y)
    for (int x = 0; x < other.width; ++x)
      if (inside(left + x, top + y)) at(left + x, top + y) = other.pixels[static_cast<size_t>(y) * other.width + x];
}

void Image::text(const std::string& label, int left, int top, int scale, Rgb colour) {
  // 5×7 glyphs, one row a byte (the low five bits, leftmost pixel highest).
  static const std::map<char, std::array<std::uint8_t, 7>> glyphs = {
      {'0', {14, 17, 19, 21, 25, 17, 14}}, {'1', {4, 12, 4, 4, 4, 4, 14}},   {'2', {14, 17, 1, 2, 4, 8, 31}},
      {'3', {31, 2, 4, 2, 1, 17, 14}},     {'4', {2, 6, 10, 18, 31, 2, 2}},  {'5', {31, 16, 30, 1, 1, 17, 14}},
      {'6', {6, 8, 16, 30, 17, 17, 14}},   {'7', {31, 1, 2, 4, 8, 8, 8}},    {'8', {14, 17, 17, 14, 17, 17, 14}},
      {'9', {14, 17, 17, 15, 1, 2, 12}},   {'-', {0, 0, 0, 31, 0, 0, 0}},    {'.', {0, 0, 0, 0, 0, 12, 12}},
      {'d', {12, 18, 18, 12, 0, 0, 0}},  // the degree sign
  };
  int cursor = left;
  for (const char c : label) {
    const auto glyph = glyphs.find(c);
    if (glyph != glyphs.end())
      for (int row = 0; row < 7; ++row)
        for (int col = 0; col < 5; ++col)
          if (glyph->second[row] & (1 << (4 - col)))
            for (int dy = 0; dy < scale; ++dy)
              for (int dx = 0; dx < scale; ++dx) {
                const int x = cursor + col * scale + dx, y = top + row * scale + dy;
                if (inside(x, y)) at(x, y) = colour;
              }
    cursor += 6 * scale;
  }
}

namespace {

// One PNG through a temporary file renamed into place: `rows(png)` writes the header and rows.
template <typename WriteRows>
void write_png_atomic(const std::string& path, WriteRows&& rows) {
  const std::filesystem::path target(path);
  const std::filesystem::path temporary = target.parent_path() / ("." + target.filename().string() + ".tmp");
  FILE* file = std::fopen(temporary.c_str(), "wb");
  if (!file) throw std::runtime_error("cannot write '" + path + "'");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  bool ok = png && info;
  if (ok && setjmp(png_jmpbuf(png))) ok = false;  // libpng reports errors by longjmp
  else if (ok) {
    png_init_io(png, file);
    rows(png, info);
    png_write_end(png, nullptr);
  }
  png_destroy_write_struct(png ? &png : nullptr, info ? &info : nullptr);
  const bool closed = std::fclose(file) == 0;
  std::error_code error;
  if (!ok || !closed) {
    std::filesystem::remove(temporary, error);
    throw std::runtime_error("cannot write '" + path + "'");
  }
  std::filesystem::rename(temporary, target, error);
  if (error) {
    std::filesystem::remove(temporary, error);
    throw std::runtime_error("cannot move '" + path + "' into place");
  }
}

}  // namespace

void write_png(const std::string& path, const Image& image) {
  write_png_atomic(path, [&](png_structp png, png_infop info) {
    png_set_IHDR(png, info, image.width, image.height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < image.height; ++y)
      png_write_row(png, reinterpret_cast<png_const_bytep>(image.pixels.data() + static_cast<size_t>(y) * image.width));
  });
}

void write_png_gray16(const std::string& path, int width, int height, const std::vector<std::uint16_t>& pixels) {
  if (width <= 0 || height <= 0 || pixels.size() != static_cast<size_t>(width) * height)
    throw std::invalid_argument("a 16-bit image needs width × height pixels");
  write_png_atomic(path, [&](png_structp png, png_infop info) {
    png_set_IHDR(png, info, width, height, 16, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    std::vector<png_byte> row(static_cast<size_t>(width) * 2);
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {  // PNG stores 16-bit samples big-endian
        const std::uint16_t value = pixels[static_cast<size_t>(y) * width + x];
        row[2 * x] = static_cast<png_byte>(value >> 8);
        row[2 * x + 1] = static_cast<png_byte>(value & 0xff);
      }
      png_write_row(png, row.data());
    }
  });
}

GrayImage16 read_png_gray16(const std::string& path) {
  FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) throw InputError("cannot open '" + path + "'");
  png_byte signature[8] = {};
  const bool is_png = std::fread(signature, 1, 8, file) == 8 && png_sig_cmp(signature, 0, 8) == 0;
  if (!is_png) {
    std::fclose(file);
    throw InputError("'" + path + "' is not a PNG file");
  }
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  GrayImage16 image;
  std::string problem = png && info ? "" : "out of memory";
  std::vector<png_bytep> rows;
  std::vector<png_byte> data;
  if (problem.empty() && setjmp(png_jmpbuf(png))) {  // libpng reports errors by longjmp
    problem = "is damaged";
  } else if (problem.empty()) {
    png_init_io(png, file);
    png_set_sig_bytes(png, 8);
    png_set_user_limits(png, 1 << 15, 1 << 15);
    png_read_info(png, info);
    const int colour = png_get_color_type(png, info);
    const int depth = png_get_bit_depth(png, info);
    if (colour != PNG_COLOR_TYPE_GRAY) {
      problem = "is not a grayscale PNG without alpha";
    } else {
      if (depth < 8) png_set_expand_gray_1_2_4_to_8(png);
      png_set_interlace_handling(png);
      png_read_update_info(png, info);
      image.width = static_cast<int>(png_get_image_width(png, info));
      image.height = static_cast<int>(png_get_image_height(png, info));
      const size_t stride = png_get_rowbytes(png, info);
      data.resize(stride * image.height);
      rows.resize(image.height);
      for (int y = 0; y < image.height; ++y) rows[y] = data.data() + stride * y;
      png_read_image(png, rows.data());
      png_read_end(png, nullptr);
      image.pixels.resize(static_cast<size_t>(image.width) * image.height);
      for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) {
          const png_bytep at = rows[y];
          image.pixels[static_cast<size_t>(y) * image.width + x] =
              depth == 16 ? static_cast<std::uint16_t>(at[2 * x] << 8 | at[2 * x + 1])  // big-endian samples
                          : static_cast<std::uint16_t>(at[x] * 257);  // 8 bits (or fewer) to the full range
        }
    }
  }
  png_destroy_read_struct(png ? &png : nullptr, info ? &info : nullptr, nullptr);
  std::fclose(file);
  if (!problem.empty()) throw InputError("'" + path + "' " + problem);
  return image;
}

}  // namespace rilievo
