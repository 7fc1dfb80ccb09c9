#pragma once
// Generated meshes for samples, tests and benchmarks, so nothing depends on files we may not ship.
#include <rilievo/mesh.hpp>

#include <functional>
#include <vector>

namespace rilievo::shapes {

// Unit sphere from a subdivided icosahedron: 10·4^k + 2 vertices, outward normals.
Mesh icosphere(int subdivisions);

// Height field z = height(x, y) on [−1, 1]² with (cells + 1)² vertices, normals toward +z.
Mesh height_field(int cells, const std::function<double(double, double)>& height);

// A sphere with bumps of several sizes, an arbitrary detailed "sculpture" of one part.
Mesh blob(int subdivisions);

// A ring tube in the y–z plane: its centre line is an ellipse with radii `ring_y`, `ring_z`,
// its section a circle of radius `tube`. Seen along −z, the ring's front half hides its back
// half: depth order matters (the paper's Fig. 5).
Mesh ring(int segments, double ring_y, double ring_z, double tube);

// The blob's bumps on a sphere made from a subdivided cube, with about `vertices` vertices
// (6·m² + 2 for the m cells per cube edge that fit): any size, even triangles, no poles.
Mesh blob_with_vertices(int vertices);

// Ellipsoid with the given radii, centred at `centre`.
Mesh ellipsoid(int subdivisions, const Eigen::Vector3d& radii, const Eigen::Vector3d& centre);

// A figure of separate parts (body, head, arms, legs, eyes) that touch or overlap but share
// no edge, like a hand-sculpted model.
Mesh figure(int subdivisions);

// Many separate bones (thin ellipsoids) laid out as a skeleton, each touching its neighbours.
Mesh skeleton(int subdivisions);

}  // namespace rilievo::shapes
