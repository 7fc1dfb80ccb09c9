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

// Where each face lies over the x–y plane, for the ray casts below: grids of cells over the x–y
// bounding box, the finest with about one cell per face, each next one four times coarser; a face
// is listed in the first grid where its x–y box touches at most 4×4 cells, so none is listed more
// than 16 times, however large. It depends on x and y alone, which the relief keeps (it moves
// vertices along z): made once per mesh and view, it serves the ray casts of the model, of every
// relief solved from it and of every depth-order round.
struct FaceGrid {
  struct Level {
    int width = 1, height = 1;
    double cell_x = 1.0, cell_y = 1.0;
    std::vector<int> start;   // per cell, where its faces begin in `listed` (one more at the end)
    std::vector<int> listed;  // each cell's faces, ascending
  };
  Eigen::Vector2d lo = Eigen::Vector2d::Zero();
  std::vector<Level> levels;  // finest first
  Eigen::Index vertices = 0, faces = 0;  // of the mesh it was made for
  double bytes() const;
};
FaceGrid face_grid(const Vertices& positions, const Faces& faces);

// Visibility as a ray cast gives it: a vertex is hidden when a face not incident to it covers
// its exact x–y position more than `tolerance` in front of it, every face tested (through the
// grid, which lists the faces over each cell), so no face is missed however small it is.
// Vertices on no face are not visible. Agrees with casting a ray from each vertex towards the
// viewer, started `tolerance` off the surface, as Blender's BVHTree.ray_cast does. `grid` is
// face_grid of positions with these x and y and these faces (std::invalid_argument if its counts
// differ).
std::vector<std::uint8_t> visible_by_rays(const Vertices& positions, const Faces& faces, double tolerance,
                                          Facing facing, const FaceGrid& grid);

// Per vertex of `asked` (a flag per vertex), the highest depth at its x–y position of a face not
// incident to it (−∞ where no face is over it, and for every vertex not asked) and that face (−1):
// what hides it from the front, and by how much. `grid` as for visible_by_rays.
struct Cover {
  Eigen::VectorXd height;
  std::vector<int> face;
};
Cover highest_cover(const Vertices& positions, const Faces& faces, const std::vector<std::uint8_t>& asked,
                    const FaceGrid& grid);

// Barycentric coordinates of (x, y) in face `f`'s x–y projection (may lie outside [0, 1]).
Eigen::Vector3d barycentric_xy(const Vertices& positions, const Faces& faces, int f, double x,
                               double y);

}  // namespace rilievo
