#include <rilievo/preview.hpp>

#include "mesh/operators.hpp"
#include "mesh/png_image.hpp"
#include "measure/quality.hpp"
#include "mesh/raster.hpp"

#include <algorithm>
#include <cmath>

namespace rilievo {

namespace {

constexpr Rgb background{255, 255, 255};
constexpr Rgb plane_colour{200, 60, 40};
constexpr int gap = 16;

// Seen from the viewer's left: depth runs to the right, y stays up.
Vertices side_view(const Vertices& positions) {
  Vertices turned(positions.rows(), 3);
  turned.col(0) = positions.col(2);
  turned.col(1) = positions.col(1);
  turned.col(2) = -positions.col(0);
  return turned;
}

// Grey Lambert shading, lit from the upper left of the viewer; both sides of a face are lit.
Image shaded(const Vertices& positions, const Faces& faces, const RasterGrid& grid) {
  const auto normals = normal_map(positions, faces, vertex_normals(positions, faces), grid);
  const Eigen::Vector3f light = Eigen::Vector3f(-0.4f, 0.5f, 1.0f).normalized();
  Image image(grid.width, grid.height, background);
  for (int j = 0; j < grid.height; ++j)
    for (int i = 0; i < grid.width; ++i) {
      const Eigen::Vector3f mapped = normals[static_cast<size_t>(j) * grid.width + i];
      if (mapped.x() < 0.0f) continue;
      const Eigen::Vector3f n = 2.0f * mapped - Eigen::Vector3f::Ones();
      const float value = 0.18f + 0.77f * std::abs(n.dot(light));
      const auto grey = static_cast<std::uint8_t>(std::clamp(value, 0.0f, 1.0f) * 235.0f);
      image.at(i, grid.height - 1 - j) = {grey, grey, grey};
    }
  return image;
}

// A grid that fits both meshes at the same scale, `pixels` along the longer side.
RasterGrid shared_grid(const Vertices& a, const Vertices& b, int pixels) {
  Vertices both(a.rows() + b.rows(), 3);
  both << a, b;
  return make_grid(both, pixels);
}

Image side_by_side(const Image& left, const Image& right) {
  Image image(left.width + gap + right.width, std::max(left.height, right.height), background);
  image.paste(left, 0, 0);
  image.paste(right, left.width + gap, 0);
  return image;
}

// Blue (no change) through green and yellow to red (the range's top and beyond).
Rgb colour_map(double fraction) {
  const double t = std::clamp(fraction, 0.0, 1.0);
  const double r = std::clamp(1.5 - std::abs(4.0 * t - 3.0), 0.0, 1.0);
  const double g = std::clamp(1.5 - std::abs(4.0 * t - 2.0), 0.0, 1.0);
  const double b = std::clamp(1.5 - std::abs(4.0 * t - 1.0), 0.0, 1.0);
  return {static_cast<std::uint8_t>(255 * r), static_cast<std::uint8_t>(255 * g), static_cast<std::uint8_t>(255 * b)};
}

Image angle_change(const Vertices& reference, const Vertices& relief, const Faces& faces, int pixels, double range) {
  const RasterGrid grid = make_grid(reference, pixels);
  const auto before = normal_map(reference, faces, vertex_normals(reference, faces), grid);
  const auto after = normal_map(relief, faces, vertex_normals(relief, faces), grid);
  const int legend = 90;
  Image image(grid.width + legend, std::max(grid.height, 200), background);
  for (int j = 0; j < grid.height; ++j)
    for (int i = 0; i < grid.width; ++i) {
      const size_t p = static_cast<size_t>(j) * grid.width + i;
      if (before[p].x() < 0.0f || after[p].x() < 0.0f) continue;
      const Eigen::Vector3d a = (2.0f * before[p] - Eigen::Vector3f::Ones()).cast<double>().normalized();
      const Eigen::Vector3d b = (2.0f * after[p] - Eigen::Vector3f::Ones()).cast<double>().normalized();
      const double degrees = std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * 180.0 / M_PI;
      image.at(i, grid.height - 1 - j) = colour_map(degrees / range);
    }
  // The legend: a bar from 0° at the bottom to the range at the top, ticks every quarter.
  const int bar_left = grid.width + 12, bar_width = 18, bar_top = 10, bar_height = image.height - 20;
  for (int y = 0; y < bar_height; ++y)
    for (int x = 0; x < bar_width; ++x)
      image.at(bar_left + x, bar_top + y) = colour_map(1.0 - static_cast<double>(y) / (bar_height - 1));
  for (int tick = 0; tick <= 4; ++tick) {
    const int y = bar_top + (bar_height - 1) * (4 - tick) / 4;
    for (int x = 0; x < 5; ++x) image.at(bar_left + bar_width + x, y) = {0, 0, 0};
    const int value = static_cast<int>(std::lround(range * tick / 4.0));
    image.text(std::to_string(value) + "d", bar_left + bar_width + 8, std::clamp(y - 7, 0, image.height - 14), 2,
               {0, 0, 0});
  }
  return image;
}

}  // namespace

std::vector<std::string> write_previews(const std::string& prefix, const Mesh& input, const Relief& relief,
                                        const PreviewParams& params) {
  const Vertices& reference = relief.reference;
  Vertices carved = reference;
  carved.col(2) = relief.depth;
  const Faces& faces = input.faces;

  const RasterGrid front = shared_grid(reference, carved, params.pixels);
  const Image front_image = side_by_side(shaded(reference, faces, front), shaded(carved, faces, front));

  const Vertices reference_side = side_view(reference), carved_side = side_view(carved);
  const RasterGrid side = shared_grid(reference_side, carved_side, params.pixels);
  Image reference_panel = shaded(reference_side, faces, side), carved_panel = shaded(carved_side, faces, side);
  const int plane_column = side.column(0.0);  // the background plane, z = 0, in both panels
  for (Image* panel : {&reference_panel, &carved_panel})
    for (int y = 0; y < panel->height; ++y)
      for (int dx = -1; dx <= 0; ++dx)
        if (panel->inside(plane_column + dx, y)) panel->at(plane_column + dx, y) = plane_colour;
  const Image side_image = side_by_side(reference_panel, carved_panel);

  const Image angle_image = angle_change(reference, carved, faces, params.pixels, params.angle_range_deg);

  const std::vector<std::string> paths = {prefix + "_front.png", prefix + "_side.png", prefix + "_angle.png"};
  write_png(paths[0], front_image);
  write_png(paths[1], side_image);
  write_png(paths[2], angle_image);
  return paths;
}

}  // namespace rilievo
