#pragma once
// One orthographic depth rasterizer, shared by visibility (stage 1) and the quality measures.
#include <rilievo/mesh.hpp>

#include <cstdint>
#include <vector>

namespace rilievo {

// Pixels over the x–y bounding box; pixel centres sample the triangles.
struct RasterGrid {
  double x0 = 0.0, y0 = 0.0, pixel = 1.0;
  int width = 1, height = 1;

  int column(double x) const;
  int row(double y) const;
};

// `longest_side` pixels along the longer of the bounding box's x and y sides.
RasterGrid make_grid(const Vertices& positions, int longest_side);

enum class Facing {
  Front,  // viewer at +z looking along −z: keep the largest z
  Back,   // viewer at −z looking along +z: keep the smallest z
};

struct DepthBuffer {
  RasterGrid grid;
  Facing facing = Facing::Front;
  std::vector<double> depth;
  std::vector<int> face;  // nearest face per pixel, −1 where nothing covers it
};

DepthBuffer rasterize(const Vertices& positions, const Faces& faces, const RasterGrid& grid,
                      Facing facing);

// A vertex is hidden when a face not incident to it covers its exact x–y position more than
// `tolerance` in front of it. The candidates are the nearest faces of the 3×3 pixels around
// the vertex; each is tested at the vertex's own position, not at pixel centres, so the answer
// does not depend on how the surface around the vertex is tessellated.
std::vector<std::uint8_t> visible_vertices(const Vertices& positions, const Faces& faces,
                                           const DepthBuffer& buffer, double tolerance);

// Visibility as a ray cast gives it: a vertex is hidden when a face not incident to it covers
// its exact x–y position more than `tolerance` in front of it, every face tested (through a
// grid of cells that lists the faces over each), so no face is missed however small it is.
// Vertices on no face are not visible. Agrees with casting a ray from each vertex towards the
// viewer, started `tolerance` off the surface, as Blender's BVHTree.ray_cast does.
std::vector<std::uint8_t> visible_by_rays(const Vertices& positions, const Faces& faces, double tolerance,
                                          Facing facing);

// Per vertex of `asked` (a flag per vertex), the highest depth at its x–y position of a face not
// incident to it (−∞ where no face is over it, and for every vertex not asked) and that face (−1):
// what hides it from the front, and by how much.
struct Cover {
  Eigen::VectorXd height;
  std::vector<int> face;
};
Cover highest_cover(const Vertices& positions, const Faces& faces, const std::vector<std::uint8_t>& asked);

// Barycentric coordinates of (x, y) in face `f`'s x–y projection (may lie outside [0, 1]).
Eigen::Vector3d barycentric_xy(const Vertices& positions, const Faces& faces, int f, double x,
                               double y);

}  // namespace rilievo
