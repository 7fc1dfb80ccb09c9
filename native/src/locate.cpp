#include "locate.hpp"

#include "operators.hpp"
#include "raster.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rilievo {

int visibility_resolution(double mean_edge_normalized) {
  const double pixels = 2.0 / std::max(mean_edge_normalized, 1e-9);
  return static_cast<int>(std::clamp(pixels, 256.0, 2048.0));
}

double visibility_tolerance(double mean_edge_normalized) {
  return std::max(0.25 * mean_edge_normalized, 1e-5);
}

std::vector<std::uint8_t> visible_from(const Vertices& positions, const Faces& faces, const RasterGrid& grid,
                                       double tolerance, Facing facing) {
  return visible_vertices(positions, faces, rasterize(positions, faces, grid, facing), tolerance);
}

Visibility compute_visibility(const Vertices& positions, const Faces& faces, int resolution, double tolerance) {
  const RasterGrid grid = make_grid(positions, resolution);
  return {visible_from(positions, faces, grid, tolerance, Facing::Back),
          visible_from(positions, faces, grid, tolerance, Facing::Front)};
}

Location locate(const Vertices& positions, const Faces& faces, const LocateParams& params) {
  const double edge = mean_edge_length(positions, faces);
  Location location;
  location.raster_resolution =
      params.raster_resolution > 0 ? params.raster_resolution : visibility_resolution(edge);
  location.visibility = compute_visibility(positions, faces, location.raster_resolution, visibility_tolerance(edge));

  const Eigen::Index n = positions.rows();
  double least = std::numeric_limits<double>::infinity();
  for (Eigen::Index v = 0; v < n; ++v) {
    if (!location.visibility.from_back[v] && positions(v, 2) < least) {
      least = positions(v, 2);
      location.reference_vertex = static_cast<int>(v);
    }
  }
  if (location.reference_vertex < 0) {
    Eigen::Index deepest;
    positions.col(2).minCoeff(&deepest);
    location.reference_vertex = static_cast<int>(deepest);
  }
  location.reference_z = positions(location.reference_vertex, 2);
  location.depth = positions.col(2).array() - location.reference_z;
  location.positions = positions;
  location.positions.col(2) = params.alpha * location.depth;
  return location;
}

}  // namespace rilievo
