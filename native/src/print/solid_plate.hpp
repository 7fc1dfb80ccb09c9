#pragma once
// The plate a solid stands on, as few large faces: its outline in the plane, the plane around a
// kept relief, and the walls and flat back that close a top surface into a solid.
#include <rilievo/mesh.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace rilievo {

// Closed loops in the plane z = 0: counter-clockwise around what they bound, clockwise around
// its holes.
using Loop = std::vector<Eigen::Vector2d>;

// The outline of a set of cells (cell (i, j) between samples x[i], x[i + 1] and y[j], y[j + 1],
// cells[j * (x.size() - 1) + i] nonzero when in the set) as loops, runs of collinear edges merged
// into one. The set must have no two cells meeting at a corner only.
std::vector<Loop> cell_outline(const std::vector<std::uint8_t>& cells, const std::vector<double>& x,
                               const std::vector<double>& y);

// The triangles (counter-clockwise seen from +z) of the region of `points` that `edges` bound:
// the parts an odd number of edges away from the outside, every triangle's corners among
// `points` (CGAL's constrained Delaunay triangulation). Throws std::logic_error when the edges
// cross, which would take a point not given.
std::vector<Eigen::Vector3i> triangulate_region(const std::vector<Eigen::Vector2d>& points,
                                                const std::vector<std::array<int, 2>>& edges);

// `top`, an oriented surface facing up whose boundary is the plate's outline (every boundary
// vertex above −base), closed by walls straight down from that boundary and a flat back at −base:
// two triangles per boundary edge, and the back triangulated from the boundary alone.
Mesh close_with_plate(const Mesh& top, double base_mm);

}  // namespace rilievo
