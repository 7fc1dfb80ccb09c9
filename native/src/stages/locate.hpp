#pragma once
// Stage 1b: initial location [paper 3.1]. Visibility by depth sampling, the reference point,
// and the linear compression d = α·d̄.
#include <rilievo/mesh.hpp>
#include <rilievo/params.hpp>

#include "mesh/raster.hpp"

#include <cstdint>
#include <vector>

namespace rilievo {

struct Visibility {
  std::vector<std::uint8_t> from_back;   // seen looking along +z: the paper's back vertices
  std::vector<std::uint8_t> from_front;  // seen looking along −z, by the relief's viewer
};

struct Location {
  Vertices positions;        // normalized frame; z = α·d̄, the reference point at z = 0
  Eigen::VectorXd depth;     // d̄: translated but not compressed
  Visibility visibility;
  int reference_vertex = -1;
  double reference_z = 0.0;  // the reference point's z in the normalized frame
  int raster_resolution = 0;
};

// Pixels on the longest side: about two per mean edge, so sampling follows the tessellation.
int visibility_resolution(double mean_edge_normalized);

// Tolerance below which a face in front of a vertex does not hide it.
double visibility_tolerance(double mean_edge_normalized);

Visibility compute_visibility(const Vertices& positions, const Faces& faces, int resolution, double tolerance);
// One side of it on `grid`: the vertices seen looking along −z (Facing::Front) or +z (Facing::Back).
std::vector<std::uint8_t> visible_from(const Vertices& positions, const Faces& faces, const RasterGrid& grid,
                                       double tolerance, Facing facing);

// What keeps the model's depth order where `relief` lost it: for each vertex in `seen` (seen
// from the front in the model) that a face not incident to it now covers more than `tolerance`
// in front, pins (vertex, depth) that show it again. The covering face is lowered below it by
// pinning its corners that no viewer sees, the gap plus `margin` deeper (hidden surface bends,
// what is seen keeps its shape); where a corner of it is seen, the vertex is raised to `margin`
// above it instead, by at most `largest_raise` (a surface far in front is not met by a spike),
// and the face's corners are pinned where they are (or they would rise with the vertex, often
// their neighbour). A seen face that covers it by more than that is lowered too, unless a corner
// of it is in `linked` (ascending: vertices paired with another part, whose contact a lowering
// would pull apart). Vertices in `fixed` (ascending) are not pinned again; a vertex asked for
// twice takes the lower depth (or, raised, the higher). `grid` is face_grid of `relief`'s x and y
// and `faces`: the model's, kept by the run.
struct DepthOrderPins {
  std::vector<std::pair<int, double>> pins;  // ascending by vertex
  int hidden = 0;                            // vertices of `seen` the relief hides
};
DepthOrderPins depth_order_pins(const Vertices& relief, const Faces& faces, const FaceGrid& grid,
                                const std::vector<std::uint8_t>& seen, const std::vector<int>& fixed, double tolerance, double margin, double largest_raise,
                                const std::vector<int>& linked = {});

// `positions` are in the normalized frame. The reference point is the front vertex (not a back
// vertex) of least depth; when every vertex is a back vertex, the deepest vertex overall.
Location locate(const Vertices& positions, const Faces& faces, const LocateParams& params);

}  // namespace rilievo
