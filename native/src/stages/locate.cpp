#include "stages/locate.hpp"

#include "mesh/operators.hpp"
#include "mesh/raster.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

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

DepthOrderPins depth_order_pins(const Vertices& relief, const Faces& faces, const FaceGrid& grid,
                                const std::vector<std::uint8_t>& seen, const std::vector<int>& fixed, double tolerance, double margin, double largest_raise,
                                const std::vector<int>& linked) {
  DepthOrderPins result;
  const Cover cover = highest_cover(relief, faces, seen, grid);  // only what the viewer saw may not be hidden
  const auto is_fixed = [&](int v) { return std::binary_search(fixed.begin(), fixed.end(), v); };
  std::map<int, double> lowered, raised, held;
  for (Eigen::Index v = 0; v < relief.rows(); ++v) {
    const double gap = cover.height[v] - relief(v, 2);
    if (!seen[v] || !(gap > tolerance)) continue;
    ++result.hidden;
    const int f = cover.face[v];
    bool unseen = true, movable = true, unlinked = true;
    for (int k = 0; k < 3; ++k) {
      const int c = faces(f, k);
      unseen = unseen && !seen[c];
      movable = movable && !is_fixed(c);
      unlinked = unlinked && !std::binary_search(linked.begin(), linked.end(), c);
    }
    // A seen face too far in front for a raise (two seen surfaces of interpenetrating parts that
    // the solve put in the other order) goes down all the same, unless it touches another part.
    const bool lowerable = movable && (unseen || (gap > largest_raise && unlinked));
    if (lowerable) {
      for (int k = 0; k < 3; ++k) {
        const int c = faces(f, k);
        const double depth = relief(c, 2) - gap - margin;
        const auto [slot, inserted] = lowered.try_emplace(c, depth);
        if (!inserted) slot->second = std::min(slot->second, depth);
      }
    } else if (!is_fixed(static_cast<int>(v)) && gap <= largest_raise) {
      const auto [slot, inserted] = raised.try_emplace(static_cast<int>(v), cover.height[v] + margin);
      if (!inserted) slot->second = std::max(slot->second, cover.height[v] + margin);
      // The covering face stays where it is, or it would rise with the vertex (often its neighbour).
      for (int k = 0; k < 3; ++k)
        if (!is_fixed(faces(f, k))) held.try_emplace(faces(f, k), relief(faces(f, k), 2));
    }
  }
  for (const auto& [v, depth] : raised) lowered.try_emplace(v, depth);  // a vertex lowered and raised stays lowered
  for (const auto& [v, depth] : held) lowered.try_emplace(v, depth);    // and a raised one is not held back
  result.pins.assign(lowered.begin(), lowered.end());
  return result;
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
